"""Order reduction, gain scheduling, the loop-aware H-infinity design and the turbulence RMS."""

import math

import numpy as np
import pytest
import scipy.linalg
from conftest import U_F_PETERS

from aeroctl.clearance import sampled_first_loss
from aeroctl.controllers import design_lqr
from aeroctl.controllers.digital import design_clearance_lqg
from aeroctl.controllers.reduce import reduce_controller, smallest_order
from aeroctl.controllers.schedule import design_scheduled_lqg, frozen_clearance, ramp_response
from aeroctl.feedback import first_loss_speed
from aeroctl.gusts import dryden_filter, sample_turbulence
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.simulate import LinearPolicy, loop_plant, simulate_loop
from aeroctl.turbulence import gust_plant, turbulence_rms

MODEL = AeroelasticModel()


@pytest.fixture(scope="module")
def dlqg():
    return design_clearance_lqg(MODEL, U_F_PETERS)


def _freq(sys, w):
    z = np.exp(1j * w * sys.dt)
    n = sys.nstates
    return np.array([sys.C @ np.linalg.solve(zz * np.eye(n) - sys.A, sys.B) + sys.D for zz in z])


def test_reduced_controller_error_is_within_the_hankel_bound(dlqg):
    """||K - K_r|| on the unit circle (direct evaluation) <= 2 sum of the discarded Hankel values."""
    red = reduce_controller(dlqg, 8)
    assert red.sys.nstates == 8 and red.is_discrete and red.inputs == dlqg.inputs
    w = np.linspace(1e-2, math.pi / dlqg.sys.dt, 3000)
    err = _freq(dlqg.sys, w) - _freq(red.sys, w)
    err -= dlqg.sys.D - red.sys.D  # only a changed feedthrough (the applied command's, reset) is outside the bound
    peak = max(np.linalg.norm(e, 2) for e in err)
    assert peak <= red.info["truncation_error_bound"] * (1 + 1e-6)


def test_smallest_order_is_the_bottom_of_the_unbroken_run_of_passes_from_the_top(dlqg):
    """Predicates with known answers: every order from 7 passes -> 7; all but order 9 pass -> 10 (the run from
    the top breaks at 9, although 4-8 would pass); none passes -> None and the full controller."""
    orders = range(4, 12)
    found = smallest_order(dlqg, lambda c: c.sys.nstates >= 7, orders=orders)
    assert found["order"] == 7 and found["controller"].sys.nstates == 7
    assert found["tried"] == {o: o >= 7 for o in range(6, 12)}  # stops at the first failure
    assert smallest_order(dlqg, lambda c: c.sys.nstates != 9, orders=orders)["order"] == 10
    none = smallest_order(dlqg, lambda c: False, orders=orders)
    assert none["order"] is None and none["controller"] is dlqg


def test_schedule_interpolates_between_members():
    speeds = [0.9 * U_F_PETERS, 1.1 * U_F_PETERS]
    S = design_scheduled_lqg(MODEL, speeds)
    assert np.allclose(S.at(speeds[0]).sys.A, S.members[0].sys.A)
    mid = S.at(U_F_PETERS)
    assert np.allclose(mid.sys.A, 0.5 * (S.members[0].sys.A + S.members[1].sys.A))
    assert S.at(0.1).sys.A == pytest.approx(S.members[0].sys.A)  # clamped below the first speed


def test_scheduled_lqg_frozen_and_ramp():
    S = design_scheduled_lqg(MODEL, [r * U_F_PETERS for r in (1.05, 1.15, 1.25, 1.35, 1.45)])
    fc = frozen_clearance(S, [r * U_F_PETERS for r in (1.1, 1.2, 1.3, 1.4)], nu0=False)
    assert fc["worst"]["all_stable"] and len(fc["rows"]) == 4 and "nu0_all_stable" not in fc["worst"]
    assert fc["worst"]["phase_margin_deg"] == min(r["phase_margin_deg"] for r in fc["rows"])
    ramp = ramp_response(S, 1.1 * U_F_PETERS, 1.4 * U_F_PETERS, 3.0)
    assert ramp["U"][-1] == pytest.approx(1.4 * U_F_PETERS) and ramp["decayed"]


