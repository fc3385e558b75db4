"""Speed intervals where a criterion holds: a sweep on a grid, each edge refined by Brent's method.

The one loop behind :func:`aeroctl.feedback.stable_ranges` (continuous
loop, spectral abscissa below zero) and :func:`aeroctl.clearance.stable_ranges`
(sampled loop, every damping ratio at or above a floor).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize

from aeroctl._validate import check_positive

__all__ = ["sweep_limits", "speed_ranges", "MAX_STEPS"]

#: Most grid steps of a speed sweep (each a closed-loop eigenvalue problem).
MAX_STEPS = 100_000


def sweep_limits(U_min, U_max, dU) -> tuple:
    """Checked sweep limits and step [m/s]: each finite and > 0, ``U_max > U_min``, at most
    :data:`MAX_STEPS` steps.

    Parameters
    ----------
    U_min, U_max, dU : float
        Sweep limits and step [m/s].

    Returns
    -------
    tuple of float
        ``(U_min, U_max, dU)`` [m/s].
    """
    U_min, U_max, dU = (check_positive(n, v) for n, v in (("U_min", U_min), ("U_max", U_max), ("dU", dU)))
    if U_max <= U_min:
        raise ValueError(f"U_max={U_max} must exceed U_min={U_min}")
    if not (U_max - U_min) / dU <= MAX_STEPS:
        raise ValueError(f"the sweep from U_min={U_min:g} to U_max={U_max:g} m/s in steps of dU={dU:g} m/s needs "
                         f"{(U_max - U_min) / dU:.3g} steps; at most {MAX_STEPS:.0e}: a larger dU or a smaller U_max")
    return U_min, U_max, dU


def speed_ranges(fun, holds, U_min, U_max, dU, xtol: float) -> list:
    """Intervals [m/s] where ``holds(fun(U))`` is true, from a sweep in steps of about ``dU``.

    ``fun`` is evaluated on ``ceil((U_max - U_min) / dU) + 1`` equally spaced
    speeds; where ``holds`` changes between neighbours, the edge is the root
    of ``fun`` there, found by :func:`scipy.optimize.brentq` to ``xtol``.
    ``fun`` must therefore change sign where ``holds`` changes (``holds`` is
    ``v < 0`` or ``v >= 0``, say). Windows narrower than ``dU`` can be missed.

    Parameters
    ----------
    fun : callable
        ``fun(U) -> float`` at an airspeed ``U`` [m/s].
    holds : callable
        ``holds(value) -> bool``: whether the criterion holds for a value of ``fun``.
    U_min, U_max, dU : float
        Sweep limits and step [m/s] (checked by :func:`sweep_limits`).
    xtol : float
        Absolute tolerance of each refined edge [m/s].

    Returns
    -------
    list of (float, float)
        Intervals ``(lo, hi)``, increasing; ``lo = U_min`` if the criterion
        holds there, ``hi = U_max`` if it still holds there.
    """
    U_min, U_max, dU = sweep_limits(U_min, U_max, dU)
    U = np.linspace(U_min, U_max, int(math.ceil((U_max - U_min) / dU)) + 1)
    ok = [bool(holds(fun(float(u)))) for u in U]
    ranges, lo = [], (U_min if ok[0] else None)
    for i in range(1, len(U)):
        if ok[i] != ok[i - 1]:
            edge = float(scipy.optimize.brentq(fun, U[i - 1], U[i], xtol=xtol))
            if ok[i]:
                lo = edge
            else:
                ranges.append((float(lo), edge))
                lo = None
    if lo is not None:
        ranges.append((float(lo), float(U_max)))
    return ranges
