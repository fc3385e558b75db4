"""NMPC: prediction model against the exact plant, the smooth hinge law, failure handling, bad input.

Closed-loop suppression on the full Peters plant with the estimator is in
``tests/test_nmpc_loop.py``.
"""

import math

import casadi as ca
import numpy as np
import pytest
from conftest import U_F_PETERS

from aeroctl.controllers import nmpc_solver
from aeroctl.controllers.digital import design_digital_lqg
from aeroctl.controllers.estimators import ExtendedKalmanFilter, MovingHorizonEstimator
from aeroctl.controllers.nmpc import NMPC_WEIGHTS, FreeplayNMPC, _nmpc_weights
from aeroctl.controllers.nmpc_model import PredictionModel
from aeroctl.controllers.nmpc_solver import SolveResult
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant
from aeroctl.loop import DigitalLoop, Servo
from aeroctl.model import AeroelasticModel
from aeroctl.simulate import lco_run, loop_plant, simulate_loop

ROM = AeroelasticModel(kind="rom-sc", M=2)
HINGE = FreeplayHinge.from_deg(2.12)
LOOP = DigitalLoop(Ts=0.005)  # one sample of delay, 5 ms servo, 0.1 N m/m


def _ideal_loop(dt, limit=0.1):
    return DigitalLoop(Ts=dt, delay_samples=0, servo=Servo.ideal(), hinge_limit=limit)


def _exact_law(beta, K, lo, hi):
    """Eq. (2) written out here, independently of the library's hinge module."""
    return np.where(beta > hi, K * (beta - hi), np.where(beta < lo, K * (beta - lo), 0.0))


def test_prediction_step_equals_the_exact_plant_inside_the_gap():
    """Inside the gap the freeplay moment vanishes: the ZOH step must equal the exact switching plant's step
    (with the servo in series), to the smooth law's residual there."""
    U = 0.49 * U_F_PETERS
    pred = PredictionModel(ROM, U, HINGE, LOOP)
    plant = FreeplayPlant(ROM, U, HINGE, actuator=LOOP.actuator())
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = np.zeros(pred.n)
        x[:3] = [1e-4 * rng.standard_normal(), 1e-3 * rng.standard_normal(), 0.2 * HINGE.delta_hi]
        x[3:] = 1e-4 * rng.standard_normal(pred.n - 3)
        u = 0.05 * rng.standard_normal()
        exact = plant.step(x, u, 0.0, LOOP.Ts)
        assert abs(exact[2]) < 0.5 * HINGE.delta_hi  # stayed well inside the gap
        assert np.allclose(pred.step(x, u), exact, rtol=1e-7, atol=1e-12)  # a wrong hold would be ~1e-3 off


def test_smooth_hinge_law_of_the_prediction_equals_the_simulator_law_outside_a_band():
    """The moment the prediction step subtracts is the smooth Eq. (2): within K eps log(1 + e^-5) of the
    exact law farther than 5 eps from the gap edges, within K eps log 2 everywhere."""
    pred = PredictionModel(ROM, 10.0, HINGE, LOOP)
    K, eps, lo, hi = pred.K_beta, pred.eps, HINGE.delta_lo, HINGE.delta_hi
    assert eps == pytest.approx(0.02 * 2 * HINGE.delta_hi)  # the stated width: 2 % of the gap
    beta = np.linspace(-3 * hi, 3 * hi, 2001)
    moments = []
    for b in beta:  # recover M_fp from the prediction step itself: F(x, 0) = A_d x - h_d M_fp(beta)
        x = np.zeros(pred.n)
        x[2] = b
        moments.append(float(np.dot(pred.Ad @ x - pred.step(x, 0.0), pred.hd) / np.dot(pred.hd, pred.hd)))
    err = np.abs(np.array(moments) - _exact_law(beta, K, lo, hi))
    far = np.minimum(np.abs(beta - lo), np.abs(beta - hi)) > 5 * eps
    assert err[far].max() <= K * eps * math.log1p(math.exp(-5)) * (1 + 1e-6) + 1e-12
    assert err.max() <= K * eps * math.log(2) * (1 + 1e-6)
    assert err.max() > 0.5 * K * eps * math.log(2)  # the bound is attained near the edges (not vacuous)
    # and it is the library's own function on CasADi symbols
    s = ca.SX.sym("b")
    f = ca.Function("m", [s], [HINGE.moment(s, K, smoothing=eps)])
    assert np.allclose([float(f(b)) for b in beta[::50]], np.array(moments)[::50], rtol=1e-9, atol=1e-12)


