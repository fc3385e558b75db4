"""Generalized aerodynamic loads of the deformable thin airfoil (paper Eq. 3).

Derivation (details in ``designs/model.md``). Chordwise coordinate
``x = x*/b = cos(theta)`` in [-1, 1]; downward displacement of the mean line
``z(x, t) = sum_k h_k T_k(x)`` with Chebyshev polynomials ``T_k`` and
``h = [T] y`` for ``y = (h, alpha, beta)``; normal-wash
``w = dz/dt + (U/b) dz/dx = sum_k w_k T_k``. With the Kutta condition the
bound vorticity of the quasi-steady problem is
``gamma_K = 2 [w_0 g_0 + sum_{k>=1} w_k sin(k theta)]``,
``g_0 = sqrt((1-x)/(1+x))``; the zero-circulation (non-circulatory) vorticity
is ``gamma_nc = gamma_K - 2 Q / sin(theta)`` with ``Q = w_0 + w_1/2``.
The pressure jump (lift positive) is split so that the quasi-steady
circulatory and the apparent-mass parts are each exact::

    dp = rho U gamma_K + rho b d/dt Gamma_nc(x) - 2 rho U lambda_0 g_0,
    Gamma_nc(x) = int_{-1}^{x} gamma_nc dx'

and the generalized forces follow from virtual work,
``F_y = -b [T]^T int dp T_k dx``. In the rigid columns this reproduces
Theodorsen's theory exactly; the flap column converges to Theodorsen's
T-functions as the expansion index ``n`` grows.

Every load model is returned as :class:`AeroLoads`, the common contract::

    F_aero = -M y'' - U C1 y' - U^2 K2 y + U f1 (lambda_0 - w_g)
    Q      = qv . y' + U qd . y + w_g

with ``w_g`` an upward uniform gust [m/s]. ``Q`` drives the inflow (Eq. 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aeroctl._validate import check_choice, check_finite, check_int, check_positive, check_range
from aeroctl.aero.theodorsen import flap_functions

__all__ = ["AeroLoads", "chebyshev_map", "deformable_loads", "theodorsen_loads", "aero_loads"]


@dataclass(frozen=True)
class AeroLoads:
    """Aerodynamic loads on ``y = (h, alpha, beta)`` per unit span.

    Attributes
    ----------
    M : ndarray (3, 3)
        Apparent mass [kg/m, kg m/m, kg m^2/m].
    C1 : ndarray (3, 3)
        Damping per unit airspeed; ``C_a = U C1``.
    K2 : ndarray (3, 3)
        Stiffness per unit airspeed squared; ``K_a = U^2 K2``.
    f1 : ndarray (3,)
        Load per unit ``U * lambda_0`` (``B_n`` of the paper, over U).
    qv, qd : ndarray (3,)
        3/4-chord weighted normal-wash ``Q = qv . y' + U qd . y`` [m/s].
    method : str
        ``"chebyshev"`` (the paper's truncated series) or ``"exact"``
        (Theodorsen's closed forms for the flap).
    n : int or None
        Expansion index for ``"chebyshev"``.
    """

    M: np.ndarray
    C1: np.ndarray
    K2: np.ndarray
    f1: np.ndarray
    qv: np.ndarray
    qd: np.ndarray
    method: str
    n: int | None = None

    def restricted(self, n_dof: int) -> "AeroLoads":
        """The loads on the first ``n_dof`` coordinates only (``n_dof = 2``: flap locked at ``beta = 0``).

        Parameters
        ----------
        n_dof : int
            Number of structural coordinates kept, 2 or 3 [-].
        """
        n_dof = check_int("n_dof", n_dof, 2, 3)
        k = slice(0, n_dof)
        return AeroLoads(M=self.M[k, k], C1=self.C1[k, k], K2=self.K2[k, k], f1=self.f1[k],
                         qv=self.qv[k], qd=self.qd[k], method=self.method, n=self.n)


def _flap_chebyshev_coefficients(c: float, n: int) -> np.ndarray:
    """Chebyshev coefficients of the kinked flap shape ``(x - c) H(x - c)`` [-]."""
    tc = np.arccos(c)

    def J(k):  # int_0^tc cos(k theta) d theta
        return tc if k == 0 else np.sin(k * tc) / k

    f = np.empty(n)
    for k in range(n):
        integral = 0.5 * (J(k + 1) + J(abs(k - 1))) - c * J(k)
        f[k] = (1.0 if k == 0 else 2.0) / np.pi * integral
    return f


def chebyshev_map(b: float, a: float, c: float, n: int) -> np.ndarray:
    """The map ``[T]`` (n x 3): Chebyshev coefficients ``h_k`` [m] of ``z(x)`` per unit ``y``.

    ``z(x) = h + b (x - a) alpha + b (x - c) beta H(x - c)`` (paper Eq. 3).

    Parameters
    ----------
    b : float
        Semichord [m].
    a, c : float
        Elastic axis and hinge from mid-chord [semichords].
    n : int
        Number of Chebyshev terms [-].
    """
    n = check_int("n", n, 1)
    b = check_positive("b", b)
    a, c = _axis_and_hinge(a, c)
    T = np.zeros((n, 3))
    T[0, 0] = 1.0
    T[0, 1] = -a * b
    if n > 1:
        T[1, 1] = b
    T[:, 2] = b * _flap_chebyshev_coefficients(c, n)
    return T


def _axis_and_hinge(a, c):
    """``(a, c)`` checked: a finite elastic axis, a hinge inside the chord (semichords from mid-chord)."""
    return check_finite("a", a), check_range("c", c, -1.0, 1.0, "the hinge must lie inside the chord")


def _derivative_matrix(n: int) -> np.ndarray:
    """Chebyshev differentiation: coefficients of ``d/dx sum h_k T_k``."""
    D = np.zeros((n, n))
    for j in range(n):
        for k in range(j + 1, n, 2):
            D[j, k] = (1.0 if j == 0 else 2.0) * k
    return D


def _vorticity_moments(n_out: int, n_in: int, kutta: bool) -> np.ndarray:
    """``G[j, k] = int gamma[T_k] T_j dx`` for ``gamma_K`` (kutta) or ``gamma_nc``."""
    G = np.zeros((n_out, n_in))

    def put(j, k, v):
        if k < n_in:
            G[j, k] += v

    for j in range(n_out):
        if j == 0:
            if kutta:  # total circulation 2 pi Q
                put(0, 0, 2 * np.pi)
                put(0, 1, np.pi)
        elif j == 1:
            put(1, 0, -np.pi)
            put(1, 2, np.pi / 2)
        else:
            put(j, j + 1, np.pi / 2)
            put(j, j - 1, -np.pi / 2)
    return G


def _antiderivative_matrix(n: int) -> np.ndarray:
    """``P[j, m]``: coefficients of an antiderivative of ``T_j`` (n x (n+1))."""
    P = np.zeros((n, n + 1))
    P[0, 1] = 1.0
    if n > 1:
        P[1, 2] = 0.25
    for j in range(2, n):
        P[j, j + 1] = 1 / (2 * (j + 1))
        P[j, j - 1] = -1 / (2 * (j - 1))
    return P


def deformable_loads(b: float, a: float, c: float, n: int = 10, rho: float = 1.225) -> AeroLoads:
    """Loads of the deformable airfoil with an ``n``-term Chebyshev expansion (Eq. 3).

    Returns the paper's ``[K_a]/U^2, [C_a]/U, [M_a]`` and ``{p}/U`` as
    :class:`AeroLoads` (see the module docstring for the derivation).

    Parameters
    ----------
    b : float
        Semichord [m].
    a, c : float
        Elastic axis and hinge from mid-chord [semichords].
    n : int
        Expansion index (number of Chebyshev terms), ``n >= 2`` [-].
    rho : float
        Air density [kg/m^3].
    """
    n = check_int("n", n, 2, 400)
    b = check_positive("b", b)
    rho = check_positive("rho", rho)
    T = chebyshev_map(b, a, c, n)
    D = _derivative_matrix(n)
    G_K = _vorticity_moments(n, n, kutta=True)
    PI = _antiderivative_matrix(n) @ _vorticity_moments(n + 1, n, kutta=False)
    # L_j = int dp T_j dx = rho U G_K w - rho b d/dt (PI w) - 2 rho U lambda_0 c1_j
    M = -rho * b**2 * T.T @ PI @ T
    C1 = rho * b * T.T @ (G_K - PI @ D) @ T
    K2 = rho * T.T @ G_K @ D @ T
    c1 = np.zeros(n)
    c1[0], c1[1] = np.pi, -np.pi / 2
    f1 = 2 * rho * b * T.T @ c1
    s_Q = np.zeros(n)  # Q = w_0 + w_1/2
    s_Q[0], s_Q[1] = 1.0, 0.5
    qv = s_Q @ T
    qd = (s_Q @ D @ T) / b
    return AeroLoads(M=M, C1=C1, K2=K2, f1=f1, qv=qv, qd=qd, method="chebyshev", n=n)


def theodorsen_loads(b: float, a: float, c: float, rho: float = 1.225) -> AeroLoads:
    """Loads with Theodorsen's closed-form flap terms (the ``n -> infinity`` limit).

    Non-circulatory terms and ``Q`` from NACA Report 496 (T1..T14), written in
    the :class:`AeroLoads` contract; the circulatory part is the flat-plate
    loading ``-U f1 (Q - lambda_0)`` with ``f1 = rho b (2 pi, -2 pi b (a + 1/2), b T12)``.

    Parameters
    ----------
    b : float
        Semichord [m].
    a, c : float
        Elastic axis and hinge from mid-chord [semichords].
    rho : float
        Air density [kg/m^3].
    """
    b = check_positive("b", b)
    rho = check_positive("rho", rho)
    a, c = _axis_and_hinge(a, c)
    T = flap_functions(c, a)
    p = np.pi
    k0 = p * rho * b**2
    M = k0 * np.array([
        [1.0, -b * a, -b * T[1] / p],
        [-b * a, b**2 * (1 / 8 + a * a), -b**2 * (T[7] + (c - a) * T[1]) / p],
        [-b * T[1] / p, 2 * b**2 * T[13] / p, -b**2 * T[3] / p**2],
    ])
    C_nc = k0 * np.array([
        [0.0, 1.0, -T[4] / p],
        [0.0, b * (0.5 - a), -b * (-T[1] + T[8] + (c - a) * T[4] - T[11] / 2) / p],
        [0.0, -b * (2 * T[9] + T[1] - (a - 0.5) * T[4]) / p, -b * T[4] * T[11] / (2 * p**2)],
    ])
    K_nc = k0 * np.array([
        [0.0, 0.0, 0.0],
        [0.0, 0.0, (T[4] + T[10]) / p],
        [0.0, 0.0, (T[5] - T[4] * T[10]) / p**2],
    ])
    f1 = rho * b * np.array([2 * p, -2 * p * b * (a + 0.5), b * T[12]])
    qv = np.array([1.0, b * (0.5 - a), b * T[11] / (2 * p)])
    qd = np.array([0.0, 1.0, T[10] / p])
    return AeroLoads(M=M, C1=C_nc + np.outer(f1, qv), K2=K_nc + np.outer(f1, qd),
                     f1=f1, qv=qv, qd=qd, method="exact", n=None)


def aero_loads(b, a, c, flap_loads: str = "chebyshev", n: int = 10, rho: float = 1.225) -> AeroLoads:
    """Dispatch to :func:`deformable_loads` (``"chebyshev"``) or :func:`theodorsen_loads` (``"exact"``).

    Parameters
    ----------
    b : float
        Semichord [m].
    a, c : float
        Elastic axis and hinge from mid-chord [semichords].
    flap_loads : {"chebyshev", "exact"}
        The paper's truncated series or Theodorsen's closed forms.
    n : int
        Expansion index of the series [-] (not used by "exact").
    rho : float
        Air density [kg/m^3].
    """
    check_choice("flap_loads", flap_loads, ("chebyshev", "exact"))
    if flap_loads == "chebyshev":
        return deformable_loads(b, a, c, n=n, rho=rho)
    return theodorsen_loads(b, a, c, rho=rho)
