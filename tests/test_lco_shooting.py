"""Periodic orbits by shooting: against a long exact simulation, an independent integrator and identities."""

import math
import warnings

import numpy as np
import pytest
from freeplay_reference import reference

from aeroctl.freeplay import IB, IBD, FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import cycle_rms, floquet_multipliers, poincare_crossings
from aeroctl.lco.branches import seed_orbit
from aeroctl.lco.shooting import ShootingError, orbit_from_run, shoot
from aeroctl.lco.signals import sampled_signals

GAP = FreeplayHinge.from_deg(2.12)
DOF = {"h": (0, 3), "alpha": (1, 4), "beta": (IB, IBD)}


@pytest.fixture(scope="module", params=[0.27, 0.73], ids=["low-frequency 0.27 U_f", "high-frequency 0.73 U_f"])
def case(request, rom4, U_f):
    """Orbit shot from a short run, and a long exact simulation of the same plant."""
    plant = FreeplayPlant(rom4, request.param * U_f, GAP)
    orbit = orbit_from_run(plant, plant.simulate(edge_initial_state(rom4, GAP), 20.0, 5e-3))
    settled = plant.simulate(edge_initial_state(rom4, GAP), 150.0, 5e-3).final_state
    fine = plant.simulate(settled, 1.2, 1e-4)  # the settled cycle, finely sampled
    return plant, orbit, fine


def test_shooting_equals_the_cycle_a_long_simulation_settles_on(case):
    plant, orbit, fine = case
    level = float(fine.x[IB].mean())
    cr = poincare_crossings(fine.t, fine.x[IB], fine.x[IBD], level)
    period_sim = cr[-1] - cr[-2]
    assert orbit.period_s == pytest.approx(period_sim, rel=1e-9)
    for name, (i, j) in DOF.items():
        rms_sim, _ = cycle_rms(fine.t, fine.x[i], fine.x[j], cr[-2], cr[-1])
        assert orbit.rms[name] == pytest.approx(rms_sim, rel=1e-6), name
    mu_sim = floquet_multipliers(plant, fine.t, fine.x, cr[-2], period_sim, level)
    assert np.allclose(np.sort_complex(orbit.multipliers), np.sort_complex(mu_sim), atol=1e-6)
    assert orbit.stable and orbit.iterations <= 6


def test_monodromy_is_the_flow_derivative_saltation_is_identity(case, rom4):
    """Phi from the product of region exponentials (no saltation) equals the finite-difference
    derivative of an independent event-located DOP853 integration across all the switches."""
    plant, orbit, _ = case
    T = orbit.period_s
    x0 = plant.transition(orbit.x0, 0.3 * T)[0]  # off the switching surfaces: the flow is smooth at x0
    _, Phi = plant.transition(x0, T)
    scale = np.abs(plant.simulate(x0, T, T / 200).x).max(axis=1)
    fd = np.empty_like(Phi)
    for j in range(plant.n):
        e = np.zeros(plant.n)
        e[j] = 1e-5 * scale[j]
        xp = reference(rom4, plant.U, GAP, x0 + e, np.array([0.0, T]))[0][:, -1]
        xm = reference(rom4, plant.U, GAP, x0 - e, np.array([0.0, T]))[0][:, -1]
        fd[:, j] = (xp - xm) / (2 * e[j])
    rel = np.abs((Phi - fd) * scale[None, :] / scale[:, None]).max()
    assert rel < 1e-7
    # identity: the flow direction is carried onto itself over one period (trivial multiplier 1)
    f0 = plant.rhs(x0)
    assert np.allclose(Phi @ f0, f0, atol=1e-8 * np.abs(f0).max())
    assert np.min(np.abs(np.linalg.eigvals(Phi) - 1.0)) < 1e-8


def test_half_period_map_of_the_symmetric_orbit(case, rom4):
    plant, orbit, _ = case
    assert orbit.half_period_map
    xh = reference(rom4, plant.U, GAP, orbit.x0, np.array([0.0, orbit.period_s / 2]))[0][:, -1]
    assert np.allclose(xh, -orbit.x0, atol=1e-8 * np.abs(orbit.x0).max())  # phi_{T/2}(x0) = -x0
    full = shoot(plant, orbit.x0, orbit.period_s, half_period_map=False)
    assert full.period_s == pytest.approx(orbit.period_s, rel=1e-11)
    assert np.allclose(np.sort_complex(full.multipliers), np.sort_complex(orbit.map_multipliers**2), atol=1e-8)


