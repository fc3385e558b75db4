"""Sampled-signal primitives for limit cycles: Poincare crossings, whole-cycle RMS, turning points.

Both use the cubic Hermite interpolant of a sampled state and its exact
rate (itself a state), so crossing times and cycle integrals are accurate to
O(dt^4) on smooth stretches.
"""

from __future__ import annotations

import math

import numpy as np

from aeroctl.freeplay import IB, IBD

__all__ = ["poincare_crossings", "cycle_rms", "hermite", "sampled_signals"]

_ROOT_ITER = 60  # most safeguarded-Newton steps per root (bisection alone halves the bracket 60 times)


def poincare_crossings(t, value, rate, level: float = 0.0) -> np.ndarray:
    """Times [s] of upward crossings of ``value`` through ``level`` (the Poincare section).

    Each crossing is located on the cubic Hermite interpolant of the sampled
    ``value`` and its exact derivative ``rate`` (both are states), so the
    times are accurate to O(dt^4).

    Parameters
    ----------
    t : array_like (n,)
        Increasing sample times [s].
    value, rate : array_like (n,)
        The signal [any unit] and its time derivative [unit/s].
    level : float
        Section level [unit of ``value``].
    """
    t, v, d = (np.asarray(a, dtype=float) for a in (t, value, rate))
    g = v - level
    return _hermite_roots(*_upward(t, g, d))


def _upward(t, g, d):
    """``(t_i, h_i, g_i, g'_i h_i, g_i+1, g'_i+1 h_i)`` of the intervals where ``g`` goes from < 0 to >= 0."""
    i = np.flatnonzero((g[:-1] < 0) & (g[1:] >= 0))
    h = t[i + 1] - t[i]
    return t[i], h, g[i], d[i] * h, g[i + 1], d[i + 1] * h


def _hermite_roots(t0, h, a, b, g1, d1):
    """Times [s] of the root on each interval of the cubic Hermite interpolant through ``a`` (slope ``b``
    per interval) and ``g1`` (slope ``d1``), ``a < 0 <= g1``; every interval on its own."""
    return t0 + _hermite_fraction(a, b, g1, d1) * h


def _hermite_fraction(a, b, g1, d1):
    """Root ``s`` in ``[0, 1]`` of each cubic of :func:`_hermite_roots`, as a fraction of its interval.

    Safeguarded Newton from the chord's root, all intervals at once: a step
    leaving the bracket ``p(lo) < 0 <= p(hi)`` is replaced by bisection, so
    it converges (quadratically near a simple root) to rounding.
    """
    c, e = -3 * a - 2 * b + 3 * g1 - d1, 2 * a + b - 2 * g1 + d1
    lo, hi = np.zeros(a.size), np.ones(a.size)
    s = -a / (g1 - a)  # g1 - a > 0
    for _ in range(_ROOT_ITER):
        p, dp = a + s * (b + s * (c + s * e)), b + s * (2 * c + 3 * s * e)
        below = p < 0
        lo, hi = np.where(below, s, lo), np.where(below, hi, s)
        s_new = s - np.divide(p, dp, out=np.full_like(p, np.inf), where=dp != 0)
        s_new = np.where((s_new >= lo) & (s_new <= hi), s_new, 0.5 * (lo + hi))  # also replaces NaN
        done = np.abs(s_new - s).max(initial=0.0) <= 1e-13  # of the interval: far below the O(h^4) interpolation error
        s = s_new
        if done:
            break
    return s


def hermite(t, v, d, tq):
    """Cubic Hermite interpolant of samples ``v`` with exact derivatives ``d``, evaluated at ``tq``.

    Parameters
    ----------
    t : ndarray (n,)
        Increasing sample times [s].
    v, d : ndarray (n,)
        Samples [any unit] and their time derivatives [unit/s].
    tq : float or ndarray
        Query times [s] (clamped to the first/last interval).
    """
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    h = t[i + 1] - t[i]
    s = (tq - t[i]) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * v[i] + h10 * h * d[i] + h01 * v[i + 1] + h11 * h * d[i + 1]


def cycle_rms(t, value, rate, t_a: float, t_b: float) -> tuple[float, float]:
    """RMS and mean of a sampled signal over ``[t_a, t_b]`` [s].

    Corrected trapezoidal rule (fourth order) using the signal's exact rate,
    with the end values taken from the cubic Hermite interpolant.

    Parameters
    ----------
    t : array_like (n,)
        Increasing sample times [s].
    value, rate : array_like (n,)
        The signal [any unit] and its time derivative [unit/s].
    t_a, t_b : float
        Integration window [s], inside ``[t[0], t[-1]]``.
    """
    t, v, d = (np.asarray(a, dtype=float) for a in (t, value, rate))
    if t_a == t[0] and t_b == t[-1]:  # the window is the samples' span: no end values to interpolate
        tt, vv, dd = t, v, d
    else:
        inside = (t > t_a) & (t < t_b)
        ends = np.array([t_a, t_b])
        ve = hermite(t, v, d, ends)
        de = np.gradient(np.array([hermite(t, v, d, ends - 1e-7), hermite(t, v, d, ends + 1e-7)]), axis=0)[0] / 1e-7
        tt = np.concatenate([[t_a], t[inside], [t_b]])
        vv = np.concatenate([[ve[0]], v[inside], [ve[1]]])
        dd = np.concatenate([[de[0]], d[inside], [de[1]]])
    h = np.diff(tt)
    span = t_b - t_a

    def integral(f, fp):
        return float(np.sum(h / 2 * (f[:-1] + f[1:]) + h * h / 12 * (fp[:-1] - fp[1:])))

    mean = integral(vv, dd) / span
    return math.sqrt(max(integral(vv * vv, 2 * vv * dd) / span, 0.0)), mean


