"""The freeplay plant: hinge law, exact switching against independent references."""

import math

import control
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state, expm
from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel

GAP = FreeplayHinge.from_deg(2.12)




def reference(plant, x0, t_eval, u=0.0, w=0.0, rtol=1e-12):
    """solve_ivp (DOP853) restarted at every located crossing: an independent reference."""
    t_end = t_eval[-1]
    t0, x, reg, out, n_sw = 0.0, np.asarray(x0, float), plant.region_of(x0), [], 0
    while True:
        A = plant.state_matrix(reg)
        m = {0: -plant.K_beta * plant.hinge.delta_lo, 1: 0.0, 2: -plant.K_beta * plant.hinge.delta_hi}[reg]
        f = lambda t, x, A=A, m=m: A @ x + plant.b_u * (u - m) + plant.b_w * w  # noqa: E731
        events, nxt = [], []
        for edge, side, to in plant._guards(reg):
            ev = lambda t, x, edge=edge, side=side: side * (x[2] - edge)  # noqa: E731
            ev.terminal, ev.direction = True, -1
            events.append(ev)
            nxt.append(to)
        te = t_eval[(t_eval > t0) & (t_eval <= t_end)]
        sol = solve_ivp(f, (t0, t_end), x, method="DOP853", rtol=rtol, atol=rtol * 1e-4, t_eval=te,
                        events=events)
        if len(sol.t):
            out.append(sol.y)
        if sol.status != 1:
            break
        i = next(j for j, tt in enumerate(sol.t_events) if len(tt))
        t0, x, reg, n_sw = sol.t_events[i][0], sol.y_events[i][0], nxt[i], n_sw + 1
    return np.concatenate([np.asarray(x0, float)[:, None]] + out, axis=1), n_sw


# -- hinge law ---------------------------------------------------------------
def test_hinge_law_symmetric():
    K = 2.0
    beta = np.array([-0.1, -0.05, 0.0, 0.03, 0.05, 0.2])
    h = FreeplayHinge.symmetric(0.05)
    assert np.allclose(h.moment(beta, K), [K * (-0.05), 0, 0, 0, 0, K * 0.15])
    assert h.half_width == pytest.approx(0.05) and h.width == pytest.approx(0.1)


def test_hinge_asymmetric_and_preload():
    h = FreeplayHinge(-0.01, 0.03)
    assert h.moment(0.05, 3.0) == pytest.approx(0.06)
    assert h.moment(-0.02, 3.0) == pytest.approx(-0.03)
    p = FreeplayHinge.preloaded(0.02, 0.3, K_beta=10.0)
    assert (p.delta_lo, p.delta_hi) == pytest.approx((0.03, 0.07))
    assert -p.moment(0.0, 10.0) == pytest.approx(0.3)  # the spring pushes with the preload at beta = 0
    q = FreeplayHinge.preloaded(0.02, -0.3, K_beta=10.0)
    assert (q.delta_lo, q.delta_hi) == pytest.approx((-0.07, -0.03))


@pytest.mark.parametrize("bad", [dict(delta_lo=0.1, delta_hi=0.0), dict(delta_lo=math.nan, delta_hi=0.1)],
                         ids=["reversed", "nan"])
def test_hinge_rejects_bad_edges(bad):
    with pytest.raises(ValueError):
        FreeplayHinge(**bad)


def test_hinge_rejects_negative_gap_and_non_numbers():
    with pytest.raises(ValueError):
        FreeplayHinge.symmetric(-0.01)
    with pytest.raises(ValueError):
        FreeplayHinge.from_deg(-1.0)
    with pytest.raises(TypeError):
        FreeplayHinge("a", 0.1)