def test_full_state_nmpc_suppresses_the_lco_on_its_own_model():
    """Ideal information (full state), plant = prediction model, ideal loop: the benchmark."""
    U = 0.49 * U_F_PETERS
    loop = _ideal_loop(0.01)
    ctl = FreeplayNMPC(ROM, U, HINGE, loop=loop, horizon=25, time_budget=None)
    run = lco_run(ctl, ROM, U, HINGE, loop, t_settle=5.0, t_on=1.0, t_end=2.5)
    m = run.metrics
    assert math.degrees(m["rms_beta_before_rad"]) > 1.0  # a developed limit cycle
    assert math.degrees(m["rms_beta_after_rad"]) < 0.01 and m["rms_beta_after_rad"] < m["rms_beta_before_rad"] / 100
    stats = ctl.statistics()
    assert stats["n_fallback"] == 0 and set(ctl.sources) == {"nmpc"}
    assert np.max(np.abs(run.u_cmd)) <= 0.1 * (1 + 1e-6)  # the optimiser's own moves (loop clipping is after)


def _ekf_controller(**options):
    options.setdefault("time_budget", None)
    return FreeplayNMPC(ROM, 0.49 * U_F_PETERS, HINGE, loop=LOOP, horizon=20, estimator="ekf", **options)


def _short_run(ctl, model=ROM):
    return lco_run(ctl, model, ctl.U, HINGE, LOOP, t_settle=2.0, t_on=0.2, t_end=0.5)


def test_an_iteration_limit_of_one_falls_back_to_the_linear_controller():
    ctl = _ekf_controller(max_iter=1)
    run = _short_run(ctl)
    stats = ctl.statistics()
    assert stats["n_solves"] == stats["n_failed"] == stats["n_fallback"] == stats["n_linear_fallback"] > 50
    assert set(ctl.sources) == {"linear"}
    assert np.all(np.isfinite(run.u_cmd)) and np.all(np.isfinite(run.x))
    # the commands are the terminal LQR on the estimate, not anything the failed solver returned
    on = run.t >= run.t_on
    expected = [-ctl.K_lqr @ x for x in ctl.estimates]
    assert np.allclose(run.u_cmd[on], expected, rtol=1e-12, atol=1e-15)


def test_an_infeasible_state_bound_is_refused_and_replaced():
    ctl = _ekf_controller(beta_limit=1e-6)  # the flap cannot be inside 1e-6 rad one sample from 2 deg
    run = _short_run(ctl)
    stats = ctl.statistics()
    assert stats["n_failed"] == stats["n_solves"] and stats["n_fallback"] == stats["n_solves"]
    assert np.all(np.isfinite(run.u_cmd))


