"""The freeplay plant against independent facts: an event-located scipy integration of the same
equations, the linear model at zero gap, the exact gap-scaling identity, finite differences."""

import control
import numpy as np
import pytest
import scipy.linalg
from freeplay_reference import reference

from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.freeplay._expm import expm
from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel

GAP = FreeplayHinge.from_deg(2.12)
U_LOW, U_HIGH = 7.3, 17.7  # [m/s]: low-frequency and high-frequency LCO of the ROM M = 4


def linear_response(model, U, x0, dt, n, u=0.0):
    """The linear model (flap spring engaged) by scipy's expm of the augmented (A, b u) matrix."""
    A, B = model.with_(flap_stiffness=1.0).state_matrices(U)
    m = A.shape[0]
    Z = np.zeros((m + 1, m + 1))
    Z[:m, :m], Z[:m, m] = A, B[:, 0] * u
    E = scipy.linalg.expm(Z * dt)
    y, out = np.r_[x0, 1.0], [np.asarray(x0, float)]
    for _ in range(n):
        y = E @ y
        out.append(y[:m])
    return np.array(out).T


# -- input checks --------------------------------------------------------------
def test_plant_rejects_bad_input(rom4):
    with pytest.raises(ValueError):
        FreeplayPlant(rom4, -1.0, GAP)
    with pytest.raises(TypeError):
        FreeplayPlant(rom4, 10.0, (0.0, 1.0))
    with pytest.raises(TypeError):
        FreeplayPlant("rom", 10.0, GAP)
    with pytest.raises(ValueError, match="backend"):
        FreeplayPlant(rom4, 10.0, GAP, backend="fast")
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
        plant.step(x0, float("nan"), 0.0, 1e-3)
    with pytest.raises(ValueError):
        edge_initial_state(rom4, GAP, "middle")


def test_own_expm_matches_scipy(rom4):
    Z = FreeplayPlant(rom4, 15.0, GAP)._Z[1]
    for h in (1e-4, 1e-3, 3e-2):
        assert np.allclose(expm(Z * h), scipy.linalg.expm(Z * h), rtol=1e-12, atol=1e-13)


# -- zero gap: the linear model ----------------------------------------------------
@pytest.mark.parametrize("kind,M,tol", [("rom", 4, 1e-8), ("peters", None, 5e-5)])
def test_zero_gap_started_at_zero_is_the_linear_spring(kind, M, tol):
    """A 0.1 N m/m step from rest at 10 m/s: the zero-gap plant is the linear model (flap spring
    engaged), integrated independently; a released spring would give a flap angle of radians.
    (Peters: the conditioning limit of its inflow states, see the other model kinds below.)"""
    model = AeroelasticModel(kind=kind, M=M)
    n = len(model.state_names)
    for hinge in (FreeplayHinge.symmetric(0.0), FreeplayHinge.linear()):
        plant = FreeplayPlant(model, 10.0, hinge)
        res = plant.simulate(np.zeros(n), 1.0, 0.01, u=0.1)
        lin = linear_response(model, 10.0, np.zeros(n), 0.01, len(res.t) - 1, u=0.1)
        scale = np.abs(lin[:6]).max(axis=1)
        assert abs(lin[2, -1]) < 0.05  # a plain spring: a few hundredths of a radian
        assert (np.abs(res.x[:6] - lin[:6]).max(axis=1) < tol * scale).all()
        x = np.zeros(n)
        for _ in range(100):
            x = plant.step(x, 0.1, 0.0, 0.01)
        assert (np.abs(x[:6] - lin[:6, -1]) < tol * scale).all()


def test_zero_gap_free_response_equals_linear_model(rom4):
    plant = FreeplayPlant(rom4, 14.5, FreeplayHinge.linear())
    x0 = np.zeros(plant.n)
    x0[1], x0[2] = 0.01, 0.02
    res = plant.simulate(x0, 3.0, 0.01)
    assert np.abs(res.x - linear_response(rom4, 14.5, x0, 0.01, len(res.t) - 1)).max() < 1e-9 * 0.02
    lin = control.initial_response(to_statespace(rom4, 14.5), res.t, x0)
    assert np.allclose(res.x[:6], lin.outputs, atol=1e-8 * np.abs(res.x).max())


# -- switching physics ---------------------------------------------------------------
@pytest.mark.parametrize("U", [U_LOW, U_HIGH])
def test_response_scales_exactly_with_the_gap(rom4, U):
    """Zero preload: the law is homogeneous in (beta, delta), so x/delta is gap independent."""
    out = []
    for gap_deg in (1.15, 2.12):
        hinge = FreeplayHinge.from_deg(gap_deg)
        res = FreeplayPlant(rom4, U, hinge).simulate(edge_initial_state(rom4, hinge), 6.0, 0.005)
        out.append(res.x / hinge.half_width)
    assert np.allclose(out[0], out[1], rtol=1e-8, atol=1e-9 * np.abs(out[1]).max())


