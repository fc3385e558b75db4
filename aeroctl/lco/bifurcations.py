"""Bifurcations of periodic orbits between two points of a branch: detection, location, type.

Test functions, each changing sign at its bifurcation, are evaluated on corrected points along the
arclength and located by safeguarded inverse interpolation:

- fold: the airspeed component of the branch tangent (a real multiplier through +1 where ``U`` turns back);
- stability changes: ``det(M + I)`` of the solved map's Jacobian (a real
  multiplier through -1: period doubling, or symmetry breaking on the
  half-period map of a symmetric orbit), the bialternate product
  ``prod (mu_i mu_j - 1)`` (a complex pair through the unit circle:
  Neimark-Sacker, a torus; kept only if the located pair is complex and
  on the circle) and ``det(M - I)`` without a fold (a branch point);
- grazing: where the number of edge crossings per period changes (a
  turning point of beta passes an edge), the signed distance to its edge
  of the turning point of beta nearest to one (``PeriodicOrbit.edge_margins``);
  where no corrected point puts that turning point on the edge (a sharp
  bend of the branch), reported unlocated at the point after the step.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from aeroctl.lco.shooting import PeriodicOrbit, ShootingError, _map_jacobian

__all__ = ["BifurcationPoint", "BIFURCATION_TYPES", "events_between"]

_GRAZE = 1e-5  # a located grazing must bring a turning point this close to an edge [half-gaps]
_REAL = 1e-9  # |Im mu| below which a multiplier is real
_ON_CIRCLE = 1e-5  # a located stability change must bring its multiplier this close to the unit circle
_XTOL = 1e-6  # location tolerance on the arclength, over the bracket [-]
_XTOL_COUNT = 1e-10  # the same for a bisected count of multipliers outside the circle (square-root steep) [-]
_PAIR_NEAR = 0.2  # a complex pair within this of the unit circle at both ends of a step crossed it in the step [-]
BIFURCATION_TYPES = ("fold", "period-doubling", "symmetry-breaking", "branch-point", "neimark-sacker", "grazing")
_MOVES = dict(zip(BIFURCATION_TYPES, (1, 1, 1, 1, 2, 0)))  # multipliers each type moves across the circle


@dataclass(frozen=True)
class BifurcationPoint:
    """A located bifurcation of a branch.

    Attributes
    ----------
    type : str  One of ``BIFURCATION_TYPES``.
    orbit : PeriodicOrbit  The orbit at the located point.
    multiplier : complex  The critical multiplier of the solved map (NaN for a grazing).
    index : int  It lies between branch points ``index - 1`` and ``index``.
    located : bool  False where its test changed sign between the two points but no corrected point
        could be placed at the root (a sharp bend of the branch at a grazing): ``orbit`` is then the point
        after the step and ``multiplier`` its multiplier nearest the critical one.
    """

    type: str
    orbit: PeriodicOrbit
    multiplier: complex
    index: int
    located: bool = True

    @property
    def U(self) -> float:
        """Airspeed [m/s]."""
        return self.orbit.U


def _tests(mu) -> np.ndarray:
    """Test functions of the solved map's multipliers ``mu``, each changing sign where its bifurcation is:
    ``det(M - I)`` (a real multiplier through +1), ``det(M + I)`` (through -1) and the bialternate
    ``prod_{i<j} (mu_i mu_j - 1)`` (a complex pair through the unit circle, or a neutral saddle).

    Each factor is divided by ``max(1, |factor|)`` (continuous and positive: same signs and roots, no
    overflow). Unlike counts of multipliers outside the circle, these do not change where two
    multipliers meet off the circle, nor cancel where two kinds cross within one step.
    """
    i, j = _pairs(mu.size)
    with np.errstate(over="ignore", invalid="ignore"):
        pair = mu[i] * mu[j]
    big = ~(np.abs(pair) <= 1e100)  # there (mu_i mu_j - 1) / |mu_i mu_j - 1| is the product's phase to rounding
    factors = [_bounded(mu - 1.0), _bounded(mu + 1.0), _bounded(np.where(big, 0.0, pair) - 1.0)]
    if big.any():
        factors[2] = np.where(big, (mu[i] / np.abs(mu[i])) * (mu[j] / np.abs(mu[j])), factors[2])
    return np.array([np.prod(f).real for f in factors])


def _root(g, lo, hi, xtol, known, first=None, slope=None, max_iter=24):
    """Root of ``g`` on ``[lo, hi]`` from the exact values ``known`` [(s, g(s))] and an optional first guess.

    Inverse quadratic interpolation through the three latest values (secant
    through two; Newton with ``slope`` from one), replaced by bisection where
    it falls outside the tightest bracket of values of opposite sign inside
    ``[lo, hi]`` or, as in Brent's method, where it is not shorter than half
    the step before last (``known`` values outside ``[lo, hi]`` only
    interpolate). Once an estimate moves less than ``xtol``, one value
    ``2 xtol`` beyond it confirms the sign change (the estimates can creep
    towards a bracket's end). Returns the evaluated point nearer the root, so
    its corrected orbit is at hand; every value costs a corrected point, so
    no more are asked for than these steps need.
    """
    pts = list(known)
    steps = []
    s = _next(pts, lo, hi, slope, steps) if first is None else first
    for _ in range(max_iter):
        s = min(max(s, lo), hi)
        gs = g(s)
        if gs == 0.0:
            return s
        pts.append((s, gs))
        s_new = _next(pts, lo, hi, slope, steps)
        if abs(s_new - s) <= xtol:
            s_c = min(max(s + math.copysign(2.0 * xtol, s_new - s if s_new != s else _toward(pts, s, lo, hi)),
                          lo), hi)
            g_c = g(s_c)
            pts.append((s_c, g_c))
            if g_c == 0.0 or np.sign(g_c) != np.sign(gs):
                return s_c if abs(g_c) < abs(gs) else s
            s_new = _next(pts, lo, hi, slope, steps)
        s = s_new
    raise RuntimeError("root not located")


def _bracket(pts, lo=-math.inf, hi=math.inf):
    """The tightest pair of points in ``[lo, hi]`` with values of opposite sign, ``(s_neg, s_pos)``, or None."""
    inside = [p for p in pts if lo <= p[0] <= hi]
    neg, pos = [p[0] for p in inside if p[1] < 0], [p[0] for p in inside if p[1] > 0]
    if not (neg and pos):
        return None
    return min(((n, q) for n in neg for q in pos), key=lambda nq: abs(nq[0] - nq[1]))


def _toward(pts, s, lo, hi):
    """The direction from ``s`` to the other end of the bracket (+1 or -1)."""
    b = _bracket(pts, lo, hi)
    if b is None:
        return 1.0
    other = b[1] if abs(b[0] - s) <= abs(b[1] - s) else b[0]
    return 1.0 if other > s else -1.0


def _next(pts, lo, hi, slope, steps):
    """Next estimate of :func:`_root` (``steps``: the distances moved so far, appended to)."""
    b = _bracket(pts, lo, hi)
    if b is None:  # no sign change yet: interpolate (or Newton from one value) and stay in [lo, hi]
        near = sorted(pts, key=lambda p: abs(p[1]))[:2]
        if len(near) == 1:
            s_new = near[0][0] - near[0][1] / slope
        else:
            (s0, g0), (s1, g1) = near
            s_new = s1 - g1 * (s1 - s0) / (g1 - g0) if g1 != g0 else 0.5 * (s0 + s1)
        return min(max(s_new, lo), hi)
    b_lo, b_hi = sorted(b)
    use = pts[-3:] if len({p[1] for p in pts[-3:]}) == 3 else pts[-2:]  # the latest values
    if len(use) == 3:  # Lagrange in g, at g = 0
        (s0, g0), (s1, g1), (s2, g2) = use
        s_new = (s0 * g1 * g2 / ((g0 - g1) * (g0 - g2)) + s1 * g0 * g2 / ((g1 - g0) * (g1 - g2)) +
                 s2 * g0 * g1 / ((g2 - g0) * (g2 - g1)))
    else:
        (s0, g0), (s1, g1) = use
        s_new = s1 - g1 * (s1 - s0) / (g1 - g0) if g1 != g0 else 0.5 * (b_lo + b_hi)
    s_last = pts[-1][0]
    if not (b_lo < s_new < b_hi and (len(steps) < 2 or abs(s_new - s_last) < 0.5 * steps[-2])):
        s_new = 0.5 * (b_lo + b_hi)  # outside the bracket, or not converging fast enough: bisect
    steps.append(abs(s_new - s_last))
    return s_new


def _pair_test(mu) -> float:
    """``|mu| - 1`` of the complex multiplier nearest to the circle (-1 where none is complex): it changes sign
    where that pair crosses the circle and, unlike the bialternate product, not where, in the same step, two
    real multipliers pass through a product of 1 or a pair inside the circle meets on the real axis."""
    mu = mu[np.abs(mu.imag) > _REAL]
    if not mu.size:
        return -1.0
    d = np.abs(mu) - 1.0
    return float(d[np.argmin(np.abs(d))])


def _complex_counts(o) -> tuple:
    """Complex multipliers of the solved map: how many, and how many outside the unit circle."""
    mu = o.map_multipliers[np.abs(o.map_multipliers.imag) > _REAL]
    return mu.size, int(np.count_nonzero(np.abs(mu) > 1.0))


def _orbit_tests(o: PeriodicOrbit) -> np.ndarray:
    """:func:`_tests` of an orbit's multipliers (each point is the end of one step and the start of the next)."""
    return _tests_of(np.asarray(o.map_multipliers, dtype=complex).tobytes())


@functools.lru_cache(maxsize=4)
def _tests_of(mu_bytes: bytes) -> np.ndarray:
    return _tests(np.frombuffer(mu_bytes, dtype=complex))


@functools.lru_cache(maxsize=8)
def _pairs(n: int):
    """Index pairs ``i < j`` of ``n`` multipliers."""
    return np.triu_indices(n, 1)


def _bounded(f):
    """``f / max(1, |f|)``: the same sign and roots, modulus at most 1."""
    return f / np.maximum(np.abs(f), 1.0)


def events_between(prob, a: PeriodicOrbit, b: PeriodicOrbit, v_a, v_b, v_prev, t_a, t_b, tol, prev=None):
    """Bifurcations between consecutive points ``a`` and ``b`` of a branch.

    The test functions are evaluated on points corrected along the
    arclength ``s = t_a . (v - v_a)`` from a quadratic interpolant through
    the previous point, ``a`` and ``b`` (the corrector then converges in two
    or three iterations). A change of sign of the airspeed components of
    ``t_a`` and ``t_b`` puts the fold between the previous point and ``b``.
    An event no corrected point reached (the branch bends sharply within
    the step, at a grazing, and folds back along ``t_a``: the points jump
    across the bend) is sought once more along the chord from ``a`` to
    ``b``, onto which a single bend projects without folding back (every sequence tried, the airspeed free).

    Parameters
    ----------
    prob : object
        The continuation problem (:mod:`aeroctl.lco.continuation`): ``correct``,
        ``evaluate``, ``tangent``, ``orbit``, ``rhs`` and ``half``.
    a, b : PeriodicOrbit
        Consecutive points of the branch.
    v_a, v_b : ndarray
        Their scaled unknowns [-].
    v_prev : ndarray or None
        Scaled unknowns of the point before ``a`` (None at the branch's start) [-].
    t_a, t_b : ndarray
        Unit secants into ``a`` and into ``b`` (scaled) [-].
    tol : float
        Corrector tolerance (scaled) [-].
    prev : PeriodicOrbit, optional
        The point of ``v_prev``: its test values start the interpolation where they lie on ``a``'s side.

    Returns
    -------
    list of BifurcationPoint
        With ``index`` -1 for a point between the previous point and ``a``, else 0; ``located`` False
        (at ``b``, or at ``a`` for a fold whose det(M - I) changed sign before ``a``) for a fold or a
        multiplier through +-1 (or a pair through the circle) whose test changed sign but whose root no
        corrected point reached, or a grazing (the count of edge crossings per period changed) that no
        corrected point put on the edge.
    """
    out = _events(prob, a, b, v_a, v_b, v_prev, t_a, t_b, tol, prev)
    missed = {e.type for e in out if not e.located}
    if missed:  # (the corrector persisting, every sequence tried, with the airspeed free: either side of the bend)
        chord, saved = (v_b - v_a) / np.linalg.norm(v_b - v_a), (prob.persist, prob.pin)
        prob.persist, prob.pin = True, False
        try:
            again = {e.type: e for e in _events(prob, a, b, v_a, v_b, None, chord, t_b, tol, None, missed) if e.located}
        finally:
            prob.persist, prob.pin = saved
        out = [again.pop(e.type) if not e.located and e.type in again else e for e in out]
    return out


def _events(prob, a, b, v_a, v_b, v_prev, t_a, t_b, tol, prev, only=None):
    """:func:`events_between` along ``t_a``; ``only``: the types sought (default all)."""
    fold = t_a[-1] * t_b[-1] < 0 and (only is None or "fold" in only)
    ta, tb = _orbit_tests(a), _orbit_tests(b)
    if not fold and a.n_switches == b.n_switches and np.array_equal(np.sign(ta), np.sign(tb)) and \
            _complex_counts(a)[1] == _complex_counts(b)[1]:
        return []  # nothing changes between the two points (the usual case: no corrected point needed)
    out = []
    s_b = float(t_a @ (v_b - v_a))
    nodes = [(0.0, v_a), (s_b, v_b)] + ([] if v_prev is None else [(float(t_a @ (v_prev - v_a)), v_prev)])

    def guess(s):  # Lagrange interpolation through the known points, in the arclength along t_a
        out_v = np.zeros_like(v_a)
        for i, (si, vi) in enumerate(nodes):
            w = 1.0
            for j, (sj, _) in enumerate(nodes):
                if j != i:
                    w *= (s - sj) / (si - sj)
            out_v = out_v + w * vi
        return out_v

    corrected = {}  # s -> corrected point: the root returned is the last one corrected

    def at(s):
        if s not in corrected:
            start = guess(s)
            if corrected:  # a point corrected nearer than the interpolant's nodes: start from it along t_a
                s_near = min(corrected, key=lambda q: abs(q - s))
                if abs(s_near - s) < min(abs(q - s) for q, _ in nodes):
                    start = corrected[s_near][0] + (s - s_near) * t_a
            try:
                corrected[s] = prob.correct(start, t_a, v_a, s, tol, 12)
            except (ShootingError, np.linalg.LinAlgError):  # too far from the known points (a long step):
                corrected[s] = _march(s)  # march to it in sub-steps
        return corrected[s]

    def _march(s):
        """Corrected point at ``s`` reached from the nearest known one in 2, 4, then 8 sub-steps, each predicted
        by the interpolant's increment from the point corrected before it."""
        known = [(q, c[0]) for q, c in corrected.items()] + [(q, v) for q, v in nodes[:2]]
        s0, v0 = min(known, key=lambda qv: abs(qv[0] - s))
        for n in (2, 4, 8):
            q_last, v_last = s0, v0
            try:
                for q in np.linspace(s0, s, n + 1)[1:]:
                    out = prob.correct(v_last + guess(q) - guess(q_last), t_a, v_a, q, tol, 12)
                    q_last, v_last = q, out[0]
                return out
            except (ShootingError, np.linalg.LinAlgError):
                continue
        raise ShootingError(f"no orbit corrected at arclength {s:.3g} between the two points")

    ends = {0.0: a, s_b: b}  # the two points are known there
    s_prev = nodes[-1][0] if v_prev is not None and prev is not None else None
    if s_prev is not None:
        ends[s_prev] = prev

    def multipliers(s):
        if s in ends:
            return ends[s].map_multipliers
        v, x_end, Phi, _ = at(s)
        return _map_jacobian(prob.rhs(v, x_end), Phi, prob.half)

    def located(g, typ, mult=None, lo=0.0, known=None, first=None, slope=None, detected=True, xtol=_XTOL, its=24):
        if known is None:
            known = [(s_e, g(s_e)) for s_e in (lo, s_b)]  # the ends: known orbits, no correction
            if np.sign(known[0][1]) == np.sign(known[1][1]):
                return
            if s_prev is not None and s_prev < lo:  # the point before: a third value to interpolate through
                g_prev = g(s_prev)
                if math.isfinite(g_prev) and np.sign(g_prev) == np.sign(known[0][1]) and \
                        g_prev not in (known[0][1], known[1][1]):
                    known.insert(0, (s_prev, g_prev))
        try:
            s = _root(g, lo, s_b, xtol * abs(s_b - lo), known, first, slope, its)
            v, x_end, Phi, it = at(s)
        except (RuntimeError, ShootingError, np.linalg.LinAlgError):  # not located: reported as detected
            if detected:
                m = complex(mult(b)) if mult is not None else complex(math.nan)
                out.append(BifurcationPoint(type=typ, orbit=b, multiplier=m, index=0, located=False))
            return
        o = prob.orbit(v, x_end, Phi, it)
        m = complex(mult(o)) if mult is not None else complex(math.nan)
        out.append(BifurcationPoint(type=typ, orbit=o, multiplier=m, index=-1 if s < 0 else 0))

    if fold:  # t_U through zero: first guess where the secants' t_U, placed at mid-steps, interpolate to zero
        lo = nodes[-1][0] if v_prev is not None else 0.0
        slope = (t_b[-1] - t_a[-1]) / (0.5 * s_b - 0.5 * lo)
        located(lambda s: prob.tangent(prob.jacobian_at(at(s)[0]), t_a)[-1], "fold", lambda o: _critical(o, 1.0),
                lo=lo, known=[], first=0.5 * lo - t_a[-1] / slope, slope=slope)
        if out and not out[-1].located and prev is not None and \
                np.sign(_orbit_tests(prev)[0]) != np.sign(ta[0]) == np.sign(tb[0]):
            # unlocated, its multiplier through +1 (det(M - I)) in the step before: the secants saw a sharp turn late
            out[-1] = replace(out[-1], orbit=a, multiplier=_critical(a, 1.0), index=-1)
    ca, cb = _complex_counts(a), _complex_counts(b)
    flipped = set(np.flatnonzero(np.sign(ta) != np.sign(tb)))
    pa, pb = _pair_test(a.map_multipliers), _pair_test(b.map_multipliers)
    pair_crossed = np.sign(pa) != np.sign(pb) and max(abs(pa), abs(pb)) < _PAIR_NEAR
    if ca[1] != cb[1] and pair_crossed:
        flipped.add(2)  # a pair crossed while another event in the same step cancelled the bialternate product
    for k in sorted(flipped):
        if k == 0 and fold:  # a real multiplier through +1 at the fold: found above
            continue
        if k == 2 and ca == cb:  # the complex pairs stay where they were:
            continue  # two real multipliers passed through a product of 1 (a neutral saddle)
        typ = ("branch-point", "symmetry-breaking" if prob.half else "period-doubling", "neimark-sacker")[k]
        if only is not None and typ not in only:
            continue
        if k == 2 and pair_crossed:
            g_k = lambda s: _pair_test(multipliers(s))  # noqa: E731  (the pair nearest the circle)
        else:
            g_k = lambda s, k=k: float(_tests(multipliers(s))[k])  # noqa: E731
        located(g_k, typ, lambda o, k=k: _critical(o, (1.0, -1.0, None)[k]), detected=k < 2 or ca[1] != cb[1])
        if out and out[-1].type == typ and out[-1].located and not (abs(abs(out[-1].multiplier) - 1.0) <= _ON_CIRCLE and
                                                (k < 2 or abs(out[-1].multiplier.imag) > _REAL)):
            out.pop()  # a neutral saddle (two real multipliers with product 1), not a torus;
            if k < 2:  # or, for +-1, a root the corrected points did not reach (det(M -+ I) did change sign)
                out.append(BifurcationPoint(type=typ, orbit=b, multiplier=_critical(b, (1.0, -1.0)[k]), index=0,
                                            located=False))
    n_a, n_b = (int(np.count_nonzero(np.abs(o.map_multipliers) > 1.0)) for o in (a, b))
    moved = sum(_MOVES[e.type] for e in out if e.index == 0)  # multipliers the events of this step move across
    if abs(n_b - n_a) >= 2 and (cb[1] - ca[1] == n_b - n_a or abs(n_b - n_a) - moved >= 2) and \
            not any(e.type == "neimark-sacker" for e in out) and (only is None or "neimark-sacker" in only):
        # a complex pair went through the circle, but no test located it (near a grazing the multipliers move
        # as the square root of the distance, and collide on the real axis on the way, before or after the
        # pair crosses: no test but the count changes sign then): bisect the count outside the circle,
        # which changes only there (to 1e-10 of the step: steep); kept if the pair is then on the circle,
        # else reported at b
        located(lambda s: float(np.count_nonzero(np.abs(multipliers(s)) > 1.0)) - 0.5 * (n_a + n_b),
                "neimark-sacker", lambda o: _critical(o, None), xtol=_XTOL_COUNT, its=48)
        m = out[-1].multiplier if out and out[-1].type == "neimark-sacker" else None
        if m is not None and out[-1].located and not (abs(abs(m) - 1.0) <= _ON_CIRCLE and abs(m.imag) > _REAL):
            out.pop()
            m = None
        if m is None:
            out.append(BifurcationPoint(type="neimark-sacker", orbit=b, multiplier=_critical(b, None), index=0,
                                        located=False))
    if a.n_switches != b.n_switches and (only is None or "grazing" in only):

        def h(s):  # the turning point nearest to an edge, signed: > 0 where the motion crosses that edge
            m = ends[s].edge_margins if s in ends else prob.orbit(*at(s)).edge_margins
            return float(m[np.argmin(np.abs(m))]) if m.size else math.inf

        located(h, "grazing")  # (the count changed: a turning point of beta passed an edge in this step)
        if out and out[-1].type == "grazing" and out[-1].located and \
                np.abs(out[-1].orbit.edge_margins).min() > _GRAZE * prob.edge_scale:
            # the root put no turning point on an edge (the branch bends sharply there, and the corrected
            # points jump across the bend): reported at b, unlocated
            out[-1] = BifurcationPoint(type="grazing", orbit=b, multiplier=complex(math.nan), index=0, located=False)
    return out


def _critical(o, target):
    """The multiplier of the solved map closest to ``target`` (the complex one closest to the unit circle if None)."""
    mu = o.map_multipliers
    if target is None and np.any(np.abs(mu.imag) > _REAL):
        mu = mu[np.abs(mu.imag) > _REAL]
    dist = np.abs(np.abs(mu) - 1.0) if target is None else np.abs(mu - target)
    return complex(mu[np.argmin(dist)])