def test_a_failed_solve_uses_the_shifted_previous_plan():
    ctl = _ekf_controller()
    real_solve, calls, plans = ctl.problem.solve, [0], []

    def every_third_fails(x_init):
        calls[0] += 1
        if calls[0] % 3 == 0:
            return SolveResult(False, "forced", None, None, 0, 0.0)
        result = real_solve(x_init)
        plans.append(result.u)
        return result

    ctl.problem.solve = every_third_fails
    run = _short_run(ctl)
    on = np.flatnonzero(run.t >= run.t_on)
    src = ctl.sources
    assert src[2::3] == ["plan"] * len(src[2::3]) and "linear" not in src
    for j in range(2, len(on), 3):  # sample j used the plan of sample j-1, one stage on
        plan = plans[(j - 1) - (j - 1) // 3]
        assert run.u_cmd[on[j]] == plan[1]
    assert ctl.statistics()["n_fallback"] == len(src[2::3])


def test_a_solve_over_its_time_budget_is_not_applied():
    ctl = _ekf_controller(time_budget=1e-9)
    _short_run(ctl)
    stats = ctl.statistics()
    assert stats["n_overrun"] == stats["n_solves"] == stats["n_failed"] == stats["n_linear_fallback"]


def test_the_fallback_can_be_a_linear_controller_of_the_users_choice():
    lqg = design_digital_lqg(ROM, 0.49 * U_F_PETERS, LOOP)
    ctl = _ekf_controller(max_iter=1, fallback=lqg)
    run = _short_run(ctl)
    assert set(ctl.sources) == {"linear"} and np.all(np.isfinite(run.u_cmd))
    assert ctl.describe()["fallback"]["kind"] == "lqg"


def test_zero_gap_smooth_law_is_the_linear_spring():
    """delta = 0: the smoothed law must not overflow and equals K beta exactly (the terms cancel)."""
    pred = PredictionModel(ROM, 30.0, FreeplayHinge.linear(), _ideal_loop(0.005))
    for b in (-0.5, -1e-3, 0.0, 2e-3, 0.7):
        x = np.zeros(pred.n)
        x[2] = b
        m = float(np.dot(pred.Ad @ x - pred.step(x, 0.0), pred.hd) / np.dot(pred.hd, pred.hd))
        assert np.isfinite(m) and m == pytest.approx(pred.K_beta * b, rel=1e-9, abs=1e-12)


def test_nmpc_bad_input():
    with pytest.raises(TypeError, match="hinge"):
        FreeplayNMPC(ROM, 10.0, 0.03)
    with pytest.raises(ValueError, match="horizon"):
        FreeplayNMPC(ROM, 10.0, HINGE, horizon=0)
    with pytest.raises(ValueError, match="dt"):
        FreeplayNMPC(ROM, 10.0, HINGE, dt=0.0)
    with pytest.raises(ValueError, match="dt"):
        FreeplayNMPC(ROM, 10.0, HINGE, dt=0.01, loop=LOOP)
    with pytest.raises(ValueError, match="hinge_limit"):
        FreeplayNMPC(ROM, 10.0, HINGE, hinge_limit=0.0)
    with pytest.raises(ValueError, match="hinge_limit"):
        FreeplayNMPC(ROM, 10.0, HINGE, hinge_limit=0.2, loop=LOOP)
    with pytest.raises(ValueError, match="solver"):
        FreeplayNMPC(ROM, 10.0, HINGE, solver="snopt")
    with pytest.raises(ValueError, match="estimator"):
        FreeplayNMPC(ROM, 10.0, HINGE, estimator="ukf")
    with pytest.raises(ValueError, match="unknown weight"):
        FreeplayNMPC(ROM, 10.0, HINGE, weights={"gamma": 1.0})
    with pytest.raises(ValueError, match="beta"):
        FreeplayNMPC(ROM, 10.0, HINGE, weights={"beta": -1.0})
    with pytest.raises(ValueError, match="unknown estimator noise"):
        FreeplayNMPC(ROM, 10.0, HINGE, estimator="ekf", estimator_noise={"wind": 1.0})
    with pytest.raises(TypeError, match="fallback"):
        FreeplayNMPC(ROM, 10.0, HINGE, fallback=np.zeros(8))
    with pytest.raises(ValueError, match="time_budget"):
        FreeplayNMPC(ROM, 10.0, HINGE, time_budget=-1.0)
    ctl = FreeplayNMPC(ROM, 10.0, HINGE, horizon=5, dt=0.005)
    with pytest.raises(ValueError, match="shape"):
        ctl.command(np.zeros(3))
    with pytest.raises(ValueError, match="every"):
        simulate_loop(ctl, loop_plant(ROM, 10.0, _ideal_loop(0.01), HINGE), _ideal_loop(0.01), np.zeros(8),
                      t_end=0.1)


@pytest.mark.parametrize("weights, error, match", [
    ({"u": 0.0}, ValueError, r"weight\['u'\] must be > 0.*got 0\.0"),
    ({"u": -1e-3}, ValueError, r"weight\['u'\] must be > 0"),
    ({"h": -1.0}, ValueError, r"weight\['h'\] must be >= 0.*got -1\.0"),
    ({"rates": -1e-9}, ValueError, r"weight\['rates'\] must be >= 0"),
    ({"alpha": math.nan}, ValueError, r"weight\['alpha'\] must be finite"),
    ({"u": math.inf}, ValueError, r"weight\['u'\] must be finite"),
    ({"beta": "100"}, TypeError, r"weight\['beta'\] must be a real number"),
    ({"beta": True}, TypeError, r"weight\['beta'\] must be a real number"),
    ({"U": 1.0}, ValueError, r"unknown weight 'U'; known: h, alpha, beta, rates, u"),
    ([("u", 1.0)], TypeError, r"weights must be a dict or None"),
], ids=["u_zero", "u_negative", "h_negative", "rates_negative", "nan", "inf", "string", "bool", "unknown_key",
        "not_a_dict"])
def test_bad_weights_are_refused_before_the_solver_is_built(monkeypatch, weights, error, match):
    """Each weight finite and >= 0, the hinge-moment weight ``u`` > 0, only the documented keys; the check runs
    before the (slow) CasADi problem is built."""
    def no_build(*args, **kwargs):
        raise AssertionError("the solver was built before the weights were checked")

    monkeypatch.setattr("aeroctl.controllers.nmpc.ShootingProblem", no_build)
    with pytest.raises(error, match=match):
        FreeplayNMPC(ROM, 10.0, HINGE, weights=weights)
    with pytest.raises(error, match=match):
        _nmpc_weights(weights)


def test_zero_state_weights_are_allowed_and_merged_over_the_documented_defaults():
    """A zero state or rate weight drops that term; only ``u`` must be positive. Defaults as documented."""
    assert NMPC_WEIGHTS == {"h": 1.0, "alpha": 1.0, "beta": 100.0, "rates": 0.05, "u": 1e-3}
    assert _nmpc_weights(None) == NMPC_WEIGHTS
    got = _nmpc_weights({"h": 0, "alpha": 0.0, "rates": 0.0, "u": 2e-3})
    assert got == {"h": 0.0, "alpha": 0.0, "beta": 100.0, "rates": 0.0, "u": 2e-3}
    assert all(type(v) is float for v in got.values())
    assert NMPC_WEIGHTS["h"] == 1.0  # the defaults are not modified


def test_codegen_without_a_compiler_degrades_to_the_interpreted_solver_with_a_warning(monkeypatch):
    monkeypatch.setattr(nmpc_solver, "compiler_available", lambda: None)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        ctl = FreeplayNMPC(ROM, 10.0, HINGE, horizon=5, dt=0.005, codegen=True)
    assert ctl.statistics()["codegen"] is False
    x = np.zeros(len(ctl.inputs))
    x[2] = 0.05
    assert np.isfinite(ctl.command(x))


@pytest.mark.slow
def test_codegen_gives_the_interpreted_solution():
    """JIT-compiled (gcc) and interpreted solvers of the same problem agree on the first move."""
    if nmpc_solver.compiler_available() is None:
        pytest.skip("no C compiler")
    x = np.zeros(9)
    x[2], x[5] = 0.05, 0.3
    moves = []
    for codegen in (False, True):
        ctl = FreeplayNMPC(ROM, 10.0, HINGE, horizon=8, loop=LOOP, codegen=codegen, time_budget=None)
        assert ctl.statistics()["codegen"] is codegen
        moves.append(ctl.command(x))
    assert moves[1] == pytest.approx(moves[0], rel=1e-6, abs=1e-9) and abs(moves[0]) > 1e-3


def test_the_mhe_estimates_like_the_ekf_on_a_near_linear_window():
    """Same model, same noise model, EKF prior as arrival cost: the window's last state is the EKF's to
    within a small fraction once the window is full (the two coincide for a linear model)."""
    pred = PredictionModel(ROM, 0.49 * U_F_PETERS, HINGE, LOOP)
    ekf, mhe = ExtendedKalmanFilter(pred), MovingHorizonEstimator(pred, window=6)
    plant = FreeplayPlant(ROM, 0.49 * U_F_PETERS, HINGE, actuator=LOOP.actuator())
    x = plant.edge_initial_state()
    x[5] = 0.2
    for _ in range(20):
        a, b = ekf.update(x[:3]), mhe.update(x[:3])
        ekf.predict(0.0)
        mhe.predict(0.0)
        x = plant.step(x, 0.0, 0.0, LOOP.Ts)
    assert np.allclose(a[:6], b[:6], rtol=1e-3, atol=1e-6)


def test_a_non_finite_state_is_refused_before_the_solver_runs():
    """A diverged estimate (NaN) would stall the default solver: it is refused at once, and the
    controller falls back; the warm start is left untouched for the next sample."""
    ctl = _ekf_controller()
    n = ctl.problem.lbx.size
    result = ctl.problem.solve(np.full(ctl.prediction.n, np.nan))
    assert not result.success and "non-finite" in result.status and result.iterations == 0
    assert ctl.problem.lbx.size == n and np.all(np.isfinite(ctl.problem._z))
    with pytest.raises(TypeError, match="codegen"):
        _ekf_controller(codegen="no")