def test_exact_switching_matches_reference_over_10s_lco(rom4):
    """10 s on the high-frequency LCO: exact scheme vs event-restarted DOP853 at rtol 1e-12."""
    plant = FreeplayPlant(rom4, U_HIGH, GAP)
    x_lco = plant.simulate(edge_initial_state(rom4, GAP), 20.0).final_state
    res = plant.simulate(x_lco, 10.0, 0.005)
    ref, n_sw = reference(rom4, U_HIGH, GAP, x_lco, res.t)
    scale = np.abs(res.x).max(axis=1, keepdims=True)
    assert res.n_switches == n_sw > 100
    assert np.abs(res.x - ref).max() / scale.max() < 1e-8
    assert (np.abs(res.x - ref) / scale)[:6].max() < 1e-7


@pytest.mark.parametrize("kind,M,tol", [("peters", None, 2e-5), ("rom-sc", 4, 1e-7), ("rom", 2, 1e-7)])
def test_other_model_kinds_match_reference(kind, M, tol):
    """Full Peters: its inflow states span ~7 decades, so rounding in the propagation limits the
    agreement to ~1e-6 per simulated second; the ROMs agree to rounding."""
    model = AeroelasticModel(kind=kind, M=M)
    x0 = edge_initial_state(model, GAP)
    res = FreeplayPlant(model, 12.0, GAP).simulate(x0, 2.0, 0.01)
    ref, n_sw = reference(model, 12.0, GAP, x0, res.t)
    assert res.n_switches == n_sw > 3
    assert np.abs(res.x[:6] - ref[:6]).max() < tol * np.abs(ref[:6]).max()


@pytest.mark.parametrize("hinge", [FreeplayHinge(-0.02, 0.05), FreeplayHinge.preloaded(0.03, 0.5, 100.0)],
                         ids=["asymmetric", "preloaded"])
def test_asymmetric_and_preloaded_gaps_match_reference(rom4, hinge):
    x0 = edge_initial_state(rom4, hinge, "lower")
    res = FreeplayPlant(rom4, 14.0, hinge).simulate(x0, 3.0, 0.005, u=0.01, gust=0.2)
    ref, n_sw = reference(rom4, 14.0, hinge, x0, res.t, u=0.01, w=0.2)
    assert res.n_switches == n_sw > 5
    assert np.abs(res.x - ref).max() < 1e-8 * np.abs(ref).max()


def test_inputs_step_and_simulate_agree(rom4):
    """Constant hinge moment and gust: step(), simulate() and the reference coincide."""
    plant = FreeplayPlant(rom4, 12.1, GAP)
    x0 = edge_initial_state(rom4, GAP, "lower")
    u, w = 0.02, 0.1
    res = plant.simulate(x0, 1.5, 0.002, u=u, gust=w)
    ref, _ = reference(rom4, 12.1, GAP, x0, res.t, u=u, w=w)
    assert np.abs(res.x - ref).max() < 1e-8 * np.abs(ref).max()
    x = x0.copy()
    for _ in range(len(res.t) - 1):
        x = plant.step(x, u, w, 0.002)
    assert np.abs(x - ref[:, -1]).max() < 1e-8 * np.abs(ref).max()
    sampled = plant.simulate(x0, 1.5, 0.002, u=np.full(len(res.t), u), gust=lambda t, x: w)
    assert np.abs(sampled.x - ref).max() < 1e-8 * np.abs(ref).max()


def test_sampled_controller_callable(rom4):
    """A callable input is sampled at each output time and held (zero-order hold)."""
    plant = FreeplayPlant(rom4, 12.1, GAP)
    x0 = edge_initial_state(rom4, GAP)
    law = lambda t, x: -0.5 * x[2]  # noqa: E731
    res = plant.simulate(x0, 0.2, 0.001, u=law)
    x = x0.copy()
    for k in range(len(res.t) - 1):
        u = law(0, x)
        x = reference(rom4, 12.1, GAP, x, np.array([0.0, 0.001]), u=u)[0][:, -1]
        assert res["hinge_moment"][k] == pytest.approx(u, rel=1e-9, abs=1e-15)
    assert np.abs(x - res.final_state).max() < 1e-8 * np.abs(res.x).max()


