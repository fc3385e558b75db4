"""Where a branch closes on itself, turns back onto its own cycles, or leaves its section.

Helpers of :mod:`aeroctl.lco.continuation` (see ``designs/lco.md``, *Ends*):

- a **closed loop** is recognised where a step passes the start's cycle, at
  any of its crossings of the section's edge (:func:`_homes`, :func:`_home`);
- a step that **turns straight back** onto the cycles traced, by what the
  orbits are (:func:`_key`) rather than by their unknowns, is a reversed
  secant (:func:`_retraces`): where a turning point of beta reaches the
  section's edge, its up and down crossings merge and the unknowns run on
  while the cycles go back;
- the events of a trace are **tidied** where a fold is an end point, a turn at
  a grazing, or the same +1 multiplier as a branch point (:func:`_tidy_events`);
- there the orbit is **shot again from another crossing**, of its own edge
  away from that turning point or of the other edge (:func:`_other_section`),
  and followed on the way that does not go back (:func:`_onward`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aeroctl.freeplay import IB, IBD
from aeroctl.lco.bifurcations import _GRAZE
from aeroctl.lco.shooting import _N_SAMPLES, PeriodicOrbit, ShootingError, section_edge, shoot
from aeroctl.lco.signals import poincare_crossings

_END_NEAR = 0.05  # a reversal this close to the edges is the branch's end point, or (a turning point this close
# to the section's edge) the orbit leaving its section [half-gaps]
_HOME = 0.25  # a step whose chord passes this close to the start (over the step's length) closes a loop
_REVERSED = -0.95  # cosine between two steps (by what the orbits are, :func:`_key`) below which one reverses
_NEUTRAL = 1e-3  # relative distance of the free-flap plant's neutral eigenvalue from i 2 pi f at an end point
_NOT_ONE = 1e-3  # a fold located at a grazing with no multiplier this close to +1 is the grazing's turn [-]
_AWAY = 4.0  # ... once the branch has gone this many steps' lengths from the start
_RECENT = 6  # the points whose steps set each measure's unit in a retrace test (:func:`_retraces`)
_ON_TRACE = 0.02  # a step ending this close (over its length) to the points traced is back on their cycles
_SKIP = 3  # ... beyond the latest this many steps (:func:`_revisits`)
_SHORTER, _TRIES = 16.0, 4  # a first step from another section that fails is tried this much shorter, so often


def _key(o: PeriodicOrbit) -> np.ndarray:
    """What an orbit is, whatever its section crossing: logarithms of airspeed, period and the RMS of h, alpha
    and beta, and their means over their RMS [-] (relative changes, at any amplitude)."""
    rms = np.array([o.rms[k] for k in ("h", "alpha", "beta")])
    mean = np.array([o.mean[k] for k in ("h", "alpha", "beta")])
    return np.concatenate([np.log([o.U, o.period_s]), np.log(rms), mean / rms])


def _retraces(keys, key_new) -> bool:
    """Whether the step to ``key_new`` turns straight back (by what the orbits are) onto the cycles traced: its
    chord reverses the one before (cosine below ``_REVERSED``) and ``key_new`` lies within ``_HOME`` of its
    own length of the polyline through the points traced. Then the branch retraces cycles from another of
    their crossings of the section's edge (where a turning point of beta touches that edge, its upward and
    downward crossings merge), with no reversal of the unknowns to show it. A fold turns in airspeed only
    (the other measures go on).

    The test must hold both in the measures as they are and with each measure in units of its own change
    over the last few steps (``_RECENT``); an exact retrace reverses every measure, so it passes both. Near a
    fold that touches a grazing, amplitude and airspeed turn back together while the period, whose
    logarithm moves a hundred times less per step, goes on: by the first test a retrace, by the second other
    cycles. Where a measure that barely moved over the last steps turns, the second test alone can see a
    reversal the first does not."""
    if len(keys) < 2:
        return False
    K = np.asarray(keys)
    unit = np.abs(np.diff(K[-_RECENT:], axis=0)).max(axis=0)
    unit = np.maximum(unit, 1e-6 * unit.max() + 1e-300)  # (a measure that stood still: its rounding unweighted)
    return _turns_onto(K, key_new) and _turns_onto(K / unit, key_new / unit)


def _turns_onto(K, key_new) -> bool:
    """:func:`_retraces`' test in the given units: the step reverses the last one and ends on the polyline."""
    back, step = K[-1] - K[-2], key_new - K[-1]
    if not float(back @ step) < _REVERSED * np.linalg.norm(back) * np.linalg.norm(step):
        return False
    return _to_polyline(K, key_new)[0] < _HOME * np.linalg.norm(step)