def test_plant_rejects_bad_input(rom4):
    with pytest.raises(ValueError):
        FreeplayPlant(rom4, -1.0, GAP)
    with pytest.raises(TypeError):
        FreeplayPlant(rom4, 10.0, (0.0, 1.0))
    with pytest.raises(TypeError):
        FreeplayPlant("rom", 10.0, GAP)
    plant = FreeplayPlant(rom4, 10.0, GAP)
    x0 = edge_initial_state(rom4, GAP)
    with pytest.raises(ValueError):
        plant.simulate(x0, 0.0)
    with pytest.raises(ValueError):
        plant.simulate(x0, 1.0, dt_out=-1e-3)
    with pytest.raises(ValueError):
        plant.simulate(x0, 1.0, 0.01, u=np.zeros(3))
    with pytest.raises(ValueError):
        plant.step(x0[:4], 0.0, 0.0, 1e-3)
    with pytest.raises(ValueError):
        edge_initial_state(rom4, GAP, "middle")


def test_own_expm_matches_scipy(rom4):
    Z = FreeplayPlant(rom4, 15.0, GAP)._Z[1]
    for h in (1e-4, 1e-3, 3e-2):
        assert np.allclose(expm(Z * h), scipy.linalg.expm(Z * h), rtol=1e-12, atol=1e-13)


# -- physics -------------------------------------------------------------------
def test_zero_gap_equals_linear_model(rom4, U_f):
    """delta = 0 with the spring engaged: the nonlinear plant is the linear model."""
    U = 0.6 * U_f
    plant = FreeplayPlant(rom4, U, FreeplayHinge(0.0, 0.0))
    x0 = np.zeros(plant.n)
    x0[1], x0[2] = 0.01, 0.02
    res = plant.simulate(x0, 3.0, 0.01)
    A, _ = rom4.state_matrices(U)
    E = scipy.linalg.expm(A * 0.01)
    x, ref = x0.copy(), [x0]
    for _ in range(len(res.t) - 1):
        x = E @ x
        ref.append(x)
    assert np.allclose(res.x, np.array(ref).T, rtol=1e-9, atol=1e-12)
    lin = control.initial_response(to_statespace(rom4, U), res.t, x0)
    assert np.allclose(res.x[:6], lin.outputs, atol=1e-8 * np.abs(res.x).max())


@pytest.mark.parametrize("ratio", [0.3, 0.7])
def test_response_scales_exactly_with_the_gap(rom4, U_f, ratio):
    """Zero preload: the law is homogeneous in (beta, delta), so x/delta is gap independent."""
    out = []
    for gap_deg in (1.15, 2.12):
        hinge = FreeplayHinge.from_deg(gap_deg)
        plant = FreeplayPlant(rom4, ratio * U_f, hinge)
        res = plant.simulate(edge_initial_state(rom4, hinge), 6.0, 0.005)
        out.append(res.x / hinge.half_width)
    assert np.allclose(out[0], out[1], rtol=1e-8, atol=1e-9 * np.abs(out[1]).max())


def test_exact_switching_matches_reference_over_10s_lco(rom4, U_f):
    """10 s on the high-frequency LCO: exact scheme vs event-restarted DOP853 at rtol 1e-12."""
    plant = FreeplayPlant(rom4, 0.73 * U_f, GAP)
    x_lco = plant.simulate(edge_initial_state(rom4, GAP), 20.0).final_state
    res = plant.simulate(x_lco, 10.0, 0.005)
    ref, n_sw = reference(plant, x_lco, res.t)
    scale = np.abs(res.x).max(axis=1, keepdims=True)
    assert res.n_switches == n_sw > 100
    assert np.abs(res.x - ref).max() / scale.max() < 1e-8
    assert (np.abs(res.x - ref) / scale)[:6].max() < 1e-7


