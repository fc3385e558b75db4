"""The continuation's extended system: residual, Jacobian and Newton corrector in scaled variables.

The residual is the shooting residual of :mod:`aeroctl.lco.shooting`,
evaluated on the segment flow of :mod:`aeroctl.lco.segments` along the
switching sequence of the last orbit (the exact plant's own switches);
where a Newton iterate leaves that sequence its own is read and Newton goes
on; where that fails too, the recently seen sequences are tried, then the
one read at the predicted point, and last the exact plant, each residual
the segment flow along that flight's own switches.
"""

from __future__ import annotations

import numpy as np

from aeroctl.freeplay import IB, IBD, FreeplayPlant
from aeroctl.lco.segments import SegmentFlow, SequenceError
from aeroctl.lco.shooting import (
    _N_SAMPLES,
    PeriodicOrbit,
    ShootingError,
    _finish,
    orbit_from_parts,
    residual,
)
from aeroctl.lco.signals import sampled_signals

__all__ = ["Problem", "means", "SYMMETRIC"]

_DU_REL = 1e-7  # relative airspeed step of the forward difference dF/dU (exact plant, no modal form)
_PIN_U = 0.2  # |t_U| above which the corrector holds the airspeed (far from folds)
_U_SCALE = 0.25  # the airspeed's unit in the arclength metric, as a fraction of the start's airspeed
SYMMETRIC = 1e-6  # |mean| / rms of h, alpha, beta below which an orbit of an odd field is symmetric
_SAME_FLOW = 1e-8  # largest scaled difference between segment flow and exact plant for the same sequence
_REREADS = 2  # sequences read at Newton iterates that left theirs, per correction
_KNOWN = 4  # switching sequences remembered (a grazing's location goes back and forth across it)
_CHECK_EVERY = 25  # points on the segment flow between checks against the exact plant
_KEEP_FLOWS = 16  # corrected points whose segment-flow samples are kept (bifurcation location revisits them)


