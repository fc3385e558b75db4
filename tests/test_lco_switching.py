"""Branch switching at symmetry-breaking and period-doubling points, checked on the exact plant and against
the cycles long simulations settle on."""

import math
from dataclasses import replace

import numpy as np
import pytest
from floquet_counts import unexplained_steps

from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import analyze
from aeroctl.lco.bifurcations import BifurcationPoint
from aeroctl.lco.branches import _switch, trace_branches
from aeroctl.lco.continuation import continue_orbit
from aeroctl.lco.shooting import ShootingError, orbit_from_run, shoot
from aeroctl.lco.switching import critical_direction, switch_branch

GAP = FreeplayHinge.from_deg(2.12)


def seed(model, U, t_end=30.0):
    plant = FreeplayPlant(model, U, GAP)
    return orbit_from_run(plant, plant.simulate(edge_initial_state(model, GAP), t_end, 5e-3))


@pytest.fixture(scope="module")
def symmetric(rom4, U_f):
    """The symmetric low-frequency branch from 0.3 U_f up through its symmetry-breaking point (0.385 U_f)."""
    return continue_orbit(rom4, GAP, seed(rom4, 0.3 * U_f), 0.29 * U_f, 0.40 * U_f, directions=(1,))


@pytest.fixture(scope="module")
def asymmetric(rom4, U_f):
    """The asymmetric branch of the cycle a run settles on at 0.40 U_f, with its period-doubling points."""
    return continue_orbit(rom4, GAP, seed(rom4, 0.40 * U_f), 0.38 * U_f, 0.47 * U_f)


def point(branch, kind):
    found = [b for b in branch.bifurcations if b.type == kind]
    assert found, f"no {kind} point on the branch"
    return found[0]


def test_the_critical_eigenvector_is_on_the_section_with_multiplier_minus_one(rom4, symmetric):
    sb = point(symmetric, "symmetry-breaking")
    v, mu = critical_direction(rom4, GAP, sb.orbit)
    assert mu == pytest.approx(-1.0, abs=1e-6)
    assert v[2] == 0.0 and np.linalg.norm(v) == pytest.approx(1.0)


def test_symmetry_breaking_switch_reaches_the_cycle_a_run_settles_on(rom4, U_f, symmetric):
    """Switching at the symmetry-breaking point gives the two mirror-image asymmetric cycles; continued to
    0.40 U_f, the branch holds the cycle a 40 s run from the gap edge settles on there (simulation: independent
    of shooting and continuation)."""
    sb = point(symmetric, "symmetry-breaking")
    a, b = (switch_branch(rom4, GAP, sb, eps=e) for e in (0.02, -0.02))
    assert not a.half_period_map and abs(a.mean["beta"]) > 1e-3 * a.rms["beta"]
    # the two sides are the mirror-image cycles (x -> -x); the step along v is symmetric to first order in eps
    assert a.mean["beta"] * b.mean["beta"] < 0 and abs(a.mean["beta"]) == pytest.approx(abs(b.mean["beta"]), rel=2e-2)
    assert a.period_s == pytest.approx(sb.orbit.period_s, rel=1e-3) and a.U == pytest.approx(sb.U, rel=1e-3)
    branch = continue_orbit(rom4, GAP, a, 0.38 * U_f, 0.41 * U_f)
    U = 0.40 * U_f
    near = branch.orbits[int(np.argmin(np.abs(branch.U - U)))]
    plant = FreeplayPlant(rom4, U, GAP)
    on_branch = shoot(plant, near.x0, near.period_s, half_period_map=False)
    met = analyze(plant.simulate(edge_initial_state(rom4, GAP), 40.0, 5e-3), GAP.delta_hi)
    assert met.regime == "lco"
    assert on_branch.period_s == pytest.approx(met.period_s, rel=1e-5)
    assert abs(on_branch.mean["beta"]) == pytest.approx(abs(met.mean["beta"]), rel=1e-3)