@pytest.mark.parametrize("kind,M,tol", [("peters", None, 2e-5), ("rom-sc", 4, 1e-7), ("rom", 2, 1e-7)])
def test_other_model_kinds_match_reference(kind, M, tol):
    """Full Peters: its inflow states span ~7 decades, so rounding in the propagation limits the
    agreement to ~1e-6 per simulated second; the ROMs agree to rounding."""
    model = AeroelasticModel(kind=kind, M=M)
    plant = FreeplayPlant(model, 12.0, GAP)
    x0 = edge_initial_state(model, GAP)
    res = plant.simulate(x0, 2.0, 0.01)
    ref, n_sw = reference(plant, x0, res.t)
    assert res.n_switches == n_sw > 3
    assert np.abs(res.x[:6] - ref[:6]).max() < tol * np.abs(ref[:6]).max()


def test_inputs_step_and_simulate_agree(rom4, U_f):
    """Constant hinge moment and gust: step(), simulate() and the reference coincide."""
    plant = FreeplayPlant(rom4, 0.5 * U_f, GAP)
    x0 = edge_initial_state(rom4, GAP, "lower")
    u, w = 0.02, 0.1
    res = plant.simulate(x0, 1.5, 0.002, u=u, gust=w)
    ref, _ = reference(plant, x0, res.t, u=u, w=w)
    assert np.abs(res.x - ref).max() < 1e-8 * np.abs(ref).max()
    x = x0.copy()
    for _ in range(len(res.t) - 1):
        x = plant.step(x, u, w, 0.002)
    assert np.allclose(x, res.final_state, rtol=1e-9, atol=1e-12)
    sampled = plant.simulate(x0, 1.5, 0.002, u=np.full(len(res.t), u), gust=lambda t, x: w)
    assert np.allclose(sampled.x, res.x, rtol=1e-9, atol=1e-12)
    assert set(res.signals) >= {"h", "alpha", "beta", "hinge_moment", "gust", "freeplay_moment"}


def test_sampled_controller_callable(rom4, U_f):
    """A callable input is sampled at each output time and held (zero-order hold)."""
    plant = FreeplayPlant(rom4, 0.5 * U_f, GAP)
    x0 = edge_initial_state(rom4, GAP)
    law = lambda t, x: -0.5 * x[2]  # noqa: E731
    res = plant.simulate(x0, 0.5, 0.001, u=law)
    x = x0.copy()
    for _ in range(len(res.t) - 1):
        x = plant.step(x, law(0, x), 0.0, 0.001)
    assert np.allclose(x, res.final_state, rtol=1e-9, atol=1e-12)
    assert res["hinge_moment"][0] == pytest.approx(-0.5 * x0[2])


def test_nlsys_has_linear_signal_names_and_agrees(rom4, U_f):
    U = 0.5 * U_f
    plant = FreeplayPlant(rom4, U, GAP)
    sys = plant.to_nlsys()
    lin = to_statespace(rom4, U)
    assert sys.input_labels == lin.input_labels and sys.output_labels == lin.output_labels
    assert sys.state_labels == lin.state_labels
    assert plant.to_nlsys(gust=True).input_labels == ["hinge_moment", "gust"]
    x0 = edge_initial_state(rom4, GAP)
    t = np.linspace(0, 1.0, 201)
    resp = control.input_output_response(sys, t, 0.0, x0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-13))
    exact = plant.simulate(x0, 1.0, 0.005)
    assert np.abs(resp.outputs - exact.x[:6]).max() < 1e-5 * np.abs(exact.x[:6]).max()


def test_monodromy_has_the_trivial_multiplier(rom4, U_f):
    """On a converged LCO, the state-transition matrix over one period has eigenvalue 1."""
    from aeroctl.lco import analyze
    plant = FreeplayPlant(rom4, 0.7 * U_f, GAP)
    res = plant.simulate(edge_initial_state(rom4, GAP), 40.0)
    met = analyze(res, GAP.half_width, plant=plant)
    assert met.regime == "lco" and met.period_k == 1
    assert max(abs(m) for m in met.floquet) < 1.0  # stable cycle
    x0 = res.final_state
    _, Phi = plant.transition(x0, met.period_s)
    mu = np.linalg.eigvals(Phi)
    assert np.min(np.abs(mu - 1.0)) < 1e-4
