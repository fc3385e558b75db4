"""Peters' finite-state inflow model for a thin airfoil.

Reference: D. A. Peters, S. Karunamoorthy, W.-M. Cao, "Finite state induced
flow models, Part I: two-dimensional thin airfoil", J. Aircraft 32(2), 1995;
D. H. Hodges, G. A. Pierce, *Introduction to Structural Dynamics and
Aeroelasticity*, 2nd ed., sec. 5.5.

The ``N`` inflow states ``lambda_n`` [m/s] obey (paper Eq. 5)::

    A lambda' + (U/b) lambda = c_N dQ/dt,     lambda_0 = (1/2) b_N . lambda  (Eq. 4)

where ``Q`` is the 3/4-chord weighted normal-wash of the airfoil (the
quasi-steady circulation over ``2 pi b``) and ``lambda_0`` the wake-induced
inflow that enters the loads.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np

from aeroctl._validate import check_int


@dataclass(frozen=True)
class PetersInflow:
    """The constant matrices of Peters' inflow model with ``N`` states.

    Attributes
    ----------
    N : int
        Number of inflow states.
    A : ndarray (N, N)
        ``A = D + d b^T + c d^T + (1/2) c b^T`` [-].
    b_coef : ndarray (N,)
        Augmented closed-form weights ``b_n`` (``lambda_0 = b . lambda / 2``).
    c_coef : ndarray (N,)
        ``c_n = 2/n`` (the paper's ``{c_2}``).
    """

    N: int
    A: np.ndarray
    b_coef: np.ndarray
    c_coef: np.ndarray


def peters_inflow(N: int) -> PetersInflow:
    """Build Peters' inflow matrices for ``N >= 1`` states (paper Eqs. 4-5).

    ``b_n = (-1)^(n-1) (N+n-1)! / ((N-n-1)! (n!)^2)`` for ``n < N`` and
    ``b_N = (-1)^(N+1)`` (the "augmented closed form"); ``c_n = 2/n``;
    ``d_n = 1/2`` for ``n = 1``, else 0; ``D_{n,n-1} = 1/(2n)``,
    ``D_{n,n+1} = -1/(2n)``. Exact integer arithmetic is used for ``b_n``
    (they reach ~1e5 at N = 10).
    """
    N = check_int("N", N, 1, 40)
    n = np.arange(1, N + 1)
    b = np.array([
        (-1) ** (j - 1) * factorial(N + j - 1) / (factorial(N - j - 1) * factorial(j) ** 2)
        if j < N else (-1) ** (N + 1)
        for j in n
    ], dtype=float)
    c = 2.0 / n
    d = np.zeros(N)
    d[0] = 0.5
    D = np.zeros((N, N))
    for i in range(N):  # row n = i + 1
        if i >= 1:
            D[i, i - 1] = 1 / (2 * (i + 1))
        if i + 1 < N:
            D[i, i + 1] = -1 / (2 * (i + 1))
    A = D + np.outer(d, b) + np.outer(c, d) + 0.5 * np.outer(c, b)
    return PetersInflow(N=N, A=A, b_coef=b, c_coef=c)


def finite_state_C(k, N: int):
    """Lift-deficiency function of the N-state inflow model at reduced frequency k.

    For harmonic ``Q exp(i omega t)``, Eq. (5) gives ``lambda_0 = (1 - C_N(k)) Q``
    with ``C_N(k) = 1 - (1/2) b^T (i k A + I)^(-1) c i k`` and ``k = omega b/U`` [-].
    Compare with :func:`aeroctl.aero.theodorsen.theodorsen_C`.
    """
    inflow = peters_inflow(N)
    k = np.atleast_1d(np.asarray(k, dtype=float))
    if np.any(~np.isfinite(k)) or np.any(k < 0):
        raise ValueError("reduced frequency k must be finite and >= 0")
    eye = np.eye(inflow.N)
    out = np.array([
        1 - 0.5 * inflow.b_coef @ np.linalg.solve(1j * kk * inflow.A + eye, inflow.c_coef * 1j * kk)
        for kk in k
    ])
    return out