def test_a_step_the_corrector_cannot_take_is_retried_shorter_and_on_the_other_side(rom4, U_f, symmetric):
    """From eps = 3 (far beyond where Newton converges from the straight step) the shorter steps still give an
    asymmetric cycle, checked on the exact plant; where no step works, the error lists every step tried."""
    sb = point(symmetric, "symmetry-breaking")
    o = switch_branch(rom4, GAP, sb, eps=3.0)
    plant = FreeplayPlant(rom4, o.U, GAP)
    peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 400).x).max(axis=1)
    assert np.abs((plant.transition(o.x0, o.period_s)[0] - o.x0) / peak).max() < 1e-8
    assert not o.half_period_map and abs(o.mean["beta"]) > 1e-3 * o.rms["beta"]
    with pytest.raises(ShootingError, match=r"\+50: .*; -50: .*\+12\.5: .*-2\.5: "):
        switch_branch(rom4, GAP, sb, eps=50.0)


def test_period_doubling_switch_gives_a_cycle_of_twice_the_period(rom4, U_f, asymmetric):
    """On the exact plant (not the segment flow the corrector used): the new cycle closes after its period and
    not after half of it; its period is twice the old one's at the point."""
    pd = point(asymmetric, "period-doubling")
    new = switch_branch(rom4, GAP, pd, eps=0.02)
    assert new.period_s == pytest.approx(2 * pd.orbit.period_s, rel=1e-3)
    plant = FreeplayPlant(rom4, new.U, GAP)
    peak = np.abs(plant.simulate(new.x0, new.period_s, new.period_s / 400).x).max(axis=1)
    once = np.abs((plant.transition(new.x0, new.period_s)[0] - new.x0) / peak).max()
    half = np.abs((plant.transition(new.x0, new.period_s / 2)[0] - new.x0) / peak).max()
    assert once < 1e-8 and half > 1e-3
    branch = continue_orbit(rom4, GAP, new, 0.38 * U_f, 0.47 * U_f, max_points=150)
    assert any("half its period" in r for r in branch.end_reasons)  # it ends where it was born, not retraced
    assert all(o.period_s > 1.9 * pd.orbit.period_s for o in branch.orbits)


def test_switching_refuses_other_points_and_a_zero_step(rom4, symmetric):
    ns = point(symmetric, "neimark-sacker")
    with pytest.raises(ValueError, match="no branch to switch to"):
        switch_branch(rom4, GAP, ns)
    with pytest.raises(ValueError, match="eps must be nonzero"):
        switch_branch(rom4, GAP, point(symmetric, "symmetry-breaking"), eps=0.0)
    with pytest.raises(TypeError, match="BifurcationPoint"):
        switch_branch(rom4, GAP, ns.orbit)


def test_trace_branches_switches_to_the_asymmetric_branch_a_seed_finds(rom4, U_f):
    """Without the 0.40 U_f seed, switching at the symmetric branch's symmetry-breaking point (0.385 U_f) gives
    the asymmetric branch that the seed's run settles on: the same bifurcations, at the same airspeeds."""
    lo, hi = 0.1 * U_f, 1.05 * U_f
    seeded = trace_branches(rom4, GAP, [0.4 * U_f], lo, hi, t_settle=20.0).branches[0]
    found = trace_branches(rom4, GAP, [0.3 * U_f], lo, 0.62 * U_f, t_settle=20.0, switch=1)
    sb = [w for w in found.switched if w["type"] == "symmetry-breaking" and abs(w["U"] - 0.3854 * U_f) < 1e-3 * U_f]
    assert len(sb) == 1 and sb[0]["status"] == "ok"
    switched = found.branches[sb[0]["branch"]]
    key = sorted((b.type, b.U) for b in switched.bifurcations)
    ref = sorted((b.type, b.U) for b in seeded.bifurcations)
    assert [k[0] for k in key] == [r[0] for r in ref]
    assert np.allclose([k[1] for k in key], [r[1] for r in ref], rtol=1e-6)


