"""Theodorsen's exact theory: lift-deficiency function and flap functions T1..T14.

Reference: T. Theodorsen, "General theory of aerodynamic instability and the
mechanism of flutter", NACA Report 496, 1935. ``c`` is the hinge position and
``a`` the elastic axis, both from mid-chord in semichords.
"""

from __future__ import annotations

import numpy as np
import scipy.special

_K_ASYMPTOTIC = 1e5  # above it, C(k) = 1/2 + 1/(16 k^2) - i/(8 k) + O(k^-3) (to rounding; the Hankel form fails)


def theodorsen_C(k):
    """Theodorsen's lift-deficiency function ``C(k) = H1(k) / (H1(k) + i H0(k))``.

    ``H_nu = H_nu^(2)`` are Hankel functions of the second kind (scipy), for
    harmonic motion ``exp(i omega t)`` at reduced frequency ``k = omega b / U``
    [-], ``k > 0``; above ``k = 1e5`` its large-``k`` expansion
    ``1/2 + 1/(16 k^2) - i/(8 k)`` (exact to rounding there). Returns a complex
    array shaped like ``k``.
    """
    k = np.asarray(k, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k <= 0):
        raise ValueError("reduced frequency k must be finite and > 0")
    small = np.minimum(k, _K_ASYMPTOTIC)  # (the Hankel functions are not evaluated beyond it)
    h0 = scipy.special.hankel2e(0, small)  # H^(2) times exp(i k): the common factor cancels in the ratio,
    h1 = scipy.special.hankel2e(1, small)  # and the scaled functions do not overflow at large k
    return np.where(k < _K_ASYMPTOTIC, h1 / (h1 + 1j * h0), 0.5 + (0.25 / k) ** 2 - 1j / (8.0 * k))


def flap_functions(c: float, a: float) -> dict[int, float]:
    """Theodorsen's flap coefficients ``T1``-``T14`` for hinge ``c`` and axis ``a`` [-].

    Returns a dict ``{1: T1, ..., 14: T14}`` (NACA Report 496, Table of
    coefficients). ``T9``, ``T13`` and ``T14`` depend on ``a``.
    """
    if not -1.0 < c < 1.0:
        raise ValueError(f"hinge c={c} must lie inside the chord, -1 < c < 1")
    s = np.sqrt(1 - c * c)
    ac = np.arccos(c)
    T = {}
    T[1] = -s * (2 + c * c) / 3 + c * ac
    T[2] = c * (1 - c * c) - s * (1 + c * c) * ac + c * ac**2
    T[3] = -(1 / 8 + c * c) * ac**2 + c * s * ac * (7 + 2 * c * c) / 4 - (1 - c * c) * (5 * c * c + 4) / 8
    T[4] = -ac + c * s
    T[5] = -(1 - c * c) - ac**2 + 2 * c * s * ac
    T[6] = T[2]
    T[7] = -(1 / 8 + c * c) * ac + c * s * (7 + 2 * c * c) / 8
    T[8] = -s * (2 * c * c + 1) / 3 + c * ac
    T[9] = ((1 - c * c) ** 1.5 / 3 + a * T[4]) / 2
    T[10] = s + ac
    T[11] = ac * (1 - 2 * c) + s * (2 - c)
    T[12] = s * (2 + c) - ac * (2 * c + 1)
    T[13] = (-T[7] - (c - a) * T[1]) / 2
    T[14] = 1 / 16 + a * c / 2
    return T
