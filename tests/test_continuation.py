"""Branches of limit cycles by continuation: stability changes where the multipliers say, folds,
agreement with time simulation, gap scaling, bad input."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from floquet_counts import unexplained_steps

from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import analyze, sweep
from aeroctl.lco._corrector import Problem
from aeroctl.lco._turns import _cut_overlap, _retraces, _revisits
from aeroctl.lco.branches import hysteresis_interval, trace_branches
from aeroctl.lco.continuation import continue_orbit
from aeroctl.lco.segments import SequenceError
from aeroctl.lco.shooting import ShootingError, _orbit_scale, orbit_from_run, residual, shoot
from aeroctl.model import AeroelasticModel

GAP = FreeplayHinge.from_deg(2.12)


def seed(model, U, hinge=GAP, t_end=30.0):
    plant = FreeplayPlant(model, U, hinge)
    return orbit_from_run(plant, plant.simulate(edge_initial_state(model, hinge), t_end, 5e-3))


def near_point(branch, U):
    return branch.orbits[int(np.argmin(np.abs(branch.U - U)))]


@pytest.fixture(scope="module")
def high(rom4, U_f):
    """The high-frequency branch from 0.55 U_f, down to 0.45 U_f and up to 0.58 U_f."""
    return continue_orbit(rom4, GAP, seed(rom4, 0.55 * U_f), 0.45 * U_f, 0.58 * U_f)


@pytest.fixture(scope="module")
def low(rom4, U_f):
    """The low-frequency branch from 0.27 U_f down through its fold (and back up its unstable part)."""
    return continue_orbit(rom4, GAP, seed(rom4, 0.27 * U_f), 0.12 * U_f, 0.30 * U_f)


def multipliers_at(model, branch, U):
    """Spectral radius of the orbit re-shot at airspeed U from the nearest branch point."""
    o = near_point(branch, U)
    return shoot(FreeplayPlant(model, U, GAP), o.x0, o.period_s).spectral_radius


def test_neimark_sacker_where_the_multipliers_leave_the_unit_circle(rom4, U_f, high):
    ns = [b for b in high.bifurcations if b.type == "neimark-sacker"]
    assert len(ns) == 1
    b = ns[0]
    assert abs(b.multiplier.imag) > 0.1 and abs(b.multiplier) == pytest.approx(1.0, abs=1e-8)
    dU = 2e-3 * U_f
    assert multipliers_at(rom4, high, b.U + dU) < 1.0 < multipliers_at(rom4, high, b.U - dU)
    assert all(o.stable == (o.U > b.U) for o in high.orbits)  # stable exactly above the located point


def test_stable_branch_agrees_with_time_simulation(rom4, U_f, high):
    U = 0.53 * U_f
    plant = FreeplayPlant(rom4, U, GAP)
    run = plant.simulate(edge_initial_state(rom4, GAP), 40.0, 5e-3)
    met = analyze(run, GAP.delta_hi)
    o = near_point(high, U)
    orbit = shoot(plant, o.x0, o.period_s)  # the branch's orbit, at exactly this speed
    assert met.regime == "lco" and orbit.stable
    assert met.frequency_hz == pytest.approx(orbit.frequency_hz, rel=1e-6)
    for dof in ("h", "alpha", "beta"):
        assert met.rms[dof] == pytest.approx(orbit.rms[dof], rel=1e-4)


def test_fold_of_the_low_frequency_branch(rom4, U_f, low):
    folds = [b for b in low.bifurcations if b.type == "fold"]
    assert len(folds) == 1
    fold = folds[0]
    assert fold.multiplier == pytest.approx(1.0, abs=1e-6)
    assert low.U.min() >= fold.U - 1e-9 * U_f  # nothing below the fold on the branch
    dU = 2e-3 * U_f
    def real_near_one(o):  # the real multiplier of the solved map that passes through +1 at the fold
        mu = o.map_multipliers[np.abs(o.map_multipliers.imag) < 1e-9].real
        return mu[np.argmin(np.abs(mu - 1.0))]

    before, after = low.orbits[fold.index - 1], low.orbits[fold.index]  # the points on either side
    for o in (before, after):
        assert fold.U < o.U < fold.U + 1e-3 * U_f  # two cycles at each speed just above the fold
    assert np.sign(real_near_one(before) - 1.0) != np.sign(real_near_one(after) - 1.0)  # one through +1
    with pytest.raises(ShootingError):  # below the fold there is no cycle nearby
        shoot(FreeplayPlant(rom4, fold.U - dU, GAP), fold.orbit.x0, fold.orbit.period_s, max_iter=15)
    # the branch ends where its unstable part reaches the stops only tangentially: a grazing
    assert "end point" in low.end_reasons[0]
    end = low.orbits[0]
    assert end.edge_margins.max() < 0.05 * GAP.delta_hi
    assert end.rms["beta"] / GAP.delta_hi == pytest.approx(2**-0.5, abs=0.01)  # a sine of amplitude delta
    # ... at the flutter point of the linear plant with the flap spring released (inside the gap)
    free = flutter_speed(rom4.with_(flap_stiffness=0.0))
    assert end.U == pytest.approx(free.speed_m_s, rel=1e-4)
    assert end.frequency_hz == pytest.approx(free.frequency_hz, rel=1e-4)


def test_branch_scales_with_the_gap(rom4, U_f):
    """Two gaps continued independently from their own runs give the same normalised branch."""
    out = {}
    for gap_deg in (1.15, 2.12):
        hinge = FreeplayHinge.from_deg(gap_deg)
        br = continue_orbit(rom4, hinge, seed(rom4, 0.7 * U_f, hinge, 20.0), 0.6 * U_f, 0.8 * U_f,
                            max_points=6, directions=(1,), locate=False)
        out[gap_deg] = br
    a, b = out[1.15], out[2.12]
    da, db = a.hinge.delta_hi, b.hinge.delta_hi
    assert np.allclose(a.U, b.U, rtol=1e-9)
    assert np.allclose(a.rms("beta") / da, b.rms("beta") / db, rtol=1e-9)
    assert np.allclose(a.rms("h") / da, b.rms("h") / db, rtol=1e-9)
    assert np.allclose(a.frequency_hz, b.frequency_hz, rtol=1e-9)
    scaled = b.scaled(da / db)
    assert np.allclose(scaled.rms("alpha"), a.rms("alpha"), rtol=1e-9)


def test_continuation_refuses_bad_input(rom4, U_f, high):
    start = high.orbits[len(high.orbits) // 2]
    with pytest.raises(ValueError, match="U_min"):
        continue_orbit(rom4, GAP, start, -1.0, U_f)
    with pytest.raises(ValueError, match="inside"):
        continue_orbit(rom4, GAP, start, 0.9 * U_f, U_f)
    with pytest.raises(ValueError, match="directions"):
        continue_orbit(rom4, GAP, start, 0.1 * U_f, U_f, directions=(2,))
    with pytest.raises(TypeError, match="PeriodicOrbit"):
        continue_orbit(rom4, GAP, "orbit", 0.1 * U_f, U_f)


@pytest.mark.slow
def test_fold_and_end_point_bracket_the_sweep_hysteresis(rom4, U_f, low):
    """Down sweep keeps the low-frequency LCO to the lowest stable point of the branch; the up sweep
    from the gap edge starts it where the unstable part ends (the free flap's own flutter)."""
    step = 0.01
    ratios = np.round(np.arange(0.12, 0.30001, step), 4)
    up = sweep(rom4, GAP, ratios * U_f, U_f=U_f, t_transient=30.0, t_record=20.0)
    down = sweep(rom4, GAP, ratios * U_f, direction="down", U_f=U_f, t_transient=30.0, t_record=20.0)
    osc_up = [r for r, m in zip(up.U_ratio, up.metrics) if m.regime != "decay"]
    osc_down = [r for r, m in zip(down.U_ratio, down.metrics) if m.regime != "decay"]
    lowest_stable = min(o.U for o in low.orbits if o.stable) / U_f
    end = low.orbits[0].U / U_f
    assert min(osc_down) == pytest.approx(lowest_stable, abs=step)
    assert min(osc_up) == pytest.approx(end, abs=step)
    assert min(osc_down) < min(osc_up)  # hysteresis


def test_hysteresis_interval_from_the_branch(rom4, U_f, low):
    free = flutter_speed(rom4.with_(flap_stiffness=0.0)).speed_m_s
    lo, hi = hysteresis_interval([low], free)
    assert hi == free and lo <= min(o.U for o in low.orbits if o.stable)  # out to the located bound
    assert 0.15 * U_f < lo < 0.18 * U_f  # between the fold and the lowest stable points
    at = next(b.orbit for b in low.bifurcations if b.U == lo)  # the bound is a located point of the branch
    dU = 1e-3 * U_f  # the cycle re-shot from it on either side: stability begins exactly there
    radius = [shoot(FreeplayPlant(rom4, lo + d, GAP), at.x0, at.period_s).spectral_radius for d in (dU, -dU)]
    assert radius[0] < 1.0 < radius[1]


def test_trace_branches_uses_the_given_executor_and_drops_duplicates(rom4, U_f, counting_executor):
    Counting = counting_executor
    seeds = [0.68 * U_f, 0.72 * U_f, 0.13 * U_f]  # two on one branch, one that decays
    with Counting(max_workers=2) as ex:
        found = trace_branches(rom4, GAP, seeds, 0.1 * U_f, 0.8 * U_f, executor=ex, t_settle=20.0,
                               max_points=10)
    assert Counting.submitted == 3
    assert len(found.branches) == 1
    assert [s["branch"] for s in found.seeds] == [0, 0, None]
    assert "no cycle" in found.seeds[2]["status"]
    with pytest.raises(TypeError, match="step"):
        trace_branches(rom4, GAP, seeds, 0.6 * U_f, 0.8 * U_f, step=0.1)
    with pytest.raises(ValueError, match="seed"):
        trace_branches(rom4, GAP, [0.9 * U_f], 0.6 * U_f, 0.8 * U_f)


def test_asymmetric_cycle_and_its_symmetry_breaking_point(rom4, U_f):
    """At 0.40 U_f the clean cycle of the sweeps is asymmetric (the symmetric one is unstable there); its branch,
    followed down, ends on a symmetric orbit whose half-period map has a multiplier -1: the pitchfork."""
    plant = FreeplayPlant(rom4, 0.40 * U_f, GAP)
    run = plant.simulate(edge_initial_state(rom4, GAP), 60.0, 5e-3)
    asym = orbit_from_run(plant, run)
    met = analyze(run, GAP.delta_hi, plant=plant)
    assert not asym.half_period_map and asym.stable
    assert met.regime == "lco" and asym.period_s == pytest.approx(met.period_s, rel=1e-5)
    assert asym.mean["beta"] == pytest.approx(met.mean["beta"], rel=1e-3)
    assert abs(asym.mean["beta"]) > 0.2 * GAP.delta_hi  # off-centre: the symmetry is broken
    sym = shoot(plant, asym.x0, asym.period_s, half_period_map=True)
    assert abs(sym.mean["beta"]) < 1e-9 * GAP.delta_hi and not sym.stable
    br = continue_orbit(rom4, GAP, asym, 0.37 * U_f, 0.41 * U_f, directions=(-1,), locate=False)
    assert "symmetry-breaking" in br.end_reasons[0]
    end = br.orbits[0]
    at_end = shoot(FreeplayPlant(rom4, end.U, GAP), end.x0, end.period_s, half_period_map=True)
    assert np.min(np.abs(at_end.map_multipliers + 1.0)) < 0.05  # a half-map multiplier at -1 there


@pytest.mark.slow
def test_every_located_stability_change_is_one_on_both_sides(rom4, U_f):
    """Each Neimark-Sacker, period-doubling and symmetry-breaking point of the symmetric low-frequency branch and of
    the asymmetric branch: the orbit re-shot just below and just above has a different number of multipliers outside
    the unit circle (two for a complex pair, one for a real multiplier); each grazing changes the contacts."""
    found = trace_branches(rom4, GAP, [0.3 * U_f, 0.4 * U_f], 0.12 * U_f, 0.62 * U_f)
    checked = 0
    for br in found.branches:
        for b in br.bifurcations:
            o, dU = b.orbit, 3e-4 * U_f
            if b.type in ("neimark-sacker", "period-doubling", "symmetry-breaking"):
                sides = [shoot(FreeplayPlant(rom4, o.U + s * dU, GAP), o.x0, o.period_s,
                               half_period_map=o.half_period_map) for s in (-1, 1)]
                counts = [int(np.count_nonzero(np.abs(x.map_multipliers) > 1)) for x in sides]
                assert abs(counts[0] - counts[1]) == (2 if b.type == "neimark-sacker" else 1), (b.type, b.U / U_f)
                checked += 1
            elif b.type == "grazing" and np.abs(o.edge_margins).min() > 0:
                assert np.abs(o.edge_margins).min() < 1e-6 * GAP.delta_hi  # a turning point on the edge
    assert checked >= 6


def test_torus_point_next_to_the_end_point_does_not_depend_on_the_step(rom4, U_f):
    """The high-frequency branch from 0.5 U_f down through its fold (0.396 U_f) and up its unstable part to the
    grazing end point: its Neimark-Sacker point near 0.512 U_f is found, at the same airspeed, with short steps
    and with steps long enough that a pair inside the circle meets on the real axis in the step that holds it
    (which hides it from the bialternate product)."""
    start = seed(rom4, 0.5 * U_f)
    found = []
    for ds_max in (0.1, 0.5):
        br = continue_orbit(rom4, GAP, start, 0.35 * U_f, 0.6 * U_f, ds_max=ds_max, directions=(-1,))
        ns = [b for b in br.bifurcations if b.type == "neimark-sacker" and b.U > 0.51 * U_f]
        assert len(ns) == 1, ds_max
        assert abs(ns[0].multiplier) == pytest.approx(1.0, abs=1e-6)
        found.append(ns[0].U)
    assert found[1] == pytest.approx(found[0], rel=1e-7)


def test_jacobian_at_a_point_off_the_current_sequence(rom4, U_f):
    """A point whose current switching sequence does not hold (here: one more segment, of rounding length, at
    the end) gets the Jacobian of its own sequence, the one read on the exact plant, instead of an error."""
    start = seed(rom4, 0.55 * U_f)
    prob = Problem(rom4, GAP, start, _orbit_scale(FreeplayPlant(rom4, start.U, GAP), start.x0, start.period_s))
    v = prob.pack(start.x0, start.period_s / 2 if start.half_period_map else start.period_s, start.U)
    right = prob.jacobian_at(v)
    # independent: the exact plant's shooting Jacobian, and a central difference of its residual in U
    x, tau, U = prob.unpack(v)
    n, s = prob.n, prob.s
    J = residual(FreeplayPlant(rom4, U, GAP), x, tau, start.half_period_map)[1]
    F_hi, F_lo = (residual(FreeplayPlant(rom4, U * (1 + e), GAP), x, tau, start.half_period_map)[0]
                  for e in (1e-5, -1e-5))
    exact = np.column_stack([J, (F_hi - F_lo) / (2e-5 * U)]) * s[None, :] / s[:n, None]
    assert np.allclose(right[:, :n], exact[:, :n], rtol=0, atol=1e-10 * np.abs(exact).max())
    assert np.allclose(right[:, n], exact[:, n], rtol=0, atol=1e-5 * np.abs(exact[:, n]).max())  # (difference)
    regions, durations = prob.seq
    prob.seq = (regions + (1 if regions[-1] != 1 else 2,), np.append(durations, 1e-16))
    with pytest.raises(SequenceError):
        prob.evaluate(v)
    assert np.allclose(prob.jacobian_at(v), right, rtol=0, atol=1e-9 * np.abs(right).max())
    assert prob.seq[0] == regions


def _reach(model, hinge, o):
    """Largest and smallest beta over one period of the orbit, on the exact plant [rad]."""
    beta = FreeplayPlant(model, o.U, hinge).simulate(o.x0, o.period_s, o.period_s / 2000).x[2]
    return beta.max(), beta.min()


def test_a_preloaded_gap_s_loop_is_traced_once_across_a_change_of_section(rom4, U_f):
    """A gap offset from zero (0.45 .. 4.0 deg, a preload): the branch of the 0.77 U_f cycle (two contacts per
    period) is a closed loop. Its two-contact sheet meets a one-contact sheet (the lower stop only) at two
    grazings of the upper edge, near 0.407 and 0.884 U_f. On the upper edge's section the continuation could
    not pass them: it ran round the arc to max_points (801 points), then stopped at the grazings. It now goes
    on along the lower edge's section and closes the loop on the start's cycle: one lap, no cycle or event
    twice, every tenth point a cycle of the exact plant; past the change the orbits no longer reach beyond the
    upper edge on the one-contact sheet."""
    hinge = FreeplayHinge(math.radians(0.45), math.radians(4.0))
    (br,) = trace_branches(rom4, hinge, [0.77 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert all(r.startswith("closed loop") for r in br.end_reasons)
    first, last = br.orbits[0], br.orbits[-1]
    for k in ("h", "alpha", "beta"):
        assert last.rms[k] == pytest.approx(first.rms[k], rel=1e-7)
    assert last.U == pytest.approx(first.U, rel=1e-9) and last.period_s == pytest.approx(first.period_s, rel=1e-9)
    sections = {o.section for o in br.orbits}
    assert sections == {"upper", "lower"}
    assert 0.39 < br.U.min() / U_f < 0.41 and 0.87 < br.U.max() / U_f < 0.90
    one_contact = [o for o in br.orbits if o.n_switches == 2 and o.section == "lower"]
    assert len(one_contact) > 20
    for o in one_contact[::5]:
        top, bottom = _reach(rom4, hinge, o)
        assert top < hinge.delta_hi and bottom < hinge.delta_lo  # the lower stop only
    key = np.array([[o.U / U_f, o.period_s / first.period_s, o.rms["beta"] / first.rms["beta"]]
                    for o in br.orbits[:-1]])
    gaps = [np.abs(key[i + 1:] - key[i]).max(axis=1).min() for i in range(len(key) - 1)]
    assert min(gaps) > 1e-6  # one lap
    events = sorted((b.type, b.U / U_f) for b in br.bifurcations)
    assert all(not (a[0] == b[0] and abs(a[1] - b[1]) < 1e-5) for a, b in zip(events, events[1:]))
    for o in br.orbits[::10]:
        plant = FreeplayPlant(rom4, o.U, hinge)
        peak = np.abs(plant.simulate(o.x0, o.period_s, o.period_s / 100).x[:6]).max(axis=1)
        assert np.abs((plant.transition(o.x0, o.period_s)[0][:6] - o.x0[:6]) / peak).max() < 1e-8


def test_a_loop_back_to_its_cycle_at_another_section_crossing_closes_there(rom4, U_f):
    """From 0.409 U_f (gap 2.12 deg) runs settle on a 1.24 Hz cycle that crosses its section more than once
    per period; its branch is a loop between folds near 0.403 and 0.415 U_f that comes back to the same cycle
    at another crossing (another x0). It was traced four laps (eight folds) before coming back to the start's
    own crossing; it now closes after one lap, on the start's cycle."""
    (br,) = trace_branches(rom4, GAP, [0.409 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert all(r.startswith("closed loop") for r in br.end_reasons)
    folds = sorted(b.U / U_f for b in br.bifurcations if b.type == "fold")
    assert len(folds) == 2 and 0.400 < folds[0] < 0.405 and 0.413 < folds[1] < 0.418
    first, last = br.orbits[0], br.orbits[-1]
    assert last.U == pytest.approx(first.U, rel=1e-9) and last.period_s == pytest.approx(first.period_s, rel=1e-9)
    assert last.rms["beta"] == pytest.approx(first.rms["beta"], rel=1e-7)


def test_a_branch_leaving_its_section_goes_on_along_the_other_edge(rom4, U_f):
    """Asymmetric gap (-1.287 .. +1.717 deg), branch of the 0.607 U_f cycle, shot on the upper edge: near
    0.4876 U_f a turning point of beta reaches that edge, its up and down crossings merge, and beyond it the
    orbit no longer reaches the upper stop. The corrector then found the same cycles again from the other
    crossing (the unknowns go on, the cycles go back) and retraced the branch, every event twice; it then
    stopped there. It now goes on along the lower edge's section, on the one-contact sheet up to its end point
    near 0.513 U_f (the orbit touching the lower stop only tangentially): no cycle or event twice, and the
    orbits past the change stay below the upper edge (exact plant)."""
    hinge = FreeplayHinge(math.radians(-1.287), math.radians(1.717))
    (br,) = trace_branches(rom4, hinge, [0.607 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert br.end_reasons[0].startswith("end point") and not any("turned back" in r for r in br.end_reasons)
    lower = [o for o in br.orbits if o.section == "lower"]  # the one-contact sheet, up to its end point
    assert len(lower) > 10 and all(0.487 < o.U / U_f < 0.52 for o in lower)
    for o in lower[5::10]:
        assert _reach(rom4, hinge, o)[0] < hinge.delta_hi
    key = np.array([[o.U / U_f, o.period_s, o.rms["beta"] / hinge.half_width] for o in br.orbits])
    gaps = [np.abs(key[i + 2:] - key[i]).max(axis=1).min() for i in range(len(key) - 2)]
    assert min(gaps) > 1e-6
    events = sorted((b.type, b.U / U_f) for b in br.bifurcations)
    assert all(not (a[0] == b[0] and abs(a[1] - b[1]) < 1e-5) for a, b in zip(events, events[1:]))


def test_a_torus_point_next_to_a_grazing_is_located(rom4, U_f):
    """Asymmetric gap (-1.503 .. +1.106 deg), branch of the 0.752 U_f cycle: within one step a complex pair
    outside the circle meets on the real axis, the orbit grazes an edge (0.48614 U_f) and just past it the pair,
    complex again, enters the circle. Its test functions flip at the collisions, not there, and the point was
    dropped; the count of multipliers outside the circle, bisected, finds it. Re-shot 5e-6 U_f to either side
    on the exact plant, two multipliers leave the circle."""
    hinge = FreeplayHinge(math.radians(-1.503), math.radians(1.106))
    (br,) = trace_branches(rom4, hinge, [0.752 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    ns = [b for b in br.bifurcations if b.type == "neimark-sacker" and 0.485 < b.U / U_f < 0.487]
    assert len(ns) == 1 and ns[0].located
    o, dU = ns[0].orbit, 5e-6 * U_f
    assert abs(abs(ns[0].multiplier) - 1.0) < 1e-5 and abs(ns[0].multiplier.imag) > 0.05
    sides = [shoot(FreeplayPlant(rom4, o.U + s * dU, hinge), o.x0, o.period_s, half_period_map=False)
             for s in (-1, 1)]
    counts = [int(np.count_nonzero(np.abs(x.map_multipliers) > 1)) for x in sides]
    assert abs(counts[0] - counts[1]) == 2


def test_an_asymmetric_gap_s_branch_ends_on_the_linear_oscillation_it_is_born_from(rom4, U_f):
    """Asymmetric gap (-1.700 .. +0.541 deg), branch of the 0.734 U_f cycle, down to the orbit that touches the
    upper stop only tangentially. The end-point test asked every turning point to lie near an edge (true on a
    symmetric gap), but here the far turning point lies inside the gap, so the end was reported as "branch
    turned back". The end orbit is the free-flap linear plant's neutral oscillation: that plant has an
    eigenvalue there on the imaginary axis at the orbit's frequency."""
    hinge = FreeplayHinge(math.radians(-1.7), math.radians(0.541))
    (br,) = trace_branches(rom4, hinge, [0.734 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert br.end_reasons[0].startswith("end point")
    end = br.orbits[0]
    top, bottom = _reach(rom4, hinge, end)
    assert abs(top - hinge.delta_hi) < 1e-3 * hinge.half_width and bottom > hinge.delta_lo  # one stop, touched
    lam = np.linalg.eigvals(rom4.with_(flap_stiffness=0.0).state_matrices(end.U)[0])
    k = np.argmin(np.abs(lam.imag - 2 * np.pi * end.frequency_hz))
    assert abs(lam[k].imag / (2 * np.pi * end.frequency_hz) - 1) < 1e-4 and abs(lam[k].real) < 1e-4 * lam[k].imag


def test_a_cycle_with_two_crossings_close_together_is_not_a_closed_loop_at_once(rom4, U_f):
    """The asymmetric cycle at 0.438 U_f crosses the upper edge twice within a brief excursion; its two
    crossings lie close together, the first step passed the second, and the branch was reported as a closed
    loop of two points. Closing needs the branch to have left its start: from 0.438 U_f it is the same branch
    as from 0.40 U_f, from one symmetry-breaking point to the other, with the same bifurcations."""
    a, b = (trace_branches(rom4, GAP, [r * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches[0]
            for r in (0.438, 0.40))
    assert all(r.startswith("reaches the symmetric branch") for r in a.end_reasons)
    ev_a, ev_b = (sorted((x.type, x.U / U_f) for x in br.bifurcations) for br in (a, b))
    assert [t for t, _ in ev_a] == [t for t, _ in ev_b]
    assert np.allclose([u for _, u in ev_a], [u for _, u in ev_b], atol=1e-6)


def test_a_branch_back_at_its_start_against_the_way_it_left_is_not_a_loop(rom4, U_f):
    """Asymmetric gap (-0.607 .. +2.312 deg), branch of the cycle a 20 s run settles on at 8.05836 m/s (0.333
    U_f): at a grazing of its section's edge (0.2051 U_f) the turn was not caught (its reversal lies off the
    points traced by more than the test allows), the branch came back over its cycles to the start and was
    reported as a closed loop of 108 points. A loop arrives at its start the way it left; this one arrived
    against it, so the trace is cut at its sharpest turn, handed to the other edge, and goes on: no cycle
    visited twice, no closed loop. (Nearby seeds stall: the motion there is not periodic.)"""
    hinge = FreeplayHinge(math.radians(-0.607), math.radians(2.312))
    (br,) = trace_branches(rom4, hinge, [8.0583575], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert not any(r.startswith("closed loop") for r in br.end_reasons)
    assert {o.section for o in br.orbits} == {"upper", "lower"}
    key = np.array([[o.U / U_f, o.period_s, o.rms["beta"] / hinge.half_width] for o in br.orbits])
    assert all(np.abs(key[j + 10:] - key[j]).max(axis=1).min() > 1e-5 for j in range(len(key) - 10))
    events = sorted((b.type, b.U / U_f) for b in br.bifurcations)
    assert all(not (a[0] == b[0] and abs(a[1] - b[1]) < 1e-5) for a, b in zip(events, events[1:]))


def test_a_fold_at_a_grazing_is_no_retrace_where_the_period_goes_on():
    """Keys (log U, log T, log RMS) along a branch: airspeed and amplitude fall by a percent a step while the
    period falls by 1e-4. A step where airspeed and amplitude turn back and the period goes on falling (a
    fold touching a grazing: other cycles) is no retrace, though by the raw cosine it reverses (-0.99); a step
    back onto the points traced, every measure reversed, is one."""
    s = np.arange(8.0)
    keys = [np.array([-0.01 * k, -1e-4 * k, -0.01 * k, -0.012 * k]) for k in s]
    fold = keys[-1] + np.array([0.006, -1e-4, 0.006, 0.007])
    back = keys[-1] + 0.6 * (keys[-2] - keys[-1])
    assert float((fold - keys[-1]) @ (keys[-1] - keys[-2])) < -0.99 * np.linalg.norm(fold - keys[-1]) * \
        np.linalg.norm(keys[-1] - keys[-2])
    assert not _retraces(keys, fold)
    assert _retraces(keys, back)


def test_a_fold_next_to_a_grazing_near_flutter_is_passed(U_f_peters):
    """ROM + static correction (M = 4), the paper's gap, main branch up from 0.3 U_f: near 0.9953 U_f a fold
    of cycles lies next to a grazing (one step passed both). Past it amplitude and airspeed turn back together
    while the period goes on, and the step was taken for a retrace of the cycles traced: the branch ended as
    "branch turned back" near 0.9968 U_f. It now goes on to the amplitude bound, as the other models'
    branches do. The fold is located with a multiplier +1, and just above it two distinct cycles exist on the
    exact plant (re-shot there from the points either side of the fold: other switches per period)."""
    model = AeroelasticModel(kind="rom-sc", M=4)
    U_f = U_f_peters
    (br,) = trace_branches(model, GAP, [0.3 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    assert br.end_reasons[1].startswith("amplitude bound") and not any("turned back" in r for r in br.end_reasons)
    (fold,) = [b for b in br.bifurcations if b.type == "fold" and 0.995 < b.U / U_f < 0.996]
    assert fold.located and abs(fold.multiplier - 1.0) < 1e-6
    U = fold.U + 1e-4 * U_f
    plant = FreeplayPlant(model, U, GAP)
    sides = [min(part, key=lambda o: abs(o.U - U)) for part in (br.orbits[fold.index - 4:fold.index],
                                                               br.orbits[fold.index:fold.index + 4])]
    a, b = (shoot(plant, o.x0, o.period_s) for o in sides)
    assert a.n_switches != b.n_switches and abs(a.period_s / b.period_s - 1) > 1e-5


def _crossings(model, hinge, o, edge):
    """Crossings of ``beta = edge`` per period, on the exact plant."""
    beta = FreeplayPlant(model, o.U, hinge).simulate(o.x0, o.period_s, o.period_s / 4000).x[2]
    side = np.sign(beta[1:] - edge)
    return int(np.count_nonzero(side != np.roll(side, -1)))


def _edge_crossings(model, hinge, o):
    """Crossings of both gap edges per period, on the exact plant."""
    return _crossings(model, hinge, o, hinge.delta_lo) + _crossings(model, hinge, o, hinge.delta_hi)


def _closed_crossings(model, hinge, o):
    """:func:`_edge_crossings` of an orbit that closes up after one period on the exact plant (asserted)."""
    x1 = FreeplayPlant(model, o.U, hinge).transition(o.x0, o.period_s)[0]
    assert np.abs(x1[:6] - o.x0[:6]).max() < 1e-8 * np.abs(o.x0[:6]).max()
    return _edge_crossings(model, hinge, o)


def test_a_branch_whose_start_crossing_merges_goes_on_from_another_crossing_of_the_same_edge(rom4, U_f):
    """Preloaded gap (0.362 .. 2.410 deg), the period-doubled branch born at 0.4317 U_f, shot on the lower
    edge: near 0.3208 U_f a small excursion of beta below the lower edge shrinks to a turning point on it, and
    the orbit's start crossing merges with the next one. The orbit never reaches the upper edge, so no other
    section could take it, and the branch ended "branch turned back" there; the period-doubled branch born at
    0.4047 U_f ended at the same grazing, and one branch was reported as two. The cycle is now shot again
    from its other crossing of the lower edge (the deep excursion into that stop) and the branch goes on:
    one branch from one period-doubling point to the other, both sides of the grazing closing on the exact
    plant, with four and with two crossings of the lower edge per period, and no cycle visited twice."""
    hinge = FreeplayHinge(0.006322474733617271, 0.042056823536132264)
    found = trace_branches(rom4, hinge, [0.6892 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0, switch=1)
    assert not any("turned back" in r for b in found.branches for r in b.end_reasons)
    (pd,) = [b for b in found.branches if not b.end_reasons[0].startswith("closed")]
    assert all(r.startswith("reaches the branch of half its period") for r in pd.end_reasons)
    assert [w["status"] for w in found.switched] == ["ok", "ok (on an earlier branch)"]
    near = [o for o in pd.orbits if abs(o.U / U_f - 0.3208) < 0.003]
    counts = {_crossings(rom4, hinge, o, hinge.delta_lo) for o in near}
    assert {2, 4} <= counts
    for o in pd.orbits[::15]:
        x_end = FreeplayPlant(rom4, o.U, hinge).transition(o.x0, o.period_s)[0]
        assert np.abs(x_end[:6] - o.x0[:6]).max() < 1e-7 * np.abs(o.x0[:6]).max()
    key = np.array([[o.U / U_f, o.period_s, o.rms["beta"] / hinge.half_width] for o in pd.orbits])
    assert all(np.abs(key[j + 10:] - key[j]).max(axis=1).min() > 1e-5 for j in range(len(key) - 10))



@pytest.mark.slow
def test_a_small_cycle_about_one_edge_goes_on_from_another_crossing_where_its_start_grazes(rom4, U_f):
    """Preloaded gap (0.0146 .. 4.402 deg), seeds 12.4821 and 12.7478 m/s, period-doubling branches switched:
    the period-doubled cycles about the lower edge are small (RMS of beta near 0.01-0.02 half-gaps), so every
    turning point of theirs lies within 0.05 half-gaps of that edge, and no crossing counted as away from the
    grazing where the start crossing merges with the next (near 0.3208 and 0.9841 U_f). No crossing took the
    cycle over there, and three branches ended "branch turned back". A grazing turning point is now also
    judged against the orbit's own widest turn from the edge: the cycle is shot again from its other
    crossing, and each branch goes on through the grazing, the cycles either side closing up on the exact
    plant with four and two crossings of the lower edge per period, no cycle visited twice, and every step's
    change in the count of multipliers outside the circle one its events account for."""
    hinge = FreeplayHinge(0.00025492298545056987, 0.07682383637928876)
    found = trace_branches(rom4, hinge, [12.482087025805539, 12.747797551519733], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0, switch=1)
    assert not any("turned back" in r for b in found.branches for r in b.end_reasons)
    for U_g in (0.32082, 0.98415):
        ((br, g),) = [(br, b) for br in found.branches for b in br.bifurcations
                      if b.type == "grazing" and abs(b.U / U_f - U_g) < 1e-4]
        either = br.orbits[g.index - 1:g.index + 1]
        assert all(o.rms["beta"] < 0.05 * hinge.half_width for o in either)
        assert sorted(_closed_crossings(rom4, hinge, o) for o in either) == [2, 4]
    for br in found.branches:
        key = np.array([[o.U / U_f, o.period_s, o.rms["beta"] / hinge.half_width] for o in br.orbits])
        start = 3 if br.end_reasons[0].startswith("closed") else 0
        assert all(np.abs(key[j + 10:] - key[j]).max(axis=1).min() > 1e-5 for j in range(start, len(key) - 10))
        assert not unexplained_steps(br)


@pytest.mark.slow
def test_a_handover_just_short_of_a_fold_at_a_grazing_takes_shorter_first_steps(rom4, U_f):
    """Preloaded gap (0.154 .. 1.569 deg), seeds 6.32756 and 10.80155 m/s: the branch of the 0.26 U_f cycle,
    shot on the upper edge, runs up to 0.179382 U_f where its turning point beyond that edge shrinks onto it
    (4 -> 2 edge crossings per period) and the branch folds within 1e-7 U_f of the grazing. Handed over to
    the lower edge 2e-4 half-gaps short of it, the first step along the tangent overshot the fold, where
    there is no cycle; only the way back converged, and the branch ended "branch turned back". Now a first
    step that fails is tried shorter: the branch passes the fold and the grazing onto the 2-crossing cycles.
    Either side of the located pair, on the exact plant, the cycles close up with 4 and 2 crossings and the
    real multiplier nearest +1 lies on opposite sides of 1 (shot again from the orbit's state)."""
    hinge = FreeplayHinge(0.0026928403791082202, 0.02738669921452727)
    found = trace_branches(rom4, hinge, [6.327560419380259, 10.801554766786634], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0)
    assert not any("turned back" in r for b in found.branches for r in b.end_reasons)
    ((br, g),) = [(br, b) for br in found.branches for b in br.bifurcations
                  if b.type == "grazing" and abs(b.U / U_f - 0.179382) < 1e-5]
    assert any(b.type == "fold" and b.located and abs(b.U - g.U) < 1e-6 * U_f for b in br.bifurcations)
    either = br.orbits[g.index - 1:g.index + 1]
    assert sorted(_closed_crossings(rom4, hinge, o) for o in either) == [2, 4]
    near_one = []
    for o in either:
        mu = shoot(FreeplayPlant(rom4, o.U, hinge), o.x0, o.period_s, section=o.section).map_multipliers
        real = mu[np.abs(mu.imag) < 1e-9].real
        near_one.append(real[np.argmin(np.abs(real - 1.0))])
    assert (near_one[0] - 1.0) * (near_one[1] - 1.0) < 0
    assert not unexplained_steps(br)


@pytest.mark.slow
def test_a_direction_that_came_onto_the_other_one_s_cycles_unseen_is_cut_where_it_did(rom4, U_f):
    """Asymmetric gap (-1.473 .. +1.036 deg), seeds 9.5148 and 13.7948 m/s: the branch of the 0.393 U_f cycle
    (18 edge crossings per period) is a loop. Round a bend at grazings near 0.3985 U_f its first direction
    took steps long enough that its chords pass off the cycles by up to a third of a step of the second
    direction, which came back onto those cycles in short steps and went on along them for six points before
    it landed within 2 % of a step of a chord. On the way it found the period doubling at 0.39813 U_f again
    (reported once: the same orbit), and its step's change in the count of multipliers outside the circle
    was left unexplained. The second direction is now cut before the step of its first event the first one
    found too: the period doubling once, and every step's count one its events account for."""
    hinge = FreeplayHinge(-0.025709043389949622, 0.01808953454773288)
    found = trace_branches(rom4, hinge, [9.514849526702637, 13.794818129151553], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0)
    (br,) = [br for br in found.branches if any(abs(b.U / U_f - 0.39813) < 1e-4 for b in br.bifurcations)]
    assert len([b for b in br.bifurcations if b.type == "period-doubling" and abs(b.U / U_f - 0.39813) < 1e-4]) == 1
    assert not unexplained_steps(br)


def test_a_second_trace_is_cut_only_before_an_event_the_first_one_found_beyond_its_first_step():
    """The overlap cut on stand-in orbits (airspeed and period are what makes two orbits the same): a second
    trace whose step 5 re-finds the first trace's period doubling keeps its points 0-4 and its earlier
    events; one re-finding an event of another type, or at another orbit (1e-5 off in airspeed), is kept
    whole; so is one whose own first step holds the shared event (both directions leave the start there)."""
    def orbit(U):
        return SimpleNamespace(U=U, period_s=0.5)

    def event(kind, U, index):
        return SimpleNamespace(type=kind, orbit=orbit(U), index=index)

    first = [event("period-doubling", 10.0, 7), event("fold", 9.0, 12)]
    points = [orbit(10.0 + 0.1 * k) for k in range(9)]
    half = (points, [event("grazing", 10.2, 2), event("period-doubling", 10.0, 5), event("fold", 10.3, 6)],
            list(range(9)))
    orbits, events, its = _cut_overlap(half, first)
    assert orbits == points[:5] and its == list(range(5))
    assert [(e.type, e.index) for e in events] == [("grazing", 2)]
    for other in ([event("neimark-sacker", 10.0, 7)], [event("period-doubling", 10.0001, 7)]):
        assert _cut_overlap(half, other) is half
    at_start = (points, [event("period-doubling", 10.0, 1)], list(range(9)))
    assert _cut_overlap(at_start, first) is at_start

def test_a_step_onto_cycles_traced_is_seen_either_way():
    """Keys on a circle (a closed loop of cycles): a step that lands on its first arc, going the way it was
    traced, is round the loop (+1); against it, a retrace (-1); a step 5 % of its length off the arc, or
    onto the last few steps only, is neither (0). The other direction's trace counts as traced."""
    phi = np.linspace(0.0, 1.9 * np.pi, 40)
    keys = [np.array([np.cos(p), np.sin(p), 0.0]) for p in phi]
    on = np.array([np.cos(0.5), np.sin(0.5), 0.0])
    assert _revisits(keys, on) == (1, False)
    assert _revisits(keys, on + np.array([0.0, 0.0, 0.05 * np.linalg.norm(on - keys[-1])]))[0] == 0
    back = keys[-1] + 0.5 * (keys[-3] - keys[-1])
    assert _revisits(keys, back)[0] == 0  # the last steps are not asked about (the retrace test is)
    rev = [keys[-1], keys[6]]  # another trace, now at a point of this one, stepping back along it
    assert _revisits(rev, keys[5] + 0.3 * (keys[4] - keys[5]), other=[keys]) == (-1, True)
    assert _revisits(rev, keys[5] + 0.3 * (keys[4] - keys[5]), own=[keys]) == (-1, False)


@pytest.mark.slow
def test_a_loop_back_onto_its_cycles_at_other_crossings_is_traced_once(rom4, U_f):
    """Preloaded gap (0.660 .. 6.653 deg), seeds 0.4765 and 0.4975 U_f, period-doubling branches switched: a
    small loop of cycles with 24 to 26 edge crossings per period (0.4757 .. 0.4782 U_f) came back onto its
    cycles at other crossings of its section than the start's, and was traced round five times (56 points
    visited twice, every fold reported five times). A step onto cycles already traced now ends the trace
    (a loop, or a retrace cut at its turn): no cycle visited twice on any branch, and no event twice."""
    hinge = FreeplayHinge(0.011510499817067482, 0.11612498806405328)
    found = trace_branches(rom4, hinge, [0.47647 * U_f, 0.49753 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0,
                           switch=1)
    for br in found.branches:
        key = np.array([[o.U / U_f, o.period_s, o.rms["beta"] / hinge.half_width] for o in br.orbits])
        closed = br.end_reasons[0].startswith("closed")
        assert all(np.abs(key[j + 10:] - key[j]).max(axis=1).min() > 1e-5 for j in range(len(key) - 10)
                   if not (closed and j < 3))
        events = sorted((b.type, b.U / U_f) for b in br.bifurcations)
        assert all(not (a[0] == b[0] and abs(a[1] - b[1]) < 1e-6) for a, b in zip(events, events[1:]))


@pytest.mark.slow
def test_a_branch_that_shrinks_into_a_stop_ends_on_the_linear_flutter_oscillation(rom4, U_f):
    """Preloaded gap (0.403 .. 4.551 deg), seeds 0.3122 and 0.5105 U_f, period-doubling branches switched: the
    branch born at 0.8469 U_f ends where its excursion into the gap shrinks to a touch from the lower stop
    (the preload puts that stop's equilibrium inside it). It was reported as "branch turned back". Beyond
    it the orbit would stay in the stop: the linear flap-spring plant, neutral only at its flutter speed.
    The end orbit is that plant's neutral oscillation: an eigenvalue on the imaginary axis at the orbit's
    frequency, and on the exact plant beta reaches above the lower edge by less than 1e-3 half-gaps."""
    hinge = FreeplayHinge(0.007037939413199544, 0.07942547285510657)
    found = trace_branches(rom4, hinge, [0.31221 * U_f, 0.51054 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0,
                           switch=1)
    ends = [(br.orbits[0] if k == 0 else br.orbits[-1]) for br in found.branches
            for k, r in enumerate(br.end_reasons) if "from a stop" in r]
    assert ends
    for end in ends:
        top = _reach(rom4, hinge, end)[0]
        assert top - hinge.delta_lo < 1e-3 * hinge.half_width
        lam = np.linalg.eigvals(rom4.state_matrices(end.U)[0])
        k = np.argmin(np.abs(lam.imag - 2 * np.pi * end.frequency_hz))
        assert abs(lam[k].imag / (2 * np.pi * end.frequency_hz) - 1) < 1e-4 and abs(lam[k].real) < 1e-4 * lam[k].imag


def test_a_fold_of_cycles_that_barely_reach_a_stop_is_a_fold_not_the_end_point(rom4, U_f):
    """Preloaded gap (0.035 .. 4.859 deg), the closed branch of the 0.6849 U_f cycle: near 0.4023 U_f its
    cycles barely reach the lower stop (every turning point within 0.05 half-gaps of an edge) and the branch
    folds, a multiplier through +1. Such a fold was renamed a grazing, as at the grazing end point, where
    the cycles are the free-flap plant's neutral oscillation; these are not (that plant has no eigenvalue on
    the imaginary axis at their frequency). It is a fold: the real multiplier nearest +1 lies on opposite
    sides of 1 either side of it, and over the whole branch every change in the number of multipliers
    outside the circle is one an event in that step accounts for."""
    hinge = FreeplayHinge(0.0006087435051920264, 0.08481270290953265)
    (br,) = trace_branches(rom4, hinge, [0.6849 * U_f], 0.1 * U_f, 1.05 * U_f, t_settle=20.0).branches
    (fold,) = [b for b in br.bifurcations if 0.4022 < b.U / U_f < 0.4024]
    assert fold.type == "fold" and abs(fold.multiplier - 1.0) < 1e-6
    near_one = [float(o.map_multipliers[np.argmin(np.abs(o.map_multipliers - 1))].real)
                for o in (br.orbits[fold.index - 1], br.orbits[fold.index])]
    assert (near_one[0] - 1) * (near_one[1] - 1) < 0
    lam = np.linalg.eigvals(rom4.with_(flap_stiffness=0.0).state_matrices(fold.U)[0])
    w = 2 * np.pi * fold.orbit.frequency_hz
    assert np.min(np.abs(lam - 1j * w)) > 1e-2 * w
    assert not unexplained_steps(br)


@pytest.mark.slow
def test_a_fold_reported_at_a_grazing_without_a_multiplier_one_is_the_grazing(rom4, U_f):
    """Preloaded gap (0.358 .. 3.154 deg), seeds 8.26306 and 14.03899 m/s, period-doubling branches switched:
    near 0.3208 U_f a turning point of beta reaches the lower edge and the start's section crossing merges
    with the next. The unknowns' secant turned there while no multiplier passed +1 (1.23), and that was
    reported as a fold; and where a fold and an unlocated sign change of det(M - I) fell in one step, the
    latter was reported as a branch point too. Now every fold has a multiplier +1 (to 1e-3); near 0.3208
    U_f there is a grazing, on the exact plant a turning point of beta on the lower edge (to 1e-4
    half-gaps), and the points either side of it have no multiplier within 1e-2 of +1 (no fold of cycles
    there); and on every step of every branch the change in the number of multipliers outside the circle
    is one its events account for."""
    hinge = FreeplayHinge(0.006254582332168209, 0.0550472966788374)
    found = trace_branches(rom4, hinge, [8.263062118084285, 14.038994752733908], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0, switch=1)
    events = [b for br in found.branches for b in br.bifurcations]
    assert all(abs(b.multiplier - 1.0) < 1e-3 for b in events if b.type == "fold" and b.located)
    near = [(br, b) for br in found.branches for b in br.bifurcations if abs(b.U / U_f - 0.32082) < 1e-4]
    assert near and all(b.type == "grazing" for _, b in near)
    br, graze = near[0]
    run = FreeplayPlant(rom4, graze.U, hinge).simulate(graze.orbit.x0, graze.orbit.period_s,
                                                       graze.orbit.period_s / 20000)
    beta = np.concatenate([run.x[2][-3:-1], run.x[2], run.x[2][1:3]])  # one period, wrapped at x0
    ext = np.flatnonzero(np.diff(np.sign(np.diff(beta))) != 0) + 1  # sampled turning points of beta
    assert np.abs(beta[ext] - hinge.delta_lo).min() < 1e-4 * hinge.half_width
    for o in br.orbits[graze.index - 1:graze.index + 1]:
        assert np.abs(o.map_multipliers - 1.0).min() > 1e-2
    assert not any(unexplained_steps(br) for br in found.branches)


@pytest.mark.slow
def test_a_step_across_a_fold_at_a_grazing_goes_on_from_the_orbit_s_own_sequence(rom4, U_f):
    """Asymmetric gap (-0.815 .. +0.297 deg), seeds 10.5889 and 10.8233 m/s, period-doubling branches
    switched: on the branch born at 0.4842 U_f one step crossed a grazing and a fold of cycles together
    near 0.98719 U_f (4 edge crossings per period before, 6 after). Locating the two events left the
    corrector on a switching sequence of theirs, on which Newton failed however short the step, and the
    branch ended "step size fell below ds_min" at 0.9834 U_f. Now it goes on along the 6-crossing cycles:
    on the exact plant, cycles with 4 and with 6 crossings coexist near 0.983 U_f and close up after one
    period; the fold has a multiplier +1 (to 1e-3); and the branch reaches the next fold near 0.9673 U_f,
    again a multiplier +1."""
    hinge = FreeplayHinge(-0.014215824254647753, 0.00518858233702954)
    found = trace_branches(rom4, hinge, [10.588897436768562, 10.823264654125877], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0, switch=1)
    assert not any("ds_min" in r for br in found.branches for r in br.end_reasons)
    (br,) = [br for br in found.branches if any(b.type == "fold" and abs(b.U / U_f - 0.98719) < 1e-4
                                                 for b in br.bifurcations)]
    folds = [b for b in br.bifurcations if b.type == "fold" and 0.96 < b.U / U_f < 0.99]
    assert any(abs(b.U / U_f - 0.9673) < 1e-3 for b in folds)
    assert all(abs(b.multiplier - 1.0) < 1e-3 for b in folds)
    counts = set()
    for o in br.orbits:
        if abs(o.U / U_f - 0.983) < 1e-3:
            counts.add(_closed_crossings(rom4, hinge, o))
    assert {4, 6} <= counts


@pytest.mark.slow
def test_a_fold_in_the_square_root_region_of_a_grazing_is_reported_once_beside_it(rom4):
    """Preloaded gap (0.403 .. 4.551 deg), seeds 7.55536 and 12.35478 m/s over 2.41993 .. 25.40924 m/s, the
    audit's period-doubling branches switched: near 0.312781 U_f a turning point of beta passes the lower
    edge between two samples of the orbit, and the branch turns back within that step. The count of edge
    crossings came from the samples and missed the short excursion, so no grazing was looked for where
    the margin changed sign; the sign change of det(M - I) there was reported as a branch point. Next to
    a grazing the multipliers move as the square root of the distance to it, and the fold's multiplier +1
    was too steep to locate along the secant (it is now, along the step's chord, as a root of det(M - I)
    at the grazing): the grazing is reported in its step, the fold beside it, and no branch point. On the
    exact plant the orbits either side of the grazing have 6 and 4 edge crossings per period, and,
    re-shot there, det(M - I) of opposite signs."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge(0.007037939413199544, 0.07942547285510657)
    found = trace_branches(rom4, hinge, [7.555361737185069, 12.35478348072043], 0.1 * U_f, 1.05 * U_f,
                           t_settle=20.0, switch=1)
    near = [(br, b) for br in found.branches for b in br.bifurcations
            if b.type == "grazing" and abs(b.U / U_f - 0.312781) < 1e-5]
    assert near
    br, graze = near[0]
    k = graze.index
    sides = br.orbits[k - 1], br.orbits[k]
    assert sorted(_edge_crossings(rom4, hinge, o) for o in sides) == [4, 6]
    det = [np.prod(shoot(FreeplayPlant(rom4, o.U, hinge), o.x0, o.period_s, section=o.section).map_multipliers
                   - 1.0).real for o in sides]
    assert det[0] * det[1] < 0
    beside = [b for b in br.bifurcations if abs(b.index - k) <= 1 and b is not graze]
    assert [b.type for b in beside] == ["fold"]
    assert beside[0].located  # and, re-shot on the exact plant, it has a real multiplier at +1
    f = beside[0].orbit
    mu = shoot(FreeplayPlant(rom4, f.U, hinge), f.x0, f.period_s, section=f.section).map_multipliers
    assert np.min(np.abs(mu - 1.0)) < 1e-3
    U = br.U[k - 2:k + 2]
    assert np.any(np.diff(np.sign(np.diff(U))) != 0)  # the branch turns back in airspeed there


@pytest.mark.slow
def test_a_branch_bent_back_at_a_grazing_goes_on_past_it_after_closing_in(rom4):
    """Preloaded gap (0.031 .. 1.247 deg), seeds 14.1617 and 20.0069 m/s over 2.41993 .. 25.40924 m/s, the
    audit's period-doubling branches switched: near 0.184461 U_f a period-doubled branch's orbit stops
    reaching the upper stop (a grazing, where it leaves its section) and the branch bends sharply there.
    The steps went past it and back along the cycles that led there, the trace was cut at that turn, and
    the branch ended "branch turned back" (so did another near 0.99178 U_f). Now the trace closes in on the
    turn with the shortest steps, and goes on: no branch turns back. Near 0.184461 U_f the branch holds
    cycles with 4 and with 2 crossings of the edges per period (on the exact plant, where they close up
    after one period). The branch that runs up to U_f ends there on the neutral oscillation of the plant
    with its flap spring, in the lower stop (it was reported as touching the stops, the free-flap plant's)."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace those branches)
    hinge = FreeplayHinge(0.0005430437069830648, 0.021758886779325637)
    found = trace_branches(rom4, hinge, [0.5852110979735543 * U_f, 0.8267564957190505 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    assert not any(r == "branch turned back" for br in found.branches for r in br.end_reasons)
    counts = set()
    for br in found.branches:
        for o in br.orbits:
            if abs(o.U / U_f - 0.184461) < 2e-5:
                counts.add(_closed_crossings(rom4, hinge, o))
    assert {2, 4} <= counts
    # the branch up to U_f ends on a small cycle about the lower edge inside that stop: the neutral oscillation
    # of the plant with its flap spring (not of the free-flap plant, as "touches the stops" would say)
    (to_flutter,) = [br for br in found.branches if br.U[-1] > 0.99999 * U_f]
    end = to_flutter.orbits[-1]
    assert "from a stop" in to_flutter.end_reasons[1]
    lam = np.linalg.eigvals(rom4.state_matrices(end.U)[0])
    assert np.min(np.abs(lam - 2j * np.pi * end.frequency_hz)) < 1e-4 * 2 * np.pi * end.frequency_hz


@pytest.mark.slow
def test_a_step_held_in_airspeed_past_a_fold_is_taken_again_with_the_airspeed_free(rom4):
    """Asymmetric gap (-1.658 .. +1.365 deg), seeds 7.88023 and 9.57449 m/s over 2.41993 .. 25.40924 m/s (the
    audit's): near 0.9693 U_f the branch of 6-crossing cycles is steep enough in airspeed for the corrector
    to hold the airspeed, and a fold lies just ahead. Held beyond it, there is no such cycle; the corrector
    found one of 4 crossings instead, on cycles traced earlier, against them, and the branch ended "branch
    turned back". Now a step that lands on cycles traced, on another switching sequence, is taken once more
    with the airspeed free: the branch passes the fold (near 0.96844 U_f). Either side of it, re-shot on the
    exact plant, the cycles have 6 edge crossings per period and the real multiplier nearest +1 lies on
    opposite sides of 1."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge(-0.02893882801284376, 0.023830211462972803)
    (br,) = trace_branches(rom4, hinge, [0.325639189444174 * U_f, 0.3956521464757644 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0).branches
    assert "branch turned back" not in br.end_reasons
    (fold,) = [b for b in br.bifurcations if b.type == "fold" and abs(b.U / U_f - 0.96844) < 1e-4]
    near_one = []
    for o in br.orbits[fold.index - 1:fold.index + 1]:
        assert _edge_crossings(rom4, hinge, o) == 6
        mu = shoot(FreeplayPlant(rom4, o.U, hinge), o.x0, o.period_s, section=o.section).map_multipliers
        real = mu[np.abs(mu.imag) < 1e-9].real
        near_one.append(real[np.argmin(np.abs(real - 1.0))])
    assert (near_one[0] - 1.0) * (near_one[1] - 1.0) < 0


@pytest.mark.slow
def test_an_end_point_is_reported_only_where_the_orbit_is_the_linear_plant_s_neutral_oscillation(rom4, low):
    """Preloaded gap (0.035 .. 4.859 deg), seeds 16.5741 and 17.7868 m/s over 2.41993 .. 25.40924 m/s, the
    audit's period-doubling branches switched: a period-doubled branch stopped near 0.98410 U_f at a cycle
    that enters the stops by at most 2.4 % of the half gap, and that was reported as the end point where the
    orbit touches the stops only tangentially, the free-flap plant's neutral oscillation. It is not: that
    plant's eigenvalue nearest i 2 pi f there is 0.55 + 38.9i 1/s, against 2 pi f = 38.2 1/s. It is a grazing
    where the start's crossing merges with the next; the branch ended there "branch turned back", and now
    goes on through it, shot from its other crossing (a small cycle about the lower edge): no end there, and
    cycles either side of it. Every end reported as an end point, on this run and on the paper gap's
    low-frequency branch (0.26212 U_f), is the neutral oscillation of its linear plant (free flap for the
    stops, flap spring for the stop the orbit stays in), to 1e-3 of 2 pi f."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge(0.0006087435051920264, 0.08481270290953265)
    found = trace_branches(rom4, hinge, [0.6848935614258775 * U_f, 0.7350084539204471 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    ends = [(br.orbits[0] if k == 0 else br.orbits[-1], r) for br in found.branches + [low]
            for k, r in enumerate(br.end_reasons)]
    assert not [r for o, r in ends if abs(o.U / U_f - 0.98410) < 1e-4]
    assert any(br.U.min() < 0.9830 * U_f and br.U.max() > 0.9850 * U_f and
               np.abs(br.U / U_f - 0.98410).min() < 1e-3 for br in found.branches)
    plants = {"touches the stops": rom4.with_(flap_stiffness=0.0), "from a stop": rom4}
    checked = 0
    for end, reason in ends:
        for words, linear in plants.items():
            if reason.startswith("end point") and words in reason:
                lam = np.linalg.eigvals(linear.state_matrices(end.U)[0])
                w = 2 * np.pi * end.frequency_hz
                assert np.min(np.abs(lam - 1j * w)) < 1e-3 * w
                checked += 1
    assert checked >= 1  # (the low-frequency branch's end point at least)


@pytest.mark.slow
def test_a_fold_beside_a_grazing_is_passed_onto_the_cycles_beyond_the_grazing(rom4):
    """Asymmetric gap (-0.983 .. +1.949 deg), seeds 0.40961 and 0.80566 U_f over 0.1 .. 1.05 U_f, the audit's
    period-doubling branches switched: a period-doubled branch of cycles with 14 edge crossings per period
    folds near 0.461413 U_f, within 1e-6 U_f of a grazing of the upper edge (beyond it, 16 crossings). From
    the point after the fold Newton failed on the 14-crossing sequence however short the step, the corrector
    gave up at that first failure, and the branch ended "step size fell below ds_min". Now, where every step
    has failed, the steps are taken again trying the other sequences, with the airspeed held: the branch
    passes the grazing. On the exact plant the cycles either side of it close up after one period, with 14
    and 16 crossings, and the grazing's orbit has a turning point of beta on the upper edge."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge(-0.017150011580755967, 0.034017787099590184)
    found = trace_branches(rom4, hinge, [0.4096065269462201 * U_f, 0.8056551989906156 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    assert not any("ds_min" in r for br in found.branches for r in br.end_reasons)
    (br, graze), = [(br, b) for br in found.branches for b in br.bifurcations
                    if b.type == "grazing" and abs(b.U / U_f - 0.461413) < 1e-6]
    assert any(b.type == "fold" and abs(b.U / U_f - 0.461413) < 1e-6 for b in br.bifurcations)
    counts = [_closed_crossings(rom4, hinge, o) for o in br.orbits[graze.index - 1:graze.index + 1]]
    assert sorted(counts) == [14, 16]
    g = graze.orbit
    beta = FreeplayPlant(rom4, g.U, hinge).simulate(g.x0, g.period_s, g.period_s / 20000).x[2]
    turns = beta[1:-1][(np.diff(beta)[:-1] * np.diff(beta)[1:]) <= 0]
    assert np.min(np.abs(turns - hinge.delta_hi)) < 1e-4 * hinge.half_width


@pytest.mark.slow
def test_a_pair_that_meets_outside_the_circle_and_crosses_it_at_a_grazing_is_a_located_torus_point(rom4):
    """Symmetric gap (+/-0.603 deg), seeds 0.39036 and 0.79478 U_f over 0.1 .. 1.05 U_f, the audit's
    period-doubling branches switched: on a period-doubled branch one step (0.48704 -> 0.48948 U_f) crosses
    a grazing (10 edge crossings per period, then 8). Before it two real multipliers lie below -1; they meet
    on the real axis outside the circle, and the complex pair they become crosses into the circle just
    before the grazing, where the multipliers move as the square root of the distance to it. No test
    function located that, the count outside went from 2 to 0 with no event, and the grazing was reported
    unlocated: along the previous secant the branch folds back at the bend, and the corrected points jumped
    across it. Now the count is bisected there too, and events not reached are sought again along the
    chord of the step. On the exact plant: 2 multipliers outside at the first point, none at the second; a
    complex pair outside on the way (the two have met); re-shot 5e-7 U_f either side of the torus point, 2
    outside and none; 2e-7 U_f either side of the grazing, 10 and 8 crossings."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge.symmetric(0.010523495833337296)
    found = trace_branches(rom4, hinge, [0.39035808103557923 * U_f, 0.7947819616899077 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    (br, k), = [(br, j) for br in found.branches for j in range(1, len(br.orbits))
                if (br.orbits[j - 1].n_switches, br.orbits[j].n_switches) == (10, 8)
                and abs(br.U[j] / U_f - 0.48948) < 1e-4]
    assert unexplained_steps(br) == []
    a, b = br.orbits[k - 1], br.orbits[k]
    events = {e.type: e for e in br.bifurcations if e.index == k}
    assert events["neimark-sacker"].located and events["grazing"].located

    def reshot(o, U):
        return shoot(FreeplayPlant(rom4, U, hinge), o.x0, o.period_s, section=o.section,
                     half_period_map=o.half_period_map)

    def outside(o):
        return int(np.count_nonzero(np.abs(o.map_multipliers) > 1.0))

    assert [outside(reshot(o, o.U)) for o in (a, b)] == [2, 0]
    o = a
    for U in np.linspace(a.U, 0.4893 * U_f, 9)[1:]:  # along the 10-crossing cycles, short of the grazing
        o = reshot(o, U)
    assert o.n_switches == 10
    mu = o.map_multipliers[np.abs(o.map_multipliers) > 1.0]
    assert mu.size == 2 and np.all(np.abs(mu.imag) > 0.1)  # the two have met: a complex pair, still outside
    torus, graze = events["neimark-sacker"].orbit, events["grazing"].orbit
    assert [outside(reshot(torus, torus.U + d * U_f)) for d in (-5e-7, 5e-7)] == [2, 0]
    assert [_edge_crossings(rom4, hinge, reshot(graze, graze.U + d * U_f)) for d in (-2e-7, 2e-7)] == [10, 8]


@pytest.mark.slow
def test_a_sharp_fold_beside_a_grazing_is_reported_in_the_step_where_its_multiplier_passes_one(rom4):
    """Asymmetric gap (-1.142 .. +1.128 deg), seeds 0.36009 and 0.65870 U_f over 0.1 .. 1.05 U_f, the audit's
    period-doubling branches switched: near 0.45123 U_f a period-doubled branch folds twice beside a grazing
    (8 edge crossings per period, then 10). The second fold is too sharp to locate; the secants see its turn
    one step after the step in which its real multiplier passes +1, and it was reported there: the count of
    multipliers outside the circle was explained over the two steps together, not step by step. Now it is
    reported in the step of the grazing, where det(M - I) changed sign. On the exact plant (re-shot) the real
    multiplier nearest +1 lies on opposite sides of 1 across that step, and on the same side across the next."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace that branch)
    hinge = FreeplayHinge(-0.019928731898158483, 0.019679770771762424)
    found = trace_branches(rom4, hinge, [0.36009241834292377 * U_f, 0.6586996239077553 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    (br, graze), = [(br, b) for br in found.branches for b in br.bifurcations
                    if b.type == "grazing" and abs(b.U / U_f - 0.4512313) < 1e-6]
    assert unexplained_steps(br) == []
    k = graze.index
    assert [b.located for b in br.bifurcations if b.type == "fold" and b.index == k] == [False]

    def nearest_one(o):
        mu = shoot(FreeplayPlant(rom4, o.U, hinge), o.x0, o.period_s, section=o.section,
                   half_period_map=o.half_period_map).map_multipliers
        real = mu[np.abs(mu.imag) < 1e-9].real
        return real[np.argmin(np.abs(real - 1.0))] - 1.0

    side = [nearest_one(o) for o in br.orbits[k - 1:k + 2]]
    assert side[0] * side[1] < 0 < side[1] * side[2]


@pytest.mark.slow
def test_a_turn_at_a_grazing_held_in_airspeed_is_passed_with_the_airspeed_free(rom4):
    """Asymmetric gap (-0.999 .. +0.634 deg), seeds 0.42808 and 0.60604 U_f over 0.1 .. 1.05 U_f, the audit's
    period-doubling branches switched: two period-doubled branches run, steep in airspeed (the corrector
    holds it), into grazings where they turn back (near 0.452422 and 0.473214 U_f). Ahead at the held
    airspeed there is no cycle, and both ended "step size fell below ds_min". The persisting retry (every
    sequence tried) now takes the other parametrisation than the steps that failed: here the airspeed free.
    Both branches pass their grazings; either side of each, on the exact plant, the cycles close up after one
    period and their edge crossings per period differ by two."""
    U_f = 24.199271955513  # (the audit's: these seeds and this range trace those branches)
    hinge = FreeplayHinge(-0.01744029717804158, 0.011062511491800547)
    found = trace_branches(rom4, hinge, [0.42808287119044885 * U_f, 0.6060379536960623 * U_f], 0.1 * U_f,
                           1.05 * U_f, t_settle=20.0, switch=1)
    assert not any("ds_min" in r for br in found.branches for r in br.end_reasons)
    for U_g in (0.4524219, 0.4731903):
        (br, graze), = [(br, b) for br in found.branches for b in br.bifurcations
                        if b.type == "grazing" and abs(b.U / U_f - U_g) < 1e-6]
        counts = [_closed_crossings(rom4, hinge, o) for o in br.orbits[graze.index - 1:graze.index + 1]]
        assert abs(counts[1] - counts[0]) == 2