def test_divergent_run_stops_at_the_bound(rom4):
    """Above the flutter speed the cycle grows; the run stops at the first output beyond the bound."""
    plant = FreeplayPlant(rom4, 25.5, GAP)
    bound = 20 * GAP.half_width
    res = plant.simulate(edge_initial_state(rom4, GAP), 20.0, 0.005, beta_bound=bound)
    assert res.diverged and len(res.t) < 4001
    assert abs(res.x[2, -1]) > bound and np.all(np.abs(res.x[2, :-1]) <= bound)
    ref, _ = reference(rom4, 25.5, GAP, edge_initial_state(rom4, GAP), res.t)
    assert np.abs(res.x - ref).max() < 1e-8 * np.abs(ref).max()


def test_transition_matrix_equals_finite_differences_of_reference(rom4):
    """``Phi = dx(T)/dx0`` over a stretch with several switches, against central differences of the
    independent reference (the saltation matrices of the continuous law are the identity)."""
    plant = FreeplayPlant(rom4, U_HIGH, GAP)
    x0 = plant.simulate(edge_initial_state(rom4, GAP), 3.0).final_state
    T = 0.2
    xT, Phi = plant.transition(x0, T)
    ref, n_sw = reference(rom4, U_HIGH, GAP, x0, np.array([0.0, T]))
    assert n_sw >= 3
    assert np.abs(xT - ref[:, -1]).max() < 1e-9 * np.abs(ref).max()
    for i in (1, 2, 5, 7):
        e = np.zeros(plant.n)
        e[i] = 1e-6 * max(abs(x0[i]), 1e-3)
        xp = reference(rom4, U_HIGH, GAP, x0 + e, np.array([0.0, T]))[0][:, -1]
        xm = reference(rom4, U_HIGH, GAP, x0 - e, np.array([0.0, T]))[0][:, -1]
        fd = (xp - xm) / (2 * e[i])
        assert np.abs(Phi[:, i] - fd).max() < 1e-5 * np.abs(fd).max()


def test_switching_sequence_times_are_where_the_reference_reaches_the_edges(rom4):
    """The regions a flight passes through and its switching times, against the independent event-located
    integration: as many switches, and at each reported time the reference's beta is on the edge between
    the two regions."""
    plant = FreeplayPlant(rom4, U_HIGH, GAP)
    x0 = plant.simulate(edge_initial_state(rom4, GAP), 3.0).final_state
    T = 0.2
    x_end, regions, times = plant.switching_sequence(x0, T)
    assert np.array_equal(x_end, plant.transition(x0, T)[0])
    ref_end, n_sw = reference(rom4, U_HIGH, GAP, x0, np.array([0.0, T]))
    assert len(times) == n_sw >= 3 and len(regions) == n_sw + 1
    assert np.abs(x_end - ref_end[:, -1]).max() < 1e-9 * np.abs(ref_end).max()
    assert np.all(np.diff(times) > 0) and 0 < times[0] and times[-1] < T
    ref = reference(rom4, U_HIGH, GAP, x0, np.r_[0.0, times])[0]
    for k, (r_from, r_to) in enumerate(zip(regions[:-1], regions[1:])):
        assert abs(r_from - r_to) == 1  # adjacent regions: one edge at a time
        edge = GAP.delta_hi if 2 in (r_from, r_to) else GAP.delta_lo
        assert ref[2, k + 1] == pytest.approx(edge, abs=1e-9 * GAP.half_width)


def test_nlsys_gust_reading_equals_the_linear_export_for_the_static_correction():
    """The ROM + static correction reads its rates with a gust feedthrough: the nonlinear export has the same
    one as the linear export (at rest, a unit gust)."""
    sc = AeroelasticModel(kind="rom-sc", M=2)
    plant = FreeplayPlant(sc, 12.1, GAP)
    sys, lin = plant.to_nlsys(gust=True), to_statespace(sc, 12.1, gust=True)
    assert sys.output_labels == lin.output_labels
    y = sys.output(0.0, np.zeros(plant.n), [0.0, 1.0])
    D_gust = lin.D[:, lin.input_labels.index("gust")]
    assert np.any(D_gust != 0) and np.allclose(y, D_gust, rtol=1e-12, atol=0.0)


def test_nlsys_has_linear_signal_names_and_agrees(rom4):
    plant = FreeplayPlant(rom4, 12.1, GAP)
    sys = plant.to_nlsys()
    lin = to_statespace(rom4, 12.1)
    assert sys.input_labels == lin.input_labels and sys.output_labels == lin.output_labels
    assert sys.state_labels == lin.state_labels
    assert plant.to_nlsys(gust=True).input_labels == ["hinge_moment", "gust"]
    x0 = edge_initial_state(rom4, GAP)
    t = np.linspace(0, 1.0, 201)
    resp = control.input_output_response(sys, t, 0.0, x0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-13))
    ref, _ = reference(rom4, 12.1, GAP, x0, t)
    assert np.abs(resp.outputs - ref[:6]).max() < 1e-5 * np.abs(ref[:6]).max()