def _to_polyline(L, p) -> tuple:
    """``(distance, j)``: how far the point ``p`` lies from the polyline through the rows of ``L`` (at least
    two), and the segment ``j`` (from row ``j`` to ``j + 1``) nearest to it."""
    a, ab = L[:-1], np.diff(L, axis=0)
    w = np.clip(((p - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0.0, 1.0)
    d = np.linalg.norm(a + w[:, None] * ab - p, axis=1)
    j = int(np.argmin(d))
    return float(d[j]), j


def _revisits(keys, key_new, own=(), other=()) -> tuple:
    """Whether the step to ``key_new`` lands on cycles traced: before the last ``_SKIP`` steps of ``keys``, on
    the polylines ``own`` (this direction's trace before a handover) or on ``other`` (the other direction's
    trace), within ``_ON_TRACE`` of its length, by what the orbits are (:func:`_key`). Returns ``(way,
    on_other)``: ``way`` +1 along the way they were traced (the branch has come round a loop), -1 against it
    (it retraces them), 0 not there; ``on_other`` whether they are the other direction's (the two directions
    meet: a closed branch). Distinct cycles do not meet in all these measures at once; a loop whose cycles
    come back at other section crossings than the start's, and a retrace the tests above did not see, do."""
    K = np.asarray(keys)
    step = key_new - K[-1]
    lines = [(L, False) for L in ([K[:-_SKIP]] if len(K) >= _SKIP + 2 else []) + list(own)]
    lines += [(L, True) for L in other]
    best, way, on_other = _ON_TRACE * np.linalg.norm(step), 0, False
    for L, theirs in lines:
        if len(L) < 2:
            continue
        L = np.asarray(L)
        d, j = _to_polyline(L, key_new)
        if d < best:
            best, way, on_other = d, 1 if float((L[j + 1] - L[j]) @ step) > 0 else -1, theirs
    return way, on_other


def _oriented(prob, Jv, direction):
    """Unit tangent at a point of scaled Jacobian ``Jv``, the airspeed going the way of ``direction`` (+1/-1)."""
    e = np.zeros(prob.n + 1)
    e[-1] = direction
    t = prob.tangent(Jv, e)
    return -t if t[-1] * direction < 0 else t


def _onward(prob, v, orbits, ds, tol):
    """The tangent at ``v`` (the last of ``orbits`` on another section) that goes on from ``orbits`` rather
    than back over them: of the two ways, the one whose first step (``ds``, or shorter where that fails:
    :func:`_first_step`; corrected) turns least from the last step of ``orbits``, by what the orbits are
    (:func:`_key`). At such a grazing both sheets may lie on one side in airspeed, so the airspeed's way does
    not tell."""
    Jv, last = prob.jacobian_at(v), _key(orbits[-1]) - _key(orbits[-2])
    best, t_best = -np.inf, None
    for way in (1, -1):
        t = _oriented(prob, Jv, way)
        corrected = _first_step(prob, v, t, ds, tol)
        if corrected is None:
            continue
        step = _key(prob.orbit(*corrected)) - _key(orbits[-1])
        c = float(step @ last) / (np.linalg.norm(step) * np.linalg.norm(last))
        if c > best:
            best, t_best = c, t
    if t_best is None:
        raise ShootingError("no step from the orbit on the other section")
    return t_best


def _first_step(prob, v, t, ds, tol):
    """The point corrected one step ``ds`` along ``t`` from ``v`` (``(v, x_end, Phi, iterations)``), else one
    step ``_SHORTER`` times shorter, and so on (``_TRIES`` steps in all); None where none converges. A fold of
    cycles at the grazing just ahead (the branch turns there within a small fraction of ``ds``): the longer
    steps overshoot it, where there are no cycles."""
    for k in range(_TRIES):
        h = ds / _SHORTER**k
        try:
            return prob.correct(v + h * t, t, v, h, tol, 8)
        except (ShootingError, np.linalg.LinAlgError):
            continue
    return None


def _one_period(prob, o: PeriodicOrbit):
    """One period of the orbit flown on the exact plant, sampled as its signals are (``_N_SAMPLES``)."""
    return prob.plant(o.U).simulate(o.x0, o.period_s, o.period_s / _N_SAMPLES)


def _other_section(prob, orbits):
    """The last orbit of a trace that turned back, shot again from another crossing, where the turn is the
    orbit grazing its own section's edge next to its start: a turning point of beta on that edge (within
    ``_END_NEAR`` half-gaps, or of the widest turning point's distance from that edge where smaller: a small
    orbit about the edge) adjacent to ``x0``, beyond which ``x0``'s crossing and the next merge and vanish.
    The same cycle is shot on its section from a crossing of that edge away from such turning points (the
    orbit goes on into that stop elsewhere), else on the other edge's section where the orbit crosses it;
    None where neither is crossed, or the turn is not there.
    """
    o = orbits[-1]
    if len(orbits) < 2:
        return None
    plant, run = prob.plant(o.U), _one_period(prob, o)
    t, beta, rate, T = run.t, run.x[IB], run.x[IBD], o.period_s
    edge, sgn = section_edge(plant, o.section)
    k = np.flatnonzero(np.sign(rate[1:]) != np.sign(rate[:-1]))  # a turning point between samples k and k+1
    t_turn = t[k]
    near = np.minimum(np.abs(beta[k] - edge), np.abs(beta[k + 1] - edge))
    # within _END_NEAR half-gaps, or of the orbit's widest turn from the edge for a small orbit about it
    grazes = near < _END_NEAR * min(prob.hinge.half_width, near.max(initial=0.0))
    if not grazes.any():
        return None

    def next_to_grazing(tc):  # either turning point next to the crossing at tc (over the period's wrap) grazes
        before, after = np.flatnonzero(t_turn < tc), np.flatnonzero(t_turn > tc)
        i = before[-1] if before.size else len(t_turn) - 1
        j = after[0] if after.size else 0
        return bool(grazes[i] or grazes[j])

    if not next_to_grazing(0.5 * (t[0] + t[1])):  # the grazing is elsewhere: no merging at x0
        return None
    own = [tc for tc in poincare_crossings(t, sgn * beta, sgn * rate, sgn * edge)
           if 1e-6 * T < tc < (1.0 - 1e-6) * T and not next_to_grazing(tc)]
    other = "lower" if o.section == "upper" else "upper"
    edge_o, sgn_o = section_edge(plant, other)
    for section, times in ((o.section, own), (other, poincare_crossings(t, sgn_o * beta, sgn_o * rate,
                                                                         sgn_o * edge_o))):
        for tc in times[:1]:
            try:
                return shoot(plant, plant.transition(o.x0, tc)[0], T, section=section,
                             half_period_map=o.half_period_map)
            except ShootingError:
                continue
    return None


def _homes(prob, orbit, v0=None):
    """``orbit``'s unknowns (scaled in ``prob``'s units) at each of its crossings of ``prob``'s section edge in
    one period, up or down, its own ``v0`` first where given: a closed branch may come back to the same cycle
    at another of them, or, after a change of section, on the other edge."""
    plant, run, T = prob.plant(orbit.U), _one_period(prob, orbit), orbit.period_s
    edge, sgn = section_edge(plant, prob.section)
    out = [] if v0 is None else [v0]
    up = poincare_crossings(run.t, sgn * run.x[IB], sgn * run.x[IBD], sgn * edge)
    down = poincare_crossings(run.t, -sgn * run.x[IB], -sgn * run.x[IBD], -sgn * edge)  # (the residual does
    for tc in np.concatenate([up, down]):  # not ask for the direction: see _retraces)
        if v0 is None or 1e-6 * T < tc < (1.0 - 1e-6) * T:
            out.append(prob.pack_orbit(orbit, plant.transition(orbit.x0, tc)[0]))
    return out


def _home(prob, homes, v, v_new, away):
    """Index of the start's crossing (:func:`_homes`) the chord ``v -> v_new`` passes within ``_HOME`` of its
    length, or None; only once the branch is ``away`` from the start (two crossings of a cycle with a brief
    excursion across the edge lie close together: the first step passes both)."""
    if not away:
        return None
    chord = v_new - v
    for k, h in enumerate(homes):
        to_home = h * prob.s0 / prob.s - v  # (in the current units)
        lam = float(chord @ to_home) / float(chord @ chord)
        if 0.0 <= lam <= 1.0 and np.linalg.norm(to_home - lam * chord) < _HOME * np.linalg.norm(chord):
            return k
    return None


def _touching(prob, o: PeriodicOrbit):
    """Which end point ``o`` is, if any: "stops" where it enters no stop by more than ``_END_NEAR`` of the half
    gap (the end of a branch born from the linear oscillation inside the gap), "gap" where it stays in one
    stop and reaches into the gap by less than that (born from the linear oscillation of the plant with its
    flap spring, neutral only at that plant's flutter speed: a preload puts the stop's equilibrium inside
    it), else None. All turning points of the first lie near the edges on a symmetric gap
    (``edge_margins``); on an asymmetric one the far turning point lies inside the gap, so the depths are
    taken from one period on the exact plant. Either end is also its linear plant's neutral oscillation
    (:func:`_neutral`): a cycle that barely enters the stops elsewhere is no end, and a small one about an
    edge, inside a stop, is the second."""
    near, lo, hi = _END_NEAR * prob.hinge.half_width, prob.hinge.delta_lo, prob.hinge.delta_hi
    free = prob.segments.model.state_matrices(o.U)[0]
    if o.edge_margins.max() < near and _neutral(free, o):
        return "stops"
    beta = _one_period(prob, o).x[IB]
    if max(beta.max() - hi, lo - beta.min()) < near and _neutral(free, o):
        return "stops"
    in_stop = prob.segments.matrices(o.U)[0][:prob.n, :prob.n]  # (the two stops share it)
    return "gap" if (beta.max() - lo < near or hi - beta.min() < near) and _neutral(in_stop, o) else None


def _bent_at_edge(prob, orbits) -> bool:
    """Whether the last of ``orbits`` (a turn) has a turning point of beta within ``_END_NEAR`` of an edge, the
    point before it on the same section."""
    return len(orbits) > 1 and orbits[-2].section == orbits[-1].section and \
        bool(np.abs(orbits[-1].edge_margins).min() < _END_NEAR * prob.hinge.half_width)


def _sharpest_turn(keys) -> int:
    """Index of the point where consecutive steps turn most sharply, by what the orbits are (:func:`_key`)."""
    d = np.diff(np.asarray(keys), axis=0)
    n = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
    return int(np.argmin((d[1:] * d[:-1]).sum(axis=1) / (n[1:] * n[:-1]))) + 1


def _tidy_events(prob, bif: list) -> list:
    """The events of one trace as reported, from those :func:`events_between` found step by step.

    - A fold at the grazing end point is that end (the trace overshooting it reverses its secant): reported
      as a grazing; a multiplier +1 there, the neutral family of linear oscillations the branch ends on, is
      no branch point. The end point is the free-flap plant's neutral oscillation (:func:`_at_end_point`).
    - A fold located on a grazing (a turning point of beta on an edge, within ``_GRAZE``) with no
      multiplier within ``_NOT_ONE`` of +1 is no fold of cycles: there the start's section crossing can
      merge with the next, and the unknowns' secant turns while the cycles do not. It is reported as a
      grazing, unless one is located there already (to 1e-6 in airspeed).
    - A branch point that is a fold's multiplier +1 is dropped: the same orbit, a sign change not located
      in a step with a located fold, or one not located in the step of a fold not located or next to it.
      (Next to a grazing the multipliers move as the square root of the distance to it, and a fold there
      can be too steep to locate: det(M - I) changes sign in one step, the secant's airspeed in the next.)
      A located one in the step of a fold not located, or next to it, is that fold, located.

    Parameters
    ----------
    prob : object
        The continuation problem (:mod:`aeroctl.lco.continuation`): ``hinge`` and ``segments``.
    bif : list of BifurcationPoint
        The events of the trace, in order.
    """
    ends = {id(b) for b in bif if b.type in ("fold", "branch-point") and _at_end_point(prob, b.orbit)}
    bif = [_as_grazing(b) if id(b) in ends and b.type == "fold" else b for b in bif
           if not (id(b) in ends and b.type == "branch-point")]
    grazed = [b.U for b in bif if b.type == "grazing"]
    turns = {id(b) for b in bif if b.type == "fold" and b.located and abs(b.multiplier - 1.0) > _NOT_ONE and
             b.orbit.edge_margins.size and np.abs(b.orbit.edge_margins).min() < _GRAZE * prob.hinge.half_width}
    bif = [_as_grazing(b) if id(b) in turns else b for b in bif
           if not (id(b) in turns and any(abs(U - b.U) < 1e-6 * b.U for U in grazed))]
    located = [f for f in bif if f.type == "fold" and f.located]  # (a +1 on one of them is its own)
    ones = [b for b in bif if b.type == "branch-point" and b.located and not any(_same(b.orbit, f.orbit)
                                                                                 for f in located)]
    near = {}
    for f in (b for b in bif if b.type == "fold" and not b.located):  # each located +1 serves one fold
        one = next((b for b in ones if abs(b.index - f.index) <= 1 and all(b is not v for v in near.values())), None)
        if one is not None:
            near[id(f)] = one
    bif = [replace(near[id(b)], type="fold") if id(b) in near else b for b in bif]
    folds = [b for b in bif if b.type == "fold"]
    return [b for b in bif if not (b.type == "branch-point" and any(
        _same(b.orbit, f.orbit) or not b.located and (f.located and f.index == b.index or
                                                       not f.located and abs(f.index - b.index) <= 1)
        for f in folds))]


def _as_grazing(b):
    """The event ``b`` reported as a grazing (no critical multiplier)."""
    return replace(b, type="grazing", multiplier=complex(np.nan))


def _at_end_point(prob, o: PeriodicOrbit) -> bool:
    """Whether ``o`` is the grazing end point: it barely reaches the stops (every turning point within
    ``_END_NEAR`` of an edge) and is the free-flap plant's neutral oscillation (an eigenvalue on the
    imaginary axis at its frequency, to ``_NEUTRAL``); elsewhere a fold of such small cycles is a fold."""
    return bool(o.edge_margins.max() < _END_NEAR * prob.hinge.half_width) and \
        _neutral(prob.segments.model.state_matrices(o.U)[0], o)


def _neutral(A, o: PeriodicOrbit) -> bool:
    """Whether ``o`` is the neutral oscillation of the linear plant ``x' = A x`` at its airspeed: an eigenvalue of
    ``A`` within ``_NEUTRAL`` (relative) of ``i 2 pi f``, ``f`` the orbit's frequency."""
    lam = np.linalg.eigvals(A)
    w = 2 * np.pi * o.frequency_hz
    k = int(np.argmin(np.abs(lam.imag - w)))
    return bool(abs(lam[k].imag / w - 1) < _NEUTRAL and abs(lam[k].real) < _NEUTRAL * w)


def _same(a: PeriodicOrbit, b: PeriodicOrbit, rtol: float = 1e-6) -> bool:
    """The same orbit (a +1 multiplier found from both sides of a fold)."""
    return abs(a.U - b.U) <= rtol * a.U and abs(a.period_s - b.period_s) <= rtol * a.period_s


def _found(b, events) -> bool:
    """Whether the event ``b`` is among ``events``: the same type at the :func:`_same` orbit."""
    return any(c.type == b.type and _same(c.orbit, b.orbit) for c in events)


def _once(bif: list) -> list:
    """The events of a branch, each once: one found from both sides of a change of section is kept where it was
    found first."""
    return [b for i, b in enumerate(bif) if not _found(b, bif[:i])]


def _cut_overlap(half, earlier: list) -> tuple:
    """The second direction's trace ``half`` ``(orbits, events, iterations)``, which ended on cycles traced, cut
    before the step of its first event that the first direction found too (in ``earlier``, :func:`_found`). It
    had come onto the first direction's cycles before :func:`_revisits` saw it (that trace's chord, where it
    took long steps round a bend, passes off its cycles) and gone on along them."""
    twice = [b.index for b in half[1] if _found(b, earlier)]
    if not twice or min(twice) < 2:  # (none, or the start's own step: not an overlap)
        return half
    i = min(twice)
    return half[0][:i], [b for b in half[1] if b.index < i], half[2][:i]