@pytest.mark.parametrize("ratio", [0.30, 0.70])
def test_orbit_scales_with_the_gap(rom4, U_f, ratio):
    """Each gap from its own run: x0/delta, period, RMS/delta and multipliers coincide."""
    orbits = {}
    for gap_deg in (1.15, 1.83, 2.12):
        hinge = FreeplayHinge.from_deg(gap_deg)
        plant = FreeplayPlant(rom4, ratio * U_f, hinge)
        orbits[gap_deg] = (orbit_from_run(plant, plant.simulate(edge_initial_state(rom4, hinge), 20.0, 5e-3)),
                           hinge.delta_hi)
    ref, d_ref = orbits[2.12]
    for o, d in orbits.values():
        assert o.period_s == pytest.approx(ref.period_s, rel=1e-9)
        assert np.allclose(o.x0 / d, ref.x0 / d_ref, rtol=1e-9, atol=1e-9 * np.abs(ref.x0 / d_ref).max())
        for name in DOF:
            assert o.rms[name] / d == pytest.approx(ref.rms[name] / d_ref, rel=1e-9)
        assert np.allclose(np.sort_complex(o.multipliers), np.sort_complex(ref.multipliers), atol=1e-9)


def test_preloaded_hinge_gives_a_different_orbit(rom4, U_f):
    delta = GAP.delta_hi
    K = rom4.section.K_beta
    pre = FreeplayHinge.preloaded(delta, 0.3 * K * delta, K)
    plant = FreeplayPlant(rom4, 0.7 * U_f, pre)
    orbit = orbit_from_run(plant, plant.simulate(edge_initial_state(rom4, pre), 30.0, 5e-3))
    assert not orbit.half_period_map  # no odd symmetry with a preload
    sym = FreeplayPlant(rom4, 0.7 * U_f, GAP)
    ref = orbit_from_run(sym, sym.simulate(edge_initial_state(rom4, GAP), 20.0, 5e-3))
    assert abs(orbit.rms["beta"] - ref.rms["beta"]) > 1e-2 * ref.rms["beta"]
    assert abs(orbit.mean["beta"] - pre.delta_lo - delta) > 1e-2 * delta  # not centred in its gap


def test_shooting_refuses_bad_input(rom4, U_f):
    plant = FreeplayPlant(rom4, 0.7 * U_f, GAP)
    x0 = edge_initial_state(rom4, GAP)
    with pytest.raises(ValueError, match="period_s"):
        shoot(plant, x0, -0.1)
    with pytest.raises(ValueError, match="section"):
        shoot(plant, x0, 0.1, section="middle")
    with pytest.raises(ValueError, match="shape"):
        shoot(plant, x0[:3], 0.1)
    pre = FreeplayHinge.preloaded(GAP.delta_hi, 0.01, rom4.section.K_beta)
    with pytest.raises(ValueError, match="symmetric"):
        shoot(FreeplayPlant(rom4, 0.7 * U_f, pre), x0, 0.1, half_period_map=True)
    slow = FreeplayPlant(rom4, 0.12 * U_f, GAP)  # the motion decays: the section is never crossed again
    with pytest.raises(ValueError, match="not crossed"):
        orbit_from_run(slow, slow.simulate(edge_initial_state(rom4, GAP), 20.0, 5e-3))
    with pytest.raises(ShootingError):
        shoot(plant, x0, 0.013, max_iter=2)  # a hopeless guess: a clear error, not a wrong orbit


def test_floquet_multipliers_are_section_independent(case):
    plant, orbit, _ = case
    lower = shoot(plant, -orbit.x0, orbit.period_s, section="lower")
    assert lower.period_s == pytest.approx(orbit.period_s, rel=1e-10)
    assert np.allclose(np.sort_complex(lower.multipliers), np.sort_complex(orbit.multipliers), atol=1e-8)
    assert math.isclose(lower.rms["beta"], orbit.rms["beta"], rel_tol=1e-9)


