"""Modal forms of the affine region flows ``x' = A x + g`` of the segment flow (:mod:`aeroctl.lco.segments`).

``expm(A tau) = V diag(exp(lam tau)) V^-1`` where ``A`` has well-conditioned
eigenvectors: a switching time is then a root of a short sum of
exponentials, a flight one product per segment, and the airspeed
derivative of a flight closed-form divided differences of exponentials.
"""

from __future__ import annotations

import numpy as np

__all__ = ["modal_form", "affine_form", "divided"]


def modal_form(A, d, cond_max: float):
    """``(lam, V, V^-1)`` of ``A = V diag(lam) V^-1``, or None where not well conditioned (then ``expm``).

    ``expm(A tau) = V diag(exp(lam tau)) V^-1``: a switching time is a root of
    a short sum of exponentials, and samples are one product. The
    eigenvectors are those of the balanced ``D^-1 A D`` (``D = diag(d)``),
    accepted when their 1-norm condition number is at most ``cond_max``
    (true of the ROMs: 5-40). LAPACK's eigenpairs have residuals at rounding
    (backward stability), so with a bounded condition number the modal form
    reproduces ``expm`` to a few hundred roundings.
    """
    lam, Vb = np.linalg.eig(A * (1.0 / d)[:, None] * d[None, :])  # columns of unit 2-norm
    try:
        Vbi = np.linalg.inv(Vb)
    except np.linalg.LinAlgError:
        return None
    cond = np.abs(Vb).sum(axis=0).max() * np.abs(Vbi).sum(axis=0).max()
    if not cond <= cond_max:  # also refuses NaN
        return None
    return lam, Vb * d[:, None], Vbi / d[None, :]


def affine_form(form, g):
    """``(lam, V, V^-1, x_eq)`` of the affine flow ``x' = A x + g``: ``x(t) = x_eq + V e^{lam t} V^-1 (x - x_eq)``
    with the equilibrium ``A x_eq = -g``; None where ``A`` has no modal form, or is singular with ``g != 0``."""
    if form is None:
        return None
    lam, V, Vi = form
    x_eq = np.zeros(len(lam))
    if np.any(g):
        if np.abs(lam).min() < 1e-12 * np.abs(lam).max():
            return None
        x_eq = -(V @ ((Vi @ g) / lam)).real
    return lam, V, Vi, x_eq


def divided(a, b, ea, eb, tau):
    """``(e^{a tau} - e^{b tau}) / (a - b)`` from ``ea = e^{a tau}``, ``eb = e^{b tau}`` (broadcast);
    ``tau e^{b tau} (1 + z/2 + z^2/6 + z^3/24)``, ``z = (a - b) tau``, where ``|z| < 1e-3``."""
    z = (a - b) * tau
    near = np.abs(z) < 1e-3
    den = np.where(near, 1.0, a - b)
    series = tau * eb * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))
    return np.where(near, series, (ea - eb) / den)
