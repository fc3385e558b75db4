"""Branches of limit cycles in airspeed: pseudo-arclength continuation of shooting solutions.

The unknowns are ``v = (x0 with its beta entry replaced by the flight time
tau, U)``; the equations are the shooting residual ``F(v) = 0`` of
:mod:`aeroctl.lco.shooting` (n equations, exact state Jacobian from the
monodromy) plus the pseudo-arclength condition ``t . (v - v_k) = ds``
along the unit tangent ``t`` of the last point (Keller 1977), all in
variables scaled by the first orbit's peaks, so the branch is followed
through folds of cycles where ``U`` turns back.

The residual is evaluated on the segment flow of the orbit's switching
sequence (:mod:`aeroctl.lco.segments`: region exponentials at any airspeed,
the switching times solved from the edge conditions), which gives the same
end state and monodromy as the exact plant without building one per
airspeed; the sequence is the exact plant's own switches, read again where
it changes (:mod:`aeroctl.lco._corrector`). The airspeed column ``dF/dU``
is exact on the same flow (the region flows' airspeed derivatives from
their modal forms, :meth:`SegmentFlow.flow`), a forward difference only
where a region has no modal form; it only enters the corrector's
convergence rate.

Stability comes from the Floquet multipliers of every point (saltation is
the identity for this continuous vector field); folds, period doubling,
symmetry breaking, Neimark-Sacker and grazing points between consecutive
points are located by :mod:`aeroctl.lco.bifurcations`.

Away from folds (airspeed component of the tangent ``>= 0.2``) the
corrector holds the airspeed at its predicted value (local
parametrisation, Rheinboldt 1986): no ``dF/dU``. The predictor is the
quadratic through the last three points; the secant of the last two is
the next step's direction and the fold test.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from aeroctl._validate import check_int, check_positive
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant
from aeroctl.lco._corrector import _PIN_U, SYMMETRIC, Problem, _regions, means
from aeroctl.lco._turns import (
    _AWAY,
    _bent_at_edge,
    _cut_overlap,
    _home,
    _homes,
    _key,
    _once,
    _onward,
    _oriented,
    _other_section,
    _retraces,
    _revisits,
    _sharpest_turn,
    _tidy_events,
    _touching,
)
from aeroctl.lco.bifurcations import events_between
from aeroctl.lco.shooting import PeriodicOrbit, ShootingError, _orbit_scale
from aeroctl.model import AeroelasticModel

__all__ = ["OrbitBranch", "continue_orbit"]

_END_MARGIN = 1e-4  # a branch ends where its orbit reaches beyond the edges by less than this [half-gaps]
_NEARSYMMETRIC = 0.05  # |mean| / rms below which a sign flip of all means is a pass through a pitchfork
_END_DS = 1e-3  # steps are halved down to this where they pass through an end of the branch [-]
_HALVED = 0.25  # |x(T/2) - x0| (scaled) below which its sign flip is a pass through a period-doubling point
_TWICE = 1e-6  # |x(T/2) - x0| (scaled) below which the orbit is one of half the period, flown twice
CLOSED = "closed loop: the branch returns to its start (an isola)"
LOOPED = "closed loop: the branch comes back onto cycles it traced"
TURNED = "branch turned back"
ENDPOINT = "end point: the orbit touches the stops only tangentially (linear free-flap oscillation)"
IN_STOP = "end point: the orbit touches the gap only tangentially from a stop (linear flutter oscillation)"
_HANDOVERS = 4  # most changes of section per direction (the orbit leaving the edge it is shot on)


@dataclass(frozen=True)
class OrbitBranch:
    """A continued branch of periodic orbits, ordered along its arclength.

    Attributes
    ----------
    hinge : FreeplayHinge  The gap the branch was computed for.
    orbits : list of PeriodicOrbit  The points.
    bifurcations : list of BifurcationPoint  Located bifurcations, in branch order.
    iterations : ndarray of int  Newton (corrector) iterations per point.
    end_reasons : tuple of str  Why the continuation stopped at the first and at the last point.
    start_index : int  Index of the orbit the continuation started from.
    corrections : dict  Corrector runs (points and bifurcation location) by route: ``"segments"`` on the
        segment flow of a known switching sequence, ``"exact"`` on the exact plant.
    """

    hinge: FreeplayHinge
    orbits: list
    bifurcations: list
    iterations: np.ndarray
    end_reasons: tuple = field(default=("", ""))
    start_index: int = 0
    corrections: dict = field(default_factory=dict)

    @property
    def U(self) -> np.ndarray:
        """Airspeeds [m/s]."""
        return np.array([o.U for o in self.orbits])

    @property
    def frequency_hz(self) -> np.ndarray:
        """Cycle frequencies [Hz]."""
        return np.array([o.frequency_hz for o in self.orbits])

    @property
    def stable(self) -> np.ndarray:
        """Orbital stability of each point (all nontrivial multipliers inside the unit circle)."""
        return np.array([o.stable for o in self.orbits])

    def rms(self, dof: str) -> np.ndarray:
        """RMS of ``"h"`` [m], ``"alpha"`` or ``"beta"`` [rad] along the branch.

        Parameters
        ----------
        dof : {"h", "alpha", "beta"}
            The degree of freedom.
        """
        return np.array([o.rms[dof] for o in self.orbits])

    def scaled(self, factor: float) -> "OrbitBranch":
        """The same branch for the gap scaled by ``factor`` [-].

        The law is positively homogeneous, ``M_fp(c beta; c delta) = c M_fp(beta; delta)``,
        so every orbit scales with the gap: states, RMS, means and margins by
        ``factor``; periods and multipliers unchanged.

        Parameters
        ----------
        factor : float
            New gap over the branch's gap [-], > 0.
        """
        factor = check_positive("factor", factor)

        def sc(o):
            return replace(o, x0=o.x0 * factor, rms={k: v * factor for k, v in o.rms.items()},
                           mean={k: v * factor for k, v in o.mean.items()}, edge_margins=o.edge_margins * factor)

        return OrbitBranch(hinge=self.hinge.scaled(factor), orbits=[sc(o) for o in self.orbits],
                           bifurcations=[replace(b, orbit=sc(b.orbit)) for b in self.bifurcations],
                           iterations=self.iterations, end_reasons=self.end_reasons, start_index=self.start_index,
                           corrections=self.corrections)


def continue_orbit(model: AeroelasticModel, hinge: FreeplayHinge, start: PeriodicOrbit, U_min: float,
                   U_max: float, ds: float = 0.02, ds_min: float = 1e-6, ds_max: float = 0.1,
                   max_points: int = 400, amplitude_max: float = 5.0, tol: float = 1e-10,
                   directions=(-1, 1), locate: bool = True) -> OrbitBranch:
    """Follow the branch through ``start`` in airspeed both ways (pseudo-arclength).

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model (any kind).
    hinge : FreeplayHinge
        The gap; ``start`` must be an orbit of ``FreeplayPlant(model, start.U, hinge)``.
    start : PeriodicOrbit
        A converged orbit (:func:`aeroctl.lco.shooting.shoot`).
    U_min, U_max : float
        Airspeed interval [m/s]; the branch stops when it leaves it.
    ds, ds_min, ds_max : float
        Initial, smallest and largest arclength step in scaled variables [-] (states over their peak on
        ``start``, period over its value, airspeed over a quarter of ``start.U``); where every step fails down
        to ``ds_min``, once more on the point's own sequence, then trying every sequence, airspeed held <-> free.
    max_points : int
        Most points per direction.
    amplitude_max : float
        Stop when the RMS of beta exceeds this many half-gaps [-] (the
        branch is running away to divergent flutter).
    tol : float
        Corrector tolerance on the scaled step and residual [-].
    directions : tuple of int
        Which ways to go from ``start``: ``-1`` (airspeed decreasing at
        first), ``+1``, or both.
    locate : bool
        Detect and locate bifurcations between points.

    Returns
    -------
    OrbitBranch
        Ordered by increasing arclength from the ``-1`` end to the ``+1`` end. A closed branch (end
        reasons "closed loop: ...") ends on the start's cycle, traced the ``-1`` way, or, where its cycles
        come back at other crossings of the section, where a trace comes onto cycles already traced (each
        cycle once). Where an orbit stops reaching the stop its section lies on, or its start crossing
        merges with the next, the branch goes on shot from another crossing, on the same or the other
        edge's section (each orbit's ``section`` says which).
    """
    if not isinstance(start, PeriodicOrbit):
        raise TypeError(f"start must be a PeriodicOrbit, got {type(start).__name__}")
    U_min, U_max = check_positive("U_min", U_min), check_positive("U_max", U_max)
    if not U_min < start.U < U_max:
        raise ValueError(f"start.U={start.U:.6g} m/s must lie inside (U_min, U_max) = ({U_min:.6g}, {U_max:.6g})")
    for name, val in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max), ("amplitude_max", amplitude_max),
                      ("tol", tol)):
        check_positive(name, val)
    max_points = check_int("max_points", max_points, 1)
    if not set(directions) <= {-1, 1} or not directions:
        raise ValueError(f"directions must hold -1 and/or +1, got {directions!r}")
    prob, v0 = _problem(model, hinge, start)
    Jv0, homes = prob.jacobian_at(v0), _homes(prob, start, v0)
    halves, reasons, counts = {}, {}, dict(prob.counts)
    options = (ds, ds_min, ds_max, U_min, U_max, amplitude_max * hinge.half_width, tol, locate)
    for direction in directions:
        if CLOSED in reasons.values():  # traced whole the other way
            reasons[direction] = CLOSED
            continue
        other_way = [[_key(o) for o in h[0]] for h in halves.values()]  # the other direction's trace
        half, reason = _trace(prob, start, v0, _oriented(prob, Jv0, direction), max_points, homes, *options,
                              (), other_way)
        counts = {k: prob.counts[k] for k in counts}
        closed_in, kept = False, None  # kept: the branch before closing in on a turn (restored if that led nowhere)
        for _ in range(_HANDOVERS):  # the orbit left its section: on along the other edge
            other, more = (_other_section(prob, half[0]), None) if reason == TURNED else (None, None)
            own, budget = [[_key(o) for o in half[0][:-1]]], max_points - len(half[0]) + 1
            if other is not None:
                p2, v2 = _problem(model, hinge, other)
                try:
                    t2 = _onward(p2, v2, half[0], ds, tol)
                except (ShootingError, np.linalg.LinAlgError):  # no step from the other edge's crossing
                    t2 = None
                more = None if t2 is None else _trace(p2, other, v2, t2, budget, _homes(p2, other, v2) +
                                                      _homes(p2, start), *options, own, other_way)
            if reason == TURNED and (more is None or len(more[0][0]) < 2 and more[1] == TURNED) and \
                    not closed_in and _bent_at_edge(prob, half[0]):
                # no way on from the other edge, and the turn is next to a grazing the steps went past and came
                # back from (the branch bends sharply there): once, on from the turn with the shortest steps
                closed_in, kept, last = True, half, half[0][-1]
                p2, v2 = _problem(model, hinge, last)
                t2 = v2 - p2.pack_orbit(half[0][-2])
                more = _trace(p2, last, v2, t2 / np.linalg.norm(t2), budget, _homes(p2, last, v2) + _homes(p2, start),
                              _END_DS, *options[1:], own, other_way)
            elif more is not None and len(more[0][0]) > 1:
                kept = None  # on along the other edge from where closing in led: that stays
            if more is None:
                break
            (more, reason), n = more, len(half[0]) - 1  # more[0] is half's last cycle (maybe on the other section)
            counts = {k: counts[k] + p2.counts[k] for k in counts}
            half = (half[0] + more[0][1:], half[1] + [replace(b, index=b.index + n) for b in more[1]],
                    half[2] + more[2][1:])
        half = kept if kept is not None and reason == TURNED else half  # (closing in led only to another turn)
        halves[direction], reasons[direction] = half, reason
    if len(halves) == 2 and reasons[directions[1]] == LOOPED:  # (maybe onto the first direction's cycles)
        halves[directions[1]] = _cut_overlap(halves[directions[1]], halves[directions[0]][1])
    lo, hi = (halves.get(d, ([start], [], [0])) for d in (-1, 1))
    n_lo = len(lo[0])
    orbits = lo[0][::-1] + hi[0][1:]
    bif = _once([replace(b, index=n_lo - b.index) for b in lo[1][::-1]] +
                [replace(b, index=n_lo - 1 + b.index) for b in hi[1]])
    its = np.array(lo[2][::-1] + hi[2][1:], dtype=int)
    return OrbitBranch(hinge=hinge, orbits=orbits, bifurcations=bif, iterations=its,
                       end_reasons=(reasons.get(-1, "start"), reasons.get(1, "start")), start_index=n_lo - 1,
                       corrections=counts)


def _problem(model, hinge, orbit):
    """``(Problem, v)``: the extended system of a branch through ``orbit``, in its units, and its unknowns."""
    prob = Problem(model, hinge, orbit, _orbit_scale(FreeplayPlant(model, orbit.U, hinge), orbit.x0, orbit.period_s))
    return prob, prob.pack_orbit(orbit)


def _trace(prob, start, v, t, max_points, homes, ds, ds_min, ds_max, U_min, U_max, beta_max, tol, locate,
           own=(), other=()):
    """One direction: returns ``((orbits, bifurcations, iterations), end reason)``; ``own``, ``other``: keys
    (:func:`_key`) of this direction's trace before a handover and of the other direction's, whose cycles
    end it where it comes onto them."""
    orbits, bif, its = [start], [], [0]
    v_prev = v_prev2 = None
    away = False  # whether the branch has left its start
    keys = [_key(start)]  # the points so far, by what they are (:func:`_key`)
    prob.s, prob.seq = prob.s0.copy(), prob.seq0  # each direction starts in the start's units and sequence
    prob.pin, prob.persist = True, False
    rms_ref = dict(start.rms)
    d_old = None if prob.half else prob.half_way_difference(v)  # the start's: v is its packed state
    reason = f"max_points={max_points} reached"
    # the sequence v was corrected on; the first failed step from v; this step's airspeed freed; v's own retried
    seq_v, ds_failed, freed, own_again = prob.seq, None, False, False
    while len(orbits) <= max_points:
        try:
            v_new, x_end, Phi, it = prob.correct(_predict(v, t, ds, v_prev, v_prev2), t, v, ds, tol, 8)
            t_new = (v_new - v) / np.linalg.norm(v_new - v)  # secant: the next predictor and the fold test
            o_new = prob.orbit(v_new, x_end, Phi, it)
        except (ShootingError, np.linalg.LinAlgError):
            ds_failed = ds if ds_failed is None else ds_failed
            ds *= 0.5
            if ds < ds_min and not own_again and _regions(prob.seq) != _regions(seq_v):
                # every step failed from the sequence locating the events left: again on v's own
                prob.seq, ds, own_again = seq_v, ds_failed, True
            elif ds < ds_min and not prob.persist:  # every step failed with Newton on the sequence at hand
                prob.persist, ds = True, ds_failed  # (at a grazing): once more, every sequence, held <-> free
            elif ds < ds_min:
                reason = _end_point(prob, orbits[-1]) or "step size fell below ds_min (corrector failed)"
                break
            continue
        seq_new, ds_failed, own_again, prob.persist = prob.seq, None, False, False
        near_end = (not prob.half and np.abs(prob.half_way_difference(v_new)).max() < _HALVED) or \
            (prob.asymmetric and np.abs(means(o_new)).max() < _NEARSYMMETRIC)  # (there the cycles do go back:
        if v_prev is not None and (np.dot(v_new - v, v - v_prev) < 0 or  # half a period on, or mirrored)
                                   not near_end and _retraces(keys, _key(o_new))):
            # the secant reversed, or the step turns straight back onto the cycles traced (a turn unseen)
            if ds > _END_DS:  # the step overshot where the branch ends: close in on it
                ds *= 0.5
                continue
            if prob.pin and abs(t[-1]) >= _PIN_U:  # the airspeed held beyond a sharp bend (at a grazing):
                prob.pin = False  # the shortest step once more with the airspeed free before giving up
                continue
            prob.pin = True
            reason = _end_point(prob, orbits[-1]) or TURNED
            break
        prob.pin = True
        m_new, m_old = means(o_new), means(orbits[-1])
        near_symmetric = max(np.abs(m_new).max(), np.abs(m_old).max()) < _NEARSYMMETRIC
        if prob.asymmetric and (np.abs(m_new).max() < SYMMETRIC or (m_new @ m_old < 0 and near_symmetric)):
            # landed on, or passed through, the symmetric orbit (all means flip together on the pitchfork)
            if np.abs(m_new).max() >= SYMMETRIC and ds > _END_DS:  # passed through: close in on it first
                ds *= 0.5
                continue
            reason = "reaches the symmetric branch at a symmetry-breaking point (beyond: the mirror-image cycle)"
            break
        if not prob.half:  # a period-doubled branch through the branch of half its period: the same cycles
            d_new = prob.half_way_difference(v_new)  # half a period later beyond it
            twice = np.abs(d_new).max() < _TWICE  # or the corrector, near the crossing, turned onto that branch
            if twice or d_old is not None and d_new @ d_old < 0 and \
                    max(np.abs(d_new).max(), np.abs(d_old).max()) < _HALVED:
                if ds > _END_DS:  # passed through the period-doubling point: close in on it first
                    ds *= 0.5
                    continue
                reason = "reaches the branch of half its period at a period-doubling point (beyond: the same " \
                         "cycles half a period later)"
                break
            d_old = d_new
        k = _home(prob, homes, v, v_new, away)
        if k is not None:  # the step passes the start's cycle: the loop closes there
            home = homes[k] * prob.s0 / prob.s
            t_home = (home - v) / np.linalg.norm(home - v)
            if k == 0:
                v_new, o_new, it, t_new, reason = home, start, 0, t_home, CLOSED
            else:  # the same cycle from another of its crossings: corrected there (consistent monodromy)
                try:
                    v_new, x_end, Phi, it = prob.correct(home, t_home, v, float(t_home @ (home - v)), tol, 8)
                    o_new, t_new, reason = prob.orbit(v_new, x_end, Phi, it), t_home, CLOSED
                except (ShootingError, np.linalg.LinAlgError):
                    pass
            if reason == CLOSED and float((_key(o_new) - keys[-1]) @ (keys[1] - keys[0])) < 0:
                # back at the start against the way it left: no loop, but cycles retraced from a turn that
                # went unseen; the trace ends at that turn (the sharpest, by what the orbits are)
                turn = _sharpest_turn(keys)
                orbits, its, reason = orbits[:turn + 1], its[:turn + 1], TURNED
                bif = [b for b in bif if b.index <= turn]
                break
        k_new = _key(o_new)
        back_on, met = (0, False) if reason == CLOSED else _revisits(keys, k_new, own, other)
        if back_on > 0 or met:  # on cycles traced already: round a loop, or onto the other direction's trace
            reason = LOOPED
            break
        if back_on < 0 and o_new.n_switches != orbits[-1].n_switches and not freed and abs(t[-1]) >= _PIN_U:
            prob.pin, freed = False, True  # onto cycles traced, on another sequence: the airspeed was held
            continue  # beyond a fold (no orbit like the last one there): once more with the airspeed free
        if back_on < 0:  # against them: a retrace unseen, from the sharpest turn on (by what the orbits are)
            turn = _sharpest_turn(keys + [k_new]) if len(keys) > 1 else 0  # (first step: back at once)
            orbits, its = orbits[:turn + 1], its[:turn + 1]
            bif = [b for b in bif if b.index <= turn]
            reason = _end_point(prob, orbits[-1]) or TURNED
            break
        away = away or np.linalg.norm((v_new - homes[0] * prob.s0 / prob.s) * prob.s / prob.s0) > \
            _AWAY * np.linalg.norm((v_new - v) * prob.s / prob.s0)
        if locate:
            bif += [replace(b, index=len(orbits) + b.index)
                    for b in events_between(prob, orbits[-1], o_new, v, v_new, v_prev, t, t_new, tol,
                                                  orbits[-2] if len(orbits) > 1 else None)]
        if reason == CLOSED:
            orbits.append(o_new)  # (the start itself, or its cycle from another crossing)
            its.append(it)
            break
        v_prev, v_prev2, seq_v, freed = v, v_prev, seq_new, False
        orbits.append(o_new)
        keys.append(k_new)
        its.append(it)
        v, t = v_new, t_new
        growth = max(o_new.rms[k] / rms_ref[k] for k in rms_ref)
        if growth > 2:  # a growing orbit: keep the steps relative to its size
            v, t, v_prev, v_prev2 = prob.rescale(growth, v, t, v_prev, v_prev2)
            rms_ref = {k: growth * r for k, r in rms_ref.items()}
        ds = min(ds * 1.5, ds_max) if it <= 3 else (ds * 0.7 if it >= 6 else ds)
        if not U_min <= o_new.U <= U_max:
            reason = "left the airspeed range"
            break
        if o_new.rms["beta"] > beta_max:
            reason = "amplitude bound reached (divergent flutter)"
            break
        if o_new.edge_margins.max() < _END_MARGIN * prob.hinge.half_width:
            reason = ENDPOINT
            break
    bif, prob.persist = _tidy_events(prob, bif), False
    return (orbits, bif, its), reason


def _end_point(prob, o):
    """The end point ``o`` is, where a trace can go no further: ENDPOINT (the orbit touches the stops only),
    IN_STOP (it touches the gap only, from a stop), or None (:func:`aeroctl.lco._turns._touching`)."""
    return {"stops": ENDPOINT, "gap": IN_STOP}.get(_touching(prob, o))


def _predict(v, t, ds, v_prev, v_prev2):
    """Predictor ``ds`` along the secant ``t`` from ``v``: the quadratic through the last three points
    (parametrised by their arclength along ``t``) where there are three, else the secant line."""
    if v_prev is None or v_prev2 is None:
        return v + ds * t
    s1, s2 = float(t @ (v_prev - v)), float(t @ (v_prev2 - v))
    if not s2 < s1 < 0.0:  # not behind one another along t (a sharp turn): the secant line
        return v + ds * t
    w1 = ds * (ds - s2) / (s1 * (s1 - s2))
    w2 = ds * (ds - s1) / (s2 * (s2 - s1))
    return v + w1 * (v_prev - v) + w2 * (v_prev2 - v)  # Lagrange at s = ds through (0, v), (s1, v1), (s2, v2)