def test_a_stable_period_doubled_cycle_attracts_runs_of_the_exact_plant(rom4, U_f, asymmetric):
    """The period-doubled branch born at 0.444 U_f has stable stretches (multipliers inside the circle; near
    0.435 and 0.49 U_f): a 40 s run started off its most stable cycle (1e-4 of each state) settles back
    on it, period and RMS to 1e-6."""
    pd = [b for b in asymmetric.bifurcations if b.type == "period-doubling" and b.U > 0.44 * U_f][0]
    branch = continue_orbit(rom4, GAP, switch_branch(rom4, GAP, pd), 0.38 * U_f, 0.52 * U_f)
    stable = [o for o in branch.orbits if o.stable and o.spectral_radius < 0.8]
    assert stable, "no stable stretch with spectral radius < 0.8"
    o = min(stable, key=lambda q: q.spectral_radius)
    plant = FreeplayPlant(rom4, o.U, GAP)
    met = analyze(plant.simulate(o.x0 * (1 + 1e-4), 40.0, 2e-3), GAP.delta_hi)
    assert met.regime == "lco"
    assert met.period_s == pytest.approx(o.period_s, rel=1e-6)
    assert met.rms["beta"] == pytest.approx(o.rms["beta"], rel=1e-6)


@pytest.fixture(scope="module")
def switched_twice(rom4, peters10):
    """The command line's default run with --switch 2 (unit gap, seeds as ratios of the Peters flutter speed)."""
    U_f = flutter_speed(peters10).speed_m_s
    seeds = [r * U_f for r in (0.3, 0.4, 0.5, 0.73, 0.95)]
    return U_f, trace_branches(rom4, FreeplayHinge.symmetric(1.0), seeds, 0.1 * U_f, 1.05 * U_f, switch=2)


@pytest.mark.slow
def test_no_period_doubled_branch_runs_along_the_branch_of_half_its_period(rom4, switched_twice):
    """Near the pitchfork a period-doubled branch meets the branch of half its period flown twice; the
    corrector once turned onto it and reported its stable stretch as a stable period-4 cycle. Every point of a
    switched full-period branch must not repeat itself after half its period (exact plant)."""
    _, found = switched_twice
    unit = FreeplayHinge.symmetric(1.0)
    doubled = {w["branch"] for w in found.switched if w["type"] == "period-doubling" and w["status"] == "ok"}
    assert len(doubled) >= 5
    for k in doubled:
        for o in found.branches[k].orbits:
            plant = FreeplayPlant(rom4, o.U, unit)
            peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 200).x[:6]).max(axis=1)
            half = np.abs((plant.transition(o.x0, o.period_s / 2)[0][:6] - o.x0[:6]) / peak).max()
            assert half > 1e-6, (k, o.U)


@pytest.mark.slow
def test_a_switch_onto_a_branch_already_traced_adds_none(switched_twice):
    """The asymmetric branch born at 0.9511 U_f ends at the symmetry-breaking point near 0.9966 U_f; switching
    there starts just beyond its last point and continues along it: reported as that branch, not a new one."""
    U_f, found = switched_twice
    sb = sorted((w for w in found.switched if w["type"] == "symmetry-breaking" and w["from"] == 0),
                key=lambda w: w["U"])
    first, last = [w for w in sb if 0.95 < w["U"] / U_f < 0.952], [w for w in sb if w["U"] / U_f > 0.996]
    assert len(first) == 1 and len(last) == 1
    assert last[0]["status"] == "ok (on an earlier branch)" and last[0]["branch"] == first[0]["branch"]


@pytest.mark.slow
def test_a_point_detected_but_not_located_is_not_switched_at(rom4, U_f, asymmetric):
    """A period-doubling point detected between two points but not located has no orbit at its root: no
    switch is tried there, and the report says why (a located one on the same branch is switched at)."""
    pd = point(asymmetric, "period-doubling")
    unlocated = BifurcationPoint(type="period-doubling", orbit=pd.orbit, multiplier=pd.multiplier, index=pd.index,
                                 located=False)
    branches = [replace(asymmetric, bifurcations=[unlocated])]
    (entry,) = _switch(rom4, GAP, branches, 0.38 * U_f, 0.47 * U_f, {}, 1)
    assert entry["branch"] is None and "not located" in entry["status"]
    assert len(branches) == 1