def test_shooting_from_a_short_run_shortens_a_trial_step_that_chatters(rom4):
    """From a 10 s run at 9.6797... m/s (0.4 U_f) a damped-Newton trial lands on a flight that chatters on
    an edge (the propagator refuses it); the step is shortened and shooting reaches the orbit a 40 s run gives."""
    U = 9.679708782205202  # the airspeed where the chattering trial was found (it needs these exact digits)
    short, long = (seed_orbit(rom4, GAP, U, t) for t in (10.0, 40.0))
    assert short.period_s == pytest.approx(long.period_s, rel=1e-10)
    assert np.abs(short.x0 - long.x0).max() <= 1e-9 * np.abs(long.x0).max()


def test_a_flight_that_overflows_gives_a_shooting_error_and_no_numpy_warning(rom4):
    """Above the flutter speed (1.2 U_f) a guess flown for 400 s diverges past the floating-point range. NumPy's
    overflow warning reached the caller, and the NaN residual passed the convergence test (NaN > tol is
    false): shooting went on to judge the 'orbit' and said it does not cross its section. Now the guess is
    refused as divergent: a ShootingError that says so, and no warning."""
    hinge = FreeplayHinge.from_deg(2.12)
    plant = FreeplayPlant(rom4, 1.2 * 24.1993, hinge)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ShootingError, match="did not converge .* the flight diverges"):
            shoot(plant, edge_initial_state(rom4, hinge), 400.0, scale=np.ones(plant.n))


def test_a_seed_shoots_on_the_other_edge_where_its_own_fails(rom4):
    """Asymmetric gap (-0.2 .. +5.0 deg) at 9.68 m/s (0.4 U_f): from the upper edge's section Newton stalls on
    the run's guess, and the seed reported no cycle; on the lower edge's section it converges. The seed is
    that orbit, and it closes on the exact plant."""
    hinge = FreeplayHinge(math.radians(-0.2), math.radians(5.0))
    U = 0.4 * 24.1993
    plant = FreeplayPlant(rom4, U, hinge)
    run = plant.simulate(edge_initial_state(rom4, hinge), 20.0, 5e-3)
    with pytest.raises(ShootingError):
        orbit_from_run(plant, run, "upper")
    o = seed_orbit(rom4, hinge, U, t_settle=20.0)
    assert o.section == "lower"
    peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 100).x[:6]).max(axis=1)
    assert np.abs((plant.transition(o.x0, o.period_s)[0][:6] - o.x0[:6]) / peak).max() < 1e-8



@pytest.mark.parametrize("m, expected", [(1e-8, 4), (-1e-8, 2)])
def test_edge_crossings_count_a_short_excursion_between_samples(m, expected):
    """beta = m + cos(2 pi (t - t_p)) over a unit period, edges at -0.5 and 1: the trough crosses the lower
    edge twice per period, and the peak (1 + m) the upper edge twice for any m > 0. With m = 1e-8 and the
    peak between two of 400 samples, no sample lies past the upper edge (the excursion lasts 3e-5 of the
    period, the samples are 2.5e-3 apart); the count, read from the turning points, has those crossings
    (as the margin of the peak does), and m = -1e-8 has none."""
    t = np.linspace(0.0, 1.0, 401)
    phase = 2 * np.pi * (t - (0.5 + 0.5 / 400))
    X = np.zeros((IBD + 1, t.size))
    X[IB], X[IBD] = m + np.cos(phase), -2 * np.pi * np.sin(phase)
    acc = -(2 * np.pi) ** 2 * np.cos(phase)
    assert np.all(X[IB] < 1.0)  # no sample past the upper edge
    _, _, margins, n_switches = sampled_signals(t, X, acc, FreeplayHinge(-0.5, 1.0), 1.0)
    assert n_switches == expected
    peak = margins[np.argmin(np.abs(margins))]  # (the trough's is 0.5 - m past the lower edge)
    assert np.sign(peak) == np.sign(m) and abs(peak - m) < 1e-9