class Problem:
    """The extended system in scaled variables.

    Residuals come from the segment flow (:mod:`aeroctl.lco.segments`) along
    the switching sequence of the last orbit (the exact plant's switches);
    where that sequence no longer holds (a switching root is lost, a
    segment vanishes, a sample leaves its segment's region, or the exact
    plant disagrees at a periodic check) the iterate's own sequence is
    read, then the sequences seen lately are tried, then the one read at
    the predicted point, and last the exact plant's residual; the sequence
    is then read again at the corrected point.
    """

    def __init__(self, model, hinge, orbit: PeriodicOrbit, x_scale):
        self.model, self.hinge, self.half, self.section = model, hinge, orbit.half_period_map, orbit.section
        self.n = orbit.x0.size
        tau = orbit.period_s / 2 if self.half else orbit.period_s
        self.s = np.append(np.asarray(x_scale, dtype=float), _U_SCALE * orbit.U)
        self.s[IB] = tau
        self.edge = orbit.x0[IB]
        self.edge_scale = hinge.half_width if hinge.half_width > 0 else 1.0
        self.s0 = self.s.copy()
        odd = hinge.delta_lo == -hinge.delta_hi  # an odd field: a full-period branch may be an asymmetric pair's
        self.asymmetric = odd and not self.half and np.abs(means(orbit)).max() >= SYMMETRIC
        self._plants: dict = {}
        self.segments = SegmentFlow(model, hinge)
        self.seq = None  # (regions, durations) of the last orbit, or None: exact plant only
        self.fast = True  # evaluate on the segment flow (False: on the exact plant)
        self.pin = True  # hold the airspeed where the branch is steep in it (False: pseudo-arclength always)
        self.persist = False  # after every step failed: try every sequence, the airspeed held where it was free
        self.counts = {"segments": 0, "exact": 0}  # corrected points by route
        self._flows: dict = {}  # id(v) -> (v, samples) of the points corrected lately on the segment flow
        self._known: dict = {}  # regions -> durations of the sequences seen lately
        self.read_sequence(orbit.x0, tau, orbit.U)
        self.seq0 = self.seq  # the start's sequence: each direction of the continuation begins from it
        self._remember()

    def rescale(self, factor, *vectors):
        """Multiply the states' units by ``factor``; the given scaled vectors re-expressed (tangent renormalised)."""
        r = np.ones(self.n + 1)
        r[:self.n] = factor
        r[IB] = 1.0
        self.s = self.s * r
        out = [None if w is None else w / r for w in vectors]
        out[1] = out[1] / np.linalg.norm(out[1])
        return out

    def plant(self, U):
        """The exact plant at airspeed ``U`` [m/s] (a few cached)."""
        if U not in self._plants:
            if len(self._plants) > 8:
                self._plants.clear()
            self._plants[U] = FreeplayPlant(self.segments.model, U, self.hinge)  # the free model: no rebuild
        return self._plants[U]

    def read_sequence(self, x, tau, U):
        """The switching sequence of the flight from ``x`` over ``tau`` on the exact plant (None if unreadable).

        The plant's own crossings (:meth:`SegmentFlow.from_switches`), accepted
        where the segment flow along them ends where the plant does.
        """
        exact = self._exact_flight(x, tau, U)
        self.seq = None if exact is None else exact[0]

    def _exact_flight(self, x, tau, U, with_dU=False):
        """``((regions, durations), (x_end, Phi, durations[, dx/dU]))``: the segment flow along the exact
        plant's own switches of this flight, or None where it does not end where the plant does."""
        x_exact, regions, times = self.plant(U).switching_sequence(x, tau)
        try:
            regions, durations = SegmentFlow.from_switches(regions, times, tau)
            out = self.segments.flow(U, x, tau, regions, durations, with_dU=with_dU)
        except SequenceError:
            return None
        if not np.abs((out[0] - x_exact) / self.s[:self.n]).max() < _SAME_FLOW:
            return None
        return (regions, out[2]), out

    def unpack(self, v):
        """``(x0 [SI], tau [s], U [m/s])`` of the scaled unknowns ``v``."""
        w = v * self.s
        x = w[:self.n].copy()
        tau, U = x[IB], w[self.n]
        x[IB] = self.edge
        return x, tau, U

    def pack(self, x, tau, U):
        """Scaled unknowns of ``(x0 [SI], tau [s], U [m/s])``."""
        w = np.append(np.asarray(x, dtype=float), U)
        w[IB] = tau
        return w / self.s

    def pack_orbit(self, orbit: PeriodicOrbit, x=None):
        """Scaled unknowns of ``orbit`` (its time of flight: half the period on the half-period map), from its
        own ``x0`` or from ``x``, another state of the same cycle on this problem's section.

        Parameters
        ----------
        orbit : PeriodicOrbit
            The cycle.
        x : ndarray (n,), optional
            A state of it on the section [SI] (default ``orbit.x0``).
        """
        tau = orbit.period_s / 2 if self.half else orbit.period_s
        return self.pack(orbit.x0 if x is None else x, tau, orbit.U)

    def rhs(self, v, x_end):
        """Vector field at ``x_end`` at the airspeed of ``v`` [SI/s]."""
        return self.segments.rhs(self.unpack(v)[2], x_end)

    def _residual(self, x, tau, U, with_dU=False):
        """``(F, J, x_end, Phi, dF/dU or None)``: ``dF/dU`` exact on the segment flow (modal form) when asked.

        On the exact plant (no sequence, or ``fast`` off) the flight's own
        switches give the segment flow that reproduces it (with its exact
        ``dF/dU``); only where they do not is the plant's transition used.
        """
        if not self.fast or self.seq is None:
            exact = self._exact_flight(x, tau, U, with_dU)
            if exact is None:
                return residual(self.plant(U), x, tau, self.half) + (None,)
            x_end, Phi, durations, *dU = exact[1]
        else:
            regions, durations = self.seq
            x_end, Phi, durations, *dU = self.segments.flow(U, x, tau, regions, durations, with_dU=with_dU)
            self.seq = (regions, durations)
        sign = 1.0 if self.half else -1.0
        J = Phi + sign * np.eye(self.n)
        J[:, IB] = self.segments.rhs(U, x_end)
        return x_end + sign * x, J, x_end, Phi, dU[0] if dU else None

    def evaluate(self, v, with_dU: bool = True):
        """Scaled residual, scaled Jacobian (n x n+1, last column NaN unless ``with_dU``), end state, Phi."""
        x, tau, U = self.unpack(v)
        if not (tau > 0 and U > 0):
            raise ShootingError("continuation left the domain (period or airspeed <= 0)")
        F, J, x_end, Phi, col = self._residual(x, tau, U, with_dU)
        if col is None:
            col = np.full(self.n, np.nan)
            if with_dU:  # no modal form, or the exact plant: forward difference
                dU = _DU_REL * U
                seq = self.seq
                col = (self._residual(x, tau, U + dU)[0] - F) / dU
                self.seq = seq
        Jv = np.column_stack([J, col]) * self.s[None, :] / self.s[:self.n, None]
        return F / self.s[:self.n], Jv, x_end, Phi

    def jacobian_at(self, v) -> np.ndarray:
        """Scaled Jacobian (n x n+1, with ``dF/dU``) at a corrected point ``v``, on its own switching sequence.

        Where the current sequence does not hold at ``v`` (a segment of
        rounding length at the section, or a point corrected on another
        sequence) the sequence is read at ``v``; where none can be read, the
        exact plant's residual is used.

        Parameters
        ----------
        v : ndarray
            A corrected point (scaled unknowns) [-].
        """
        try:
            return self.evaluate(v)[1]
        except SequenceError:
            self.read_sequence(*self.unpack(v))
        try:
            return self.evaluate(v)[1]
        except SequenceError:
            self.fast = False
            try:
                return self.evaluate(v)[1]
            finally:
                self.fast = True

    def tangent(self, Jv, t_prev):
        """Unit null vector of the scaled Jacobian ``Jv``, oriented by ``t_prev``."""
        A = np.vstack([Jv, t_prev])
        t = np.linalg.solve(A, np.append(np.zeros(self.n), 1.0))
        return t / np.linalg.norm(t)

    def correct(self, v_pred, t_dir, v_base, s_target, tol, max_iter):
        """Newton from ``v_pred`` (:meth:`_newton`), on the segment flow when its sequence holds.

        Returns ``(v, x_end, Phi, iterations)``; where it fails, the sequence is left as it was.
        """
        entry = self.seq
        try:
            return self._correct(v_pred, t_dir, v_base, s_target, tol, max_iter)
        except (ShootingError, np.linalg.LinAlgError):
            self.seq = entry
            raise

    def _correct(self, v_pred, t_dir, v_base, s_target, tol, max_iter):
        current = [] if self.seq is None else [self.seq]
        queue = current + [q for q in reversed(self._known.items()) if not current or q[0] != current[0][0]]
        tried, read = set(), False
        while True:  # the last orbit's sequence, others seen lately, then the one read at the predicted point
            if not queue:
                if read:
                    break
                read = True
                self.read_sequence(*self.unpack(v_pred))
                if self.seq is None or self.seq[0] in tried:
                    break
                queue = [self.seq]
            self.seq = queue.pop(0)
            first = not tried
            tried.add(self.seq[0])
            try:
                v, x_end, Phi, it = self._newton(v_pred, t_dir, v_base, s_target, tol, max_iter)
                samples = self._segment_samples(v, self.seq)  # also checks every segment stays in its region
                if len(self._flows) >= _KEEP_FLOWS:
                    self._flows.pop(next(iter(self._flows)))
                self._flows[id(v)] = (v, samples)
                self.counts["segments"] += 1
                if self.counts["segments"] % _CHECK_EVERY == 0:
                    self._check(v, x_end)
                self._remember()
                return v, x_end, Phi, it
            except SequenceError:  # not this sequence
                continue
            except (ShootingError, np.linalg.LinAlgError):  # Newton itself failed: the same on the exact plant
                if first and not self.persist:  # (unless told to persist: a fold beside a grazing)
                    raise
        self.fast = False
        try:
            out = self._newton(v_pred, t_dir, v_base, s_target, tol, max_iter)
        finally:
            self.fast = True
        self.counts["exact"] += 1
        self.read_sequence(*self.unpack(out[0]))
        self._remember()
        return out

    def _remember(self):
        """Keep the current sequence among the few seen lately (most recent last)."""
        if self.seq is not None:
            self._known.pop(self.seq[0], None)
            self._known[self.seq[0]] = self.seq[1]
            if len(self._known) > _KNOWN:
                self._known.pop(next(iter(self._known)))

    def _check(self, v, x_end):
        """Compare the end state with the exact plant's (a switch too short for the samples would show)."""
        x, tau, U = self.unpack(v)
        if np.abs((self.plant(U).transition(x, tau)[0] - x_end) / self.s[:self.n]).max() > _SAME_FLOW:
            raise SequenceError("the exact plant disagrees with the segment flow")

    def _segment_samples(self, v, seq):
        """``(t, X, acc, period)``: one period of the orbit of ``v`` sampled on the segment flow of the
        switching sequence ``seq`` (SequenceError where it leaves its segments' regions)."""
        x, tau, U = self.unpack(v)
        regions, durations = seq
        count = _N_SAMPLES // 2 if self.half else _N_SAMPLES
        period = 2 * tau if self.half else tau
        t, X, acc = self.segments.samples(U, x, regions, durations, period / _N_SAMPLES, count, rows=IBD + 1)
        if self.half:  # odd field: the second half is the mirror image of the first
            t = np.arange(_N_SAMPLES + 1) * (period / _N_SAMPLES)
            X, acc = np.hstack([X, -X[:, 1:]]), np.concatenate([acc, -acc[1:]])
        return t, X, acc, period

    def _newton(self, v_pred, t_dir, v_base, s_target, tol, max_iter):
        """Newton from ``v_pred``; returns ``(v, x_end, Phi, iterations)``.

        Where the branch is steep in airspeed (``|t_U| >= 0.2``) the airspeed
        is held at the predicted value (local parametrisation: one plant per
        point, no ``dF/dU``), and where the steps persist after every one
        failed (``persist``) the other way round; elsewhere, near folds, the pseudo-arclength
        condition ``t . (v - v_base) = s_target`` closes the system, with
        ``dF/dU`` from the first iterate (chord). A step no shorter than the
        one before ends the run (ShootingError: the caller shortens the arclength step).
        """
        v = v_pred.copy()
        pinned = self.pin and (abs(t_dir[-1]) >= _PIN_U) != self.persist
        col, step, reads = None, np.inf, 0
        for it in range(1, max_iter + 1):
            try:
                F, Jv, x_end, Phi = self.evaluate(v, with_dU=not pinned and col is None)
            except SequenceError:  # the iterate has left the sequence: read the iterate's own, go on
                if it == 1 or reads == _REREADS or not self.fast:
                    raise
                reads += 1
                self.read_sequence(*self.unpack(v))
                if self.seq is None:
                    raise
                F, Jv, x_end, Phi = self.evaluate(v, with_dU=not pinned and col is None)
            if pinned:  # the airspeed column is not needed
                dv = np.append(np.linalg.solve(Jv[:, :self.n], -F), 0.0)
            else:
                col = Jv[:, -1] if col is None else col
                Jv[:, -1] = col
                g = float(t_dir @ (v - v_base) - s_target)
                dv = np.linalg.solve(np.vstack([Jv, t_dir]), -np.append(F, g))
            if not np.all(np.isfinite(dv)):
                break
            step, last = float(np.abs(dv).max()), step
            if step < tol:  # converged: v is within tol of the root (quadratic convergence), and
                if np.abs(F).max() < 100 * tol:  # its end state and Phi are at hand (the tiny step not taken)
                    return v, x_end, Phi, it
            elif step >= last:  # the steps stopped contracting: Newton diverges from this predictor
                break
            v = v + dv
        if reads:  # not Newton's failure alone: the sequence changed on the way (the caller tries others)
            raise SequenceError("corrector did not converge across a change of switching sequence")
        raise ShootingError("corrector did not converge")

    def half_way_difference(self, v) -> np.ndarray:
        """The state half a period on less the start, h, alpha and the rates of h, alpha, beta (beta's rate
        standing for beta), each over its unit [-] (full-period map only).

        It vanishes, and changes sign, where a period-doubled branch meets the branch of half its period
        (its orbits then repeat themselves twice per period).

        Parameters
        ----------
        v : ndarray
            A corrected point (scaled unknowns) [-].
        """
        known = self._flows.get(id(v))
        if known is not None and known[0] is v:
            X = known[1][1]  # the kept segment-flow samples: column _N_SAMPLES // 2 is half the period
            d = X[:, _N_SAMPLES // 2] - X[:, 0]
        else:
            x, tau, U = self.unpack(v)
            d = (self.plant(U).transition(x, tau / 2)[0] - x)[:IBD + 1]
        keep = np.arange(IBD + 1) != IB  # beta's unit slot holds the flight time
        return d[keep] / self.s[:IBD + 1][keep]

    def orbit(self, v, x_end, Phi, it, err=0.0):
        """The :class:`PeriodicOrbit` of a corrected ``v`` (signals from the segment-flow samples when taken)."""
        x, tau, U = self.unpack(v)
        known = self._flows.get(id(v))
        if known is not None and known[0] is v:
            t, X, acc, period = known[1]
            return orbit_from_parts(U, x, tau, self.half, self.section, self.segments.rhs(U, x_end), Phi, it,
                                    err, sampled_signals(t, X, acc, self.hinge, period))
        return _finish(self.plant(U), x, tau, self.half, self.section, Phi, x_end, it, err)


def _regions(seq):
    """The regions of a switching sequence ``(regions, durations)``, None for none (the exact plant)."""
    return None if seq is None else seq[0]


def means(o: PeriodicOrbit) -> np.ndarray:
    """Means of h, alpha, beta over their RMS: zero on a symmetric orbit of an odd field."""
    return np.array([o.mean[k] / o.rms[k] if o.rms[k] > 0 else 0.0 for k in ("h", "alpha", "beta")])
