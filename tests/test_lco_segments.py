"""The segment flow (region exponentials composed along a switching sequence) against the exact plant."""

import numpy as np
import pytest

import aeroctl.lco.segments as segments
from aeroctl.freeplay import IBD, FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco.continuation import continue_orbit
from aeroctl.lco.segments import SegmentFlow, SequenceError
from aeroctl.lco.shooting import orbit_from_run

GAP = FreeplayHinge.from_deg(2.12)
PRELOADED = FreeplayHinge(-0.5 * GAP.half_width, 1.5 * GAP.half_width)


def sequence(plant, orbit, tau):
    """The flight's (regions, durations) from the plant's switches."""
    _, regions, times = plant.switching_sequence(orbit.x0, tau)
    return SegmentFlow.from_switches(regions, times, tau)


def flight(model, U, hinge):
    """A settled cycle at U: (plant, orbit, time of flight, samples of the flight)."""
    plant = FreeplayPlant(model, U, hinge)
    orbit = orbit_from_run(plant, plant.simulate(edge_initial_state(model, hinge), 30.0, 5e-3))
    tau = orbit.period_s / 2 if orbit.half_period_map else orbit.period_s
    return plant, orbit, tau, plant.simulate(orbit.x0, tau, tau / 400)


@pytest.mark.parametrize("ratio, hinge", [(0.27, GAP), (0.55, GAP), (0.5, PRELOADED)])
def test_flow_equals_the_exact_plant(rom4, U_f, ratio, hinge):
    plant, orbit, tau, run = flight(rom4, ratio * U_f, hinge)
    flow = SegmentFlow(rom4, hinge)
    regions, durations = sequence(plant, orbit, tau)
    assert len(regions) >= 2
    x_end, Phi, durations = flow.flow(orbit.U, orbit.x0, tau, regions, durations)
    x_ref, Phi_ref = plant.transition(orbit.x0, tau)
    assert np.abs(x_end - x_ref).max() <= 1e-11 * np.abs(x_ref).max()
    assert np.abs(Phi - Phi_ref).max() <= 1e-10 * np.abs(Phi_ref).max()
    assert durations.sum() == pytest.approx(tau, rel=1e-14) and np.all(durations > 0)
    t, X, acc = flow.samples(orbit.U, orbit.x0, regions, durations, tau / 400, 400)
    assert np.abs(X - run.x).max() <= 1e-11 * np.abs(run.x).max()
    rhs = np.array([plant.rhs(x) for x in run.x.T])
    assert np.abs(acc - rhs[:, IBD]).max() <= 1e-9 * np.abs(rhs[:, IBD]).max()


def test_other_airspeed_without_a_new_plant(rom4, U_f):
    """The region matrices at another airspeed come from the model: same flight as a plant built there."""
    plant, orbit, tau, run = flight(rom4, 0.27 * U_f, GAP)
    flow = SegmentFlow(rom4, GAP)
    regions, durations = sequence(plant, orbit, tau)
    U = 1.002 * orbit.U
    tau = tau - 0.05 * durations[-1]  # end inside the last region (at U the flight ends on an edge)
    x_end, Phi, _ = flow.flow(U, orbit.x0, tau, regions, durations)
    x_ref, Phi_ref = FreeplayPlant(rom4, U, GAP).transition(orbit.x0, tau)
    assert np.abs(x_end - x_ref).max() <= 1e-11 * np.abs(x_ref).max()
    assert np.abs(Phi - Phi_ref).max() <= 1e-10 * np.abs(Phi_ref).max()


@pytest.mark.parametrize("ratio, hinge", [(0.27, GAP), (0.5, PRELOADED)])
def test_airspeed_derivative_equals_central_difference_of_the_exact_plant(rom4, U_f, ratio, hinge):
    """dx_end/dU at fixed start and flight time (the continuation's dF/dU column) against the exact plants
    built at U -/+ dU (central difference: error O(dU^2) and rounding / dU, ~1e-8 here)."""
    plant, orbit, tau, run = flight(rom4, ratio * U_f, hinge)
    flow = SegmentFlow(rom4, hinge)
    regions, durations = sequence(plant, orbit, tau)
    tau = tau - 0.05 * durations[-1]  # end inside the last region: the flights at U -/+ dU switch alike
    x_end, _, _, dx_dU = flow.flow(orbit.U, orbit.x0, tau, regions, durations, with_dU=True)
    assert np.abs(x_end - flow.flow(orbit.U, orbit.x0, tau, regions, durations)[0]).max() == 0.0
    dU = 1e-4 * orbit.U
    ends = [FreeplayPlant(rom4, orbit.U + d, hinge).transition(orbit.x0, tau)[0] for d in (-dU, dU)]
    reference = (ends[1] - ends[0]) / (2 * dU)
    assert np.abs(dx_dU - reference).max() <= 3e-7 * np.abs(reference).max()


def test_matrix_exponential_route_equals_modal_route(rom4, U_f, monkeypatch):
    plant, orbit, tau, run = flight(rom4, 0.55 * U_f, GAP)
    regions, durations = sequence(plant, orbit, tau)
    modal = SegmentFlow(rom4, GAP).flow(orbit.U, orbit.x0, tau, regions, durations)
    monkeypatch.setattr(segments, "_MODAL_COND", 0.0)  # refuse every modal form
    flow = SegmentFlow(rom4, GAP)
    by_expm = flow.flow(orbit.U, orbit.x0, tau, regions, durations)
    assert flow._forms[orbit.U] == [None, None, None]
    for a, b in zip(modal, by_expm):
        assert np.abs(a - b).max() <= 1e-10 * np.abs(b).max()


def test_a_wrong_sequence_is_refused(rom4, U_f):
    plant, orbit, tau, run = flight(rom4, 0.27 * U_f, GAP)
    flow = SegmentFlow(rom4, GAP)
    regions, durations = sequence(plant, orbit, tau)
    with pytest.raises(SequenceError):  # the upper stop for the whole flight: beta leaves it
        flow.samples(orbit.U, orbit.x0, (2,), [tau], tau / 400, 400)
    with pytest.raises(SequenceError):  # starting inside the gap while beta rises into the stop
        flow.flow(orbit.U, orbit.x0, tau, (1, 2) + tuple(regions[1:]), [durations[0]] + list(durations))
    with pytest.raises(ValueError, match="nonzero gap"):
        SegmentFlow(rom4, FreeplayHinge.linear())
    with pytest.raises(ValueError, match="one more entry"):  # the regions and the switching times disagree
        SegmentFlow.from_switches((1, 2), [0.1, 0.2], tau)


def test_continued_points_are_periodic_on_the_exact_plant(rom4, U_f):
    """Points corrected on the segment flow close up under the exact plant's own propagation."""
    plant = FreeplayPlant(rom4, 0.27 * U_f, GAP)
    start = orbit_from_run(plant, plant.simulate(edge_initial_state(rom4, GAP), 30.0, 5e-3))
    branch = continue_orbit(rom4, GAP, start, 0.24 * U_f, 0.30 * U_f, locate=False)
    assert len(branch.orbits) > 5
    for o in branch.orbits[::3]:
        tau = o.period_s / 2 if o.half_period_map else o.period_s
        x_end = FreeplayPlant(rom4, o.U, GAP).transition(o.x0, tau)[0]
        closed = x_end + o.x0 if o.half_period_map else x_end - o.x0
        assert np.abs(closed).max() <= 1e-8 * np.abs(o.x0).max()