def turning_points(t, beta, rate, acc, i=None):
    """``(i, sign, beta_turn)``: the turning points of sampled ``beta``, each between samples ``i`` and ``i + 1``
    (``sign`` -1 at a maximum, +1 at a minimum), its value from the cubic Hermite interpolant of ``beta`` at
    the root of the one of ``beta_dot`` (exact slopes ``beta_dot`` and ``beta_ddot``: O(dt^4)).

    Parameters
    ----------
    t : ndarray (k,)
        Increasing sample times [s].
    beta, rate, acc : ndarray (k,)
        ``beta`` [rad], ``beta_dot`` [rad/s] and ``beta_ddot`` [rad/s^2] there.
    i : ndarray of int, optional
        Only these intervals (each holding a sign change of ``beta_dot``); default all, maxima first.
    """
    if i is None:
        down, up = ((rate[:-1] > 0) & (rate[1:] <= 0)), ((rate[:-1] < 0) & (rate[1:] >= 0))
        i = np.concatenate([np.flatnonzero(down), np.flatnonzero(up)])  # maxima of beta, then minima
    sgn = np.where(rate[i] > 0, -1.0, 1.0)  # beta_dot (times sgn) rises through zero in each interval
    h = t[i + 1] - t[i]
    s = _hermite_fraction(sgn * rate[i], sgn * acc[i] * h, sgn * rate[i + 1], sgn * acc[i + 1] * h)
    b_turn = ((2 * s - 3) * s * s + 1) * beta[i] + ((s - 2) * s + 1) * s * h * rate[i] + \
        (3 - 2 * s) * s * s * beta[i + 1] + (s - 1) * s * s * h * rate[i + 1]  # cubic Hermite of beta there
    return i, sgn, b_turn


_DOF = {"h": (0, 3), "alpha": (1, 4), "beta": (IB, IBD)}  # (value, rate) rows of each degree of freedom


def sampled_signals(t, X, acc, hinge, period_s: float):
    """RMS, mean, edge margins and edge crossings of one sampled period
    (:func:`aeroctl.lco.shooting.orbit_signals`, which samples the exact plant).

    Parameters
    ----------
    t : ndarray (k,)
        Sample times from 0 to the period [s].
    X : ndarray (n, k)
        States there [SI].
    acc : ndarray (k,)
        ``beta_ddot`` there [rad/s^2].
    hinge : FreeplayHinge
        The gap [rad].
    period_s : float
        The period [s].
    """
    t_b = min(period_s, float(t[-1]))
    if abs(t_b - t[-1]) <= 1e-12 * period_s:  # the samples span the period (to rounding): no end values
        t_b = float(t[-1])
    rms, mean = {}, {}
    if t_b == t[-1]:  # the samples span the period: the corrected trapezoidal rule of cycle_rms, all at once
        rows, rates = [i for i, _ in _DOF.values()], [j for _, j in _DOF.values()]
        v, d, h = X[rows], X[rates], np.diff(t)
        span = t_b - float(t[0])

        def integral(f, fp):
            return (h / 2 * (f[:, :-1] + f[:, 1:]) + h * h / 12 * (fp[:, :-1] - fp[:, 1:])).sum(axis=1) / span

        m, sq = integral(v, d), integral(v * v, 2 * v * d)
        for k, name in enumerate(_DOF):
            rms[name], mean[name] = math.sqrt(max(float(sq[k]), 0.0)), float(m[k])
    else:
        for name, (i, j) in _DOF.items():
            rms[name], mean[name] = cycle_rms(t, X[i], X[j], 0.0, t_b)
    i, sgn, b_turn = turning_points(t, X[IB], X[IBD], acc)
    lo, hi = hinge.delta_lo, hinge.delta_hi
    margins = -sgn * (b_turn - np.where(np.abs(b_turn - hi) <= np.abs(b_turn - lo), hi, lo))  # to the nearer edge
    # beta is monotone between consecutive turning points (round the cycle): it crosses each edge that lies
    # strictly between their values. Counted so, a short excursion past an edge between two samples counts
    # (as its margin says), and x0 on an edge (the section) counts once.
    b_cycle = b_turn[np.argsort(i, kind="stable")]
    low, high = np.minimum(b_cycle, np.roll(b_cycle, -1)), np.maximum(b_cycle, np.roll(b_cycle, -1))
    n_switches = int(np.count_nonzero((low < lo) & (lo < high)) + np.count_nonzero((low < hi) & (hi < high)))
    return rms, mean, margins, n_switches