def test_a_branch_bending_sharply_at_a_grazing_is_followed_past_it(rom4, U_f, asymmetric):
    """The period-doubled branch born at 0.4045 U_f bends sharply at a grazing near 0.487 U_f (the switching
    sequence gains two crossings), where a step holding the airspeed lands back on the branch already traced.
    The shortest step is then taken once more with the airspeed free, and the branch runs on to its
    symmetry-breaking end near 0.494 U_f. Its points past the bend are period-2 cycles of the exact plant."""
    pd = [b for b in asymmetric.bifurcations if b.type == "period-doubling" and b.U < 0.41 * U_f][0]
    branch = continue_orbit(rom4, GAP, switch_branch(rom4, GAP, pd), 0.38 * U_f, 0.52 * U_f)
    assert not any("turned back" in r for r in branch.end_reasons)
    assert branch.U.max() > 0.49 * U_f
    o = branch.orbits[int(np.argmax(branch.U))]
    plant = FreeplayPlant(rom4, o.U, GAP)
    again = shoot(plant, o.x0, o.period_s, half_period_map=False)
    assert again.period_s == pytest.approx(o.period_s, rel=1e-9)
    peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 400).x[:6]).max(axis=1)
    assert np.abs((plant.transition(o.x0, o.period_s / 2)[0][:6] - o.x0[:6]) / peak).max() > 1e-3
    # across the bend a real multiplier passes -1 (the period-4 branch born at 0.4740 ends there); along the
    # previous secant no corrected point reaches the root, along the step's chord one does: located
    (pd2,) = [b for b in branch.bifurcations if b.type == "period-doubling" and 0.485 * U_f < b.U < 0.489 * U_f]
    assert pd2.located
    before, after = branch.orbits[pd2.index - 1], branch.orbits[pd2.index]

    def below_minus_one(orbit):  # real multipliers below -1, of the orbit shot again on the exact plant
        mu = shoot(FreeplayPlant(rom4, orbit.U, GAP), orbit.x0, orbit.period_s, half_period_map=False).map_multipliers
        return int(np.count_nonzero((np.abs(mu.imag) < 1e-9) & (mu.real < -1.0)))

    assert below_minus_one(before) - below_minus_one(after) == 1


@pytest.mark.slow
def test_multipliers_leave_the_circle_only_across_a_reported_event(switched_twice):
    """Over every step of every branch, the number of multipliers outside the unit circle changes only by the
    events reported in that step (a fold or a multiplier through +-1 moves one, a torus two): none missed,
    e.g. two real ones through -1 in one step, where det(M + I) keeps its sign. Two real multipliers meeting
    off the circle (and leaving the real axis) change nothing."""
    _, found = switched_twice
    for i, br in enumerate(found.branches):
        assert not unexplained_steps(br), i


def test_a_brief_excursion_between_two_samples_is_not_lost(rom4, U_f):
    """Asymmetric gap (-0.61, +1.041 deg): near a grazing of the period-doubled branch born at 0.4702 U_f the
    flap crossed an edge for less than one sample interval; the region check saw only the samples, the
    switching sequence kept its old crossings, and seven points were not cycles of the exact plant (closure
    6e-5 of the peaks). Every point of every branch closes on the exact plant."""
    hinge = FreeplayHinge(math.radians(-0.61), math.radians(1.041))
    found = trace_branches(rom4, hinge, [0.496 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0, switch=1)
    assert len(found.branches) >= 2 and any(w["type"] == "period-doubling" and w["status"] == "ok"
                                            for w in found.switched)
    for br in found.branches:
        for o in br.orbits:
            plant = FreeplayPlant(rom4, o.U, hinge)
            peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 100).x[:6]).max(axis=1)
            closure = np.abs((plant.transition(o.x0, o.period_s)[0][:6] - o.x0[:6]) / peak).max()
            assert closure < 1e-8, (o.U / U_f, closure)


@pytest.mark.slow
def test_a_period_doubled_branch_ends_where_it_meets_the_branch_of_half_its_period(switched_twice):
    """Beyond that period-doubling point the cycles are the same, half a period later, so by what the orbits
    are the branch goes straight back: the test for a branch turning back onto its cycles fired there first
    and ended two of these branches as "branch turned back". Every end of every period-doubled branch of the
    run is the meeting with the branch of half its period, or a symmetry-breaking point."""
    _, found = switched_twice
    doubled = {w["branch"] for w in found.switched if w["type"] == "period-doubling" and w["status"] == "ok"}
    for k in doubled:
        for r in found.branches[k].end_reasons:
            assert r.startswith(("reaches the branch of half its period", "reaches the symmetric branch")), (k, r)
