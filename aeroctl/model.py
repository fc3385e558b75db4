"""Assembled aeroelastic models: full Peters (Eq. 6), eigenmode ROM (Eq. 15),
and ROM with the quasi-static correction (Eqs. 16-21, re-derived).

All three share one structure. The aerodynamic states ``z`` obey::

    E z' + (U/b) z = g dQ/dt,        lambda_0 = h . z  (+ static correction)

* full Peters:   ``z = lambda``, ``E = A``, ``g = c``, ``h = b/2``;
* ROM of order M: ``lambda = R_M q``, ``E = diag(sigma_M)``, ``g = L_M^T c``,
  ``h = R_M^T b / 2`` (the corrected, first-order Eq. 14);
* ROM + static correction: ``lambda = R_M p + (b/U) P c dQ/dt`` with the
  projector on the discarded modes ``P = I - R_M L_M^T``; the extra inflow
  ``lambda_0 = h . p + (b/U) e dQ/dt``, ``e = (1/2) b^T P c``, is a
  constant apparent-mass and a U-proportional damping on the structure, so
  the model stays an explicit ODE in ``(y, y', p)`` (no singular descriptor
  matrix). For ``M = N``, ``P = 0`` and all three coincide.

Complex-conjugate aerodynamic modes are kept as a real 2x2 block. The state
matrices are polynomials in the airspeed, ``A(U) = A0 + U A1 + U^2 A2``,
built once, so speed sweeps cost one small eigenproblem per speed.

States: ``(h, alpha, beta, h_dot, alpha_dot, beta_dot, z_1..z_K)``.
Inputs: ``hinge_moment`` [N m/m] on the flap (positive drives beta positive)
and ``gust`` [m/s], a uniform upward gust entering the normal-wash like a
plunge velocity (its non-circulatory term is neglected; the aerodynamic
states are shifted by ``E^-1 g w_g`` so the system stays proper).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from aeroctl._validate import check_choice, check_finite, check_int, check_positive
from aeroctl.aero.eigenmodes import aero_eigenmodes
from aeroctl.aero.loads import AeroLoads, aero_loads
from aeroctl.aero.peters import peters_inflow
from aeroctl.section import TypicalSection

__all__ = ["AeroelasticModel", "MODEL_KINDS"]

MODEL_KINDS = ("peters", "rom", "rom-sc")
STRUCTURAL_STATES = ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot")
INPUTS = ("hinge_moment", "gust")


def _real_modal_basis(p: np.ndarray) -> np.ndarray:
    """``V`` with ``z_complex = V zeta_real`` for modes listed with conjugates adjacent."""
    K = len(p)
    V = np.zeros((K, K), dtype=complex)
    i = 0
    while i < K:
        if abs(p[i].imag) > 1e-12 * abs(p[i]):
            V[i, i], V[i, i + 1] = 1.0, 1j
            V[i + 1, i], V[i + 1, i + 1] = 1.0, -1j
            i += 2
        else:
            V[i, i] = 1.0
            i += 1
    return V


def _real(x: np.ndarray, what: str) -> np.ndarray:
    if np.max(np.abs(x.imag), initial=0.0) > 1e-8 * max(1.0, np.max(np.abs(x), initial=0.0)):
        raise RuntimeError(f"internal error: {what} did not become real")
    return np.ascontiguousarray(x.real)


@dataclass(frozen=True)
class AeroelasticModel:
    """Typical section + Peters aerodynamics at any airspeed.

    Parameters
    ----------
    section : TypicalSection
        Structure and geometry (default: the paper's wing).
    kind : {"peters", "rom", "rom-sc"}
        Full Peters model (Eq. 6), eigenmode ROM (Eq. 15), or ROM with the
        quasi-static correction (Eqs. 16-21).
    N : int
        Number of Peters inflow states, ``1 <= N <= 40``.
    M : int or None
        ROM order (number of retained aerodynamic eigenmodes); must not split
        a complex-conjugate pair (see :attr:`valid_M`). Ignored for "peters".
        ``M = 0`` is allowed for "rom-sc" (purely quasi-static inflow).
    n : int
        Chebyshev expansion index of the deformable airfoil (paper: 10).
    flap_loads : {"chebyshev", "exact"}
        The paper's truncated series (default, reproduces the paper) or
        Theodorsen's closed forms (the ``n -> infinity`` limit).
    rho : float
        Air density [kg/m^3].
    flap_stiffness : float
        Factor ``nu`` on ``K_beta`` (1 linear hinge, 0 freeplay gap).
    """

    section: TypicalSection = field(default_factory=TypicalSection)
    kind: str = "peters"
    N: int = 10
    M: int | None = None
    n: int = 10
    flap_loads: str = "chebyshev"
    rho: float = 1.225
    flap_stiffness: float = 1.0

    def __post_init__(self):
        if not isinstance(self.section, TypicalSection):
            raise TypeError(f"section must be a TypicalSection, got {type(self.section).__name__}")
        check_choice("kind", self.kind, MODEL_KINDS)
        check_int("N", self.N, 1, 40)
        check_int("n", self.n, 2, 400)
        check_positive("rho", self.rho)
        nu = check_finite("flap_stiffness", self.flap_stiffness)
        if nu < 0:
            raise ValueError(f"flap_stiffness must be >= 0, got {nu}")
        modes = aero_eigenmodes(peters_inflow(self.N))
        if self.kind != "peters":
            if self.M is None:
                raise ValueError(f"kind={self.kind!r} needs the ROM order M; valid M: {_valid(self.kind, modes)}")
            M = check_int("M", self.M, 0, self.N)
            if M > self.N:
                raise ValueError(f"M={M} exceeds N={self.N}")
            if M not in _valid(self.kind, modes):
                raise ValueError(f"M={M} would split a complex-conjugate pair of aerodynamic modes "
                                 f"or is not allowed for {self.kind!r}; valid M for N={self.N}: "
                                 f"{_valid(self.kind, modes)}")
        object.__setattr__(self, "_modes", modes)
        object.__setattr__(self, "_poly", self._build())

    # -- public description ------------------------------------------------
    @property
    def valid_M(self) -> tuple[int, ...]:
        """ROM orders allowed for this ``kind`` and ``N``."""
        return _valid(self.kind if self.kind != "peters" else "rom", self._modes)

    @property
    def loads(self) -> AeroLoads:
        """The aerodynamic load matrices (see :mod:`aeroctl.aero.loads`)."""
        s = self.section
        return aero_loads(s.b, s.a, s.c, self.flap_loads, self.n, self.rho)

    @property
    def n_aero_states(self) -> int:
        """Number of aerodynamic states ``K`` (N for Peters, M for the ROMs)."""
        return self.N if self.kind == "peters" else int(self.M)

    @property
    def state_names(self) -> list[str]:
        """Names of the states, structural first."""
        prefix = {"peters": "lambda", "rom": "q", "rom-sc": "p"}[self.kind]
        return list(STRUCTURAL_STATES) + [f"{prefix}_{i + 1}" for i in range(self.n_aero_states)]

    @property
    def input_names(self) -> list[str]:
        """``["hinge_moment", "gust"]``."""
        return list(INPUTS)

    def with_(self, **changes) -> "AeroelasticModel":
        """A copy with some settings changed (e.g. ``flap_stiffness=0``)."""
        return dataclasses.replace(self, **changes)

    # -- matrices ----------------------------------------------------------
    def state_matrices(self, U: float) -> tuple[np.ndarray, np.ndarray]:
        """State matrix ``A`` and input matrix ``B`` (columns hinge_moment, gust) at ``U`` [m/s].

        ``x' = A x + B u`` with ``A = A0 + U A1 + U^2 A2`` (Eqs. 6, 15, 20).
        """
        U = check_positive("U", U)
        A0, A1, A2, B0, B1 = self._poly
        return A0 + U * A1 + U * U * A2, B0 + U * B1

    def eigenvalues(self, U) -> np.ndarray:
        """Eigenvalues of ``A(U)`` [1/s]; for an array of speeds, one row per speed."""
        U_arr = np.atleast_1d(np.asarray(U, dtype=float))
        if U_arr.ndim != 1 or np.any(~np.isfinite(U_arr)) or np.any(U_arr <= 0):
            raise ValueError("airspeeds U must be finite and > 0")
        A0, A1, A2, _, _ = self._poly
        out = np.array([np.linalg.eigvals(A0 + u * A1 + u * u * A2) for u in U_arr])
        return out[0] if np.ndim(U) == 0 else out

    def _aero_subsystem(self):
        """``(E, g, h, e)`` of the aerodynamic states (real), see module docstring."""
        inflow = peters_inflow(self.N)
        if self.kind == "peters":
            return inflow.A, inflow.c_coef, 0.5 * inflow.b_coef, 0.0
        m = self._modes
        M = int(self.M)
        R, L = m.R[:, :M], m.L[:, :M]
        V = _real_modal_basis(m.p[:M])
        Vinv = np.linalg.inv(V) if M else V
        E = _real(Vinv @ np.diag(m.sigma[:M]) @ V, "E")
        g = _real(Vinv @ (L.T @ inflow.c_coef), "g")
        h = _real(0.5 * (inflow.b_coef @ R) @ V, "h")
        e = 0.0
        if self.kind == "rom-sc":
            P = np.eye(self.N) - R @ L.T
            e = float(_real(np.atleast_1d(0.5 * inflow.b_coef @ P @ inflow.c_coef), "e")[0])
        return E, g, h, e

    def _build(self):
        s, ld = self.section, self.loads
        b = s.b
        E, g, h, e = self._aero_subsystem()
        K = len(g)
        Ms, Cs, Ks = s.mass_matrix, s.damping_matrix, s.stiffness_matrix(self.flap_stiffness)
        # static correction: lambda_0 += (b/U) e (qv.y'' + U qd.y')
        M_t = Ms + ld.M - b * e * np.outer(ld.f1, ld.qv)
        C1_t = ld.C1 - b * e * np.outer(ld.f1, ld.qd)
        Minv = np.linalg.inv(M_t)
        Einv = np.linalg.inv(E) if K else np.zeros((0, 0))
        c_inf = 1.0 - (h @ Einv @ g if K else 0.0)  # instantaneous lift fraction to a gust
        n_x = 6 + K
        A0, A1, A2 = (np.zeros((n_x, n_x)) for _ in range(3))
        B0, B1 = np.zeros((n_x, 2)), np.zeros((n_x, 2))
        iy, iv, iz = slice(0, 3), slice(3, 6), slice(6, n_x)
        A0[iy, iv] = np.eye(3)
        # y'' = Minv [-Ks y - U^2 K2 y - Cs y' - U C1 y' + U f1 h.z + e_beta u - U c_inf f1 w_g]
        A0[iv, iy] = -Minv @ Ks
        A0[iv, iv] = -Minv @ Cs
        A2[iv, iy] = -Minv @ ld.K2
        A1[iv, iv] = -Minv @ C1_t
        A1[iv, iz] = Minv @ np.outer(ld.f1, h)
        B0[iv, 0] = Minv[:, 2]
        B1[iv, 1] = -c_inf * Minv @ ld.f1
        # z' = Einv g qv.y'' + U [Einv g qd.y' - Einv z / b - Einv Einv g w_g / b]
        Gv = Einv @ np.outer(g, ld.qv)
        for Ap, Bp in ((A0, B0), (A1, B1), (A2, None)):
            Ap[iz, :] = Gv @ Ap[iv, :]
            if Bp is not None:
                Bp[iz, :] = Gv @ Bp[iv, :]
        A1[iz, iv] += Einv @ np.outer(g, ld.qd)
        A1[iz, iz] += -Einv / b
        B1[iz, 1] += -(Einv @ Einv @ g) / b
        return A0, A1, A2, B0, B1


def _valid(kind, modes) -> tuple[int, ...]:
    return tuple(M for M in modes.valid_M if M >= (0 if kind == "rom-sc" else 1))