def _open_loop_rms(U, sigma=1.0, length_scale=1.0):
    """Stationary RMS of the bare wing (no hinge moment) from the continuous Lyapunov equation; None if unstable."""
    P = gust_plant(MODEL, U, sigma, length_scale)
    if np.linalg.eigvals(P.A).real.max() >= 0:
        return None
    X = scipy.linalg.solve_continuous_lyapunov(P.A, -P.B[:, 1:] @ P.B[:, 1:].T)
    return {"h_m": math.sqrt(X[0, 0]), "alpha_rad": math.sqrt(X[1, 1])}


def test_turbulence_rms_sampled_equals_continuous_at_the_sampling_instants():
    """Open loop below U_f: the exactly sampled process has the continuous stationary covariance."""
    U = 0.6 * U_F_PETERS
    sampled = turbulence_rms(None, U, 1.0, 2.0, model=MODEL, loop=DigitalLoop())["rms"]
    continuous = _open_loop_rms(U, 1.0, 2.0)
    assert sampled["alpha_rad"] == pytest.approx(continuous["alpha_rad"], rel=1e-6)
    assert sampled["h_m"] == pytest.approx(continuous["h_m"], rel=1e-6)


@pytest.mark.parametrize("ratio", [0.9, 0.95, 0.99])
def test_closed_loop_reduces_the_turbulence_response_below_flutter(dlqg, ratio):
    """Same speed, same turbulence: the loop lowers the pitch and plunge RMS of the bare wing (Lyapunov above)."""
    U = ratio * U_F_PETERS
    bare, cl = _open_loop_rms(U), turbulence_rms(dlqg, U)
    assert cl["stable"]
    assert cl["rms"]["alpha_rad"] < bare["alpha_rad"] and cl["rms"]["h_m"] < bare["h_m"]


def test_closed_loop_above_flutter_responds_less_than_the_bare_wing_below_it(dlqg):
    """At 1.1 U_f the bare wing has no stationary response (an unstable pole); the loop has one, and it is
    below the bare wing's 1 % under U_f (same turbulence, 1 m/s and 1 m)."""
    U = 1.1 * U_F_PETERS
    assert _open_loop_rms(U) is None and turbulence_rms(None, U, model=MODEL)["rms"] is None
    cl = turbulence_rms(dlqg, U)
    bare = _open_loop_rms(0.99 * U_F_PETERS)
    assert cl["stable"]
    assert cl["rms"]["alpha_rad"] < bare["alpha_rad"] and cl["rms"]["h_m"] < bare["h_m"]


@pytest.mark.slow
def test_closed_loop_turbulence_rms_against_a_monte_carlo_run(dlqg):
    """Independent check: simulate_loop on the exact Peters plant, gust samples from the Dryden filter."""
    U, loop = 0.5 * U_F_PETERS, dlqg.loop.replace(hinge_limit=1e3)
    t = np.arange(0, 120.0 + 1e-9, loop.Ts)
    w = sample_turbulence(dryden_filter(0.2, 2.0, U), t, seed=3)
    plant = loop_plant(MODEL, U, loop)
    run = simulate_loop(LinearPolicy(dlqg, loop), plant, loop, np.zeros(plant.n), t[-1], gust=w, beta_bound=10.0)
    rms = turbulence_rms(dlqg, U, 0.2, 2.0)["rms"]
    keep = run.t > 5.0
    assert np.sqrt(np.mean(run.x[1, keep] ** 2)) == pytest.approx(rms["alpha_rad"], rel=0.15)


def test_sampled_first_loss_reads_like_the_continuous_one(dlqg):
    """Stable up to the sweep's end is ``inf`` in both analyses (not the end of the sweep)."""
    U_max = 0.5 * U_F_PETERS  # well below flutter: every nu is stable throughout
    sampled = sampled_first_loss(dlqg, nu_grid=(1.0,), U_max=U_max, dU=1.0)
    assert sampled["per_nu"][1.0] == math.inf == sampled["worst_m_s"]
    assert first_loss_speed(design_lqr(MODEL, U_F_PETERS), U_max=U_max, dU=1.0) == math.inf
