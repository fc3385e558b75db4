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

Only ``F = E^-1`` is used (for Peters the exact ``A^-1``). Complex-conjugate
aerodynamic modes are kept as a real 2x2 block. The state matrices are
polynomials in the airspeed, ``A(U) = A0 + U A1 + U^2 A2``, built once, so
speed sweeps cost one small eigenproblem per speed.

States: ``(y, y_dot, z_1..z_K)`` with ``y = (h, alpha, beta)``, or
``(h, alpha)`` for a section with a locked flap.
Inputs: ``hinge_moment`` [N m/m] on the flap (positive drives beta positive;
absent with a locked flap) and ``gust`` [m/s], a uniform upward gust entering
the normal-wash like a plunge velocity (its non-circulatory term is
neglected). The gust appears in ``Q`` and, through the static correction, in
``lambda_0`` as ``(b/U) e w_g'``; to keep the system proper the aerodynamic
states are shifted by ``r w_g`` and, for ROM-SC, the velocity states by
``s w_g`` (``s = b e M_t^-1 f1``, see ``designs/model.md``): the rate outputs
then carry a feedthrough ``D = s`` from the gust.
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

__all__ = ["AeroelasticModel", "MODEL_KINDS", "N_MAX_MODEL", "N_MAX_PETERS"]

MODEL_KINDS = ("peters", "rom", "rom-sc")
STRUCTURAL_STATES = ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot")
INPUTS = ("hinge_moment", "gust")
#: Largest number of inflow states of a usable model: with Peters' closed-form
#: b_n the wake itself has unstable modes from N = 16 on (exact arithmetic).
N_MAX_MODEL = 15
#: Largest N of the full model in inflow coordinates: lambda_0 = b.lambda/2
#: cancels ~|b| (1e7 at N = 12, 1e9 at N = 14) digits, so from N = 13 on double
#: precision loses the flutter eigenvalues; the ROM with M = N (the same model
#: in modal coordinates) stays well conditioned up to N_MAX_MODEL.
N_MAX_PETERS = 12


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
        Structure and geometry (default: the paper's wing); a section with a
        locked flap gives the 2-DOF pitch-plunge model.
    kind : {"peters", "rom", "rom-sc"}
        Full Peters model (Eq. 6), eigenmode ROM (Eq. 15), or ROM with the
        quasi-static correction (Eqs. 16-21).
    N : int
        Number of Peters inflow states, ``1 <= N <= 15`` (from N = 16 on the
        closed-form coefficients give an unstable wake), ``N <= 12`` for
        "peters" (inflow coordinates; beyond, use "rom" with ``M = N``);
        see ``designs/model.md``.
    M : int or None
        ROM order (number of retained aerodynamic eigenmodes); must not split
        a complex-conjugate pair (see :attr:`valid_M`). Ignored for "peters".
        ``M = 0`` is allowed for "rom-sc" (purely quasi-static inflow).
    n : int
        Chebyshev expansion index of the deformable airfoil (paper: 10).
    flap_loads : {"chebyshev", "exact"}
        The paper's truncated series (default, reproduces the paper) or
        Theodorsen's closed forms (the ``n -> infinity`` limit).
    rho : float or None
        Air density [kg/m^3]; None (default) takes the section's ``rho``.
    flap_stiffness : float
        Factor ``nu`` on ``K_beta`` (1 linear hinge, 0 freeplay gap) [-].
    """

    section: TypicalSection = field(default_factory=TypicalSection)
    kind: str = "peters"
    N: int = 10
    M: int | None = None
    n: int = 10
    flap_loads: str = "chebyshev"
    rho: float | None = None
    flap_stiffness: float = 1.0

    def __post_init__(self):
        if not isinstance(self.section, TypicalSection):
            raise TypeError(f"section must be a TypicalSection, got {type(self.section).__name__}")
        check_choice("kind", self.kind, MODEL_KINDS)
        N = check_int("N", self.N, 1, 40)
        if N > N_MAX_MODEL:
            raise ValueError(f"N={N}: with Peters' closed-form coefficients the wake has unstable modes for "
                             f"N > {N_MAX_MODEL}; use N <= {N_MAX_MODEL}")
        if self.kind == "peters" and N > N_MAX_PETERS:
            raise ValueError(f"N={N}: the full Peters model in inflow coordinates is too ill-conditioned for "
                             f"N > {N_MAX_PETERS}; use kind='rom' with M={N} (the same model in modal coordinates)")
        check_int("n", self.n, 2, 400)
        object.__setattr__(self, "_rho_from_section", self.rho is None)
        rho = self.section.rho if self.rho is None else check_positive("rho", self.rho)
        object.__setattr__(self, "rho", float(rho))
        nu = check_finite("flap_stiffness", self.flap_stiffness)
        if nu < 0:
            raise ValueError(f"flap_stiffness must be >= 0, got {nu}")
        modes = aero_eigenmodes(peters_inflow(N))
        if self.kind != "peters":
            if self.M is None:
                raise ValueError(f"kind={self.kind!r} needs the ROM order M; valid M: {_valid(self.kind, modes)}")
            M = check_int("M", self.M, 0, N)
            if M not in _valid(self.kind, modes):
                raise ValueError(f"M={M} would split a complex-conjugate pair of aerodynamic modes "
                                 f"or is not allowed for {self.kind!r}; valid M for N={N}: "
                                 f"{_valid(self.kind, modes)}")
        object.__setattr__(self, "_modes", modes)
        object.__setattr__(self, "_poly", self._build())

    # -- public description ------------------------------------------------
    @property
    def valid_M(self) -> tuple[int, ...]:
        """ROM orders allowed for this ``kind`` and ``N``."""
        return _valid(self.kind if self.kind != "peters" else "rom", self._modes)

    @property
    def air_density(self) -> float:
        """Air density used by the loads [kg/m^3]."""
        return self.rho

    @property
    def loads(self) -> AeroLoads:
        """The aerodynamic load matrices on the section's coordinates (see :mod:`aeroctl.aero.loads`)."""
        s = self.section
        return aero_loads(s.b, s.a, s.c, self.flap_loads, self.n, self.rho).restricted(len(s.dofs))

    @property
    def n_aero_states(self) -> int:
        """Number of aerodynamic states ``K`` (N for Peters, M for the ROMs)."""
        return self.N if self.kind == "peters" else int(self.M)

    @property
    def structural_state_names(self) -> list[str]:
        """Displacements then rates: ``h, alpha[, beta], h_dot, alpha_dot[, beta_dot]``."""
        d = list(self.section.dofs)
        return d + [f"{x}_dot" for x in d]

    @property
    def state_names(self) -> list[str]:
        """Names of the states, structural first."""
        prefix = {"peters": "lambda", "rom": "q", "rom-sc": "p"}[self.kind]
        return self.structural_state_names + [f"{prefix}_{i + 1}" for i in range(self.n_aero_states)]

    @property
    def input_names(self) -> list[str]:
        """``["hinge_moment", "gust"]`` (``["gust"]`` with a locked flap): the columns of ``B``."""
        return ["gust"] if self.section.flap_locked else list(INPUTS)

    def output_names(self, aero_outputs: bool = False) -> list[str]:
        """Names of the outputs of :meth:`output_matrices`.

        Parameters
        ----------
        aero_outputs : bool
            Include the aerodynamic states after the structural ones.
        """
        return self.state_names if aero_outputs else self.structural_state_names

    def with_(self, **changes) -> "AeroelasticModel":
        """A copy with some settings changed (e.g. ``flap_stiffness=0``).

        Parameters
        ----------
        **changes
            Field names and new values; unknown names raise ``TypeError``.
            A new ``section`` brings its own ``rho`` unless this model was
            given an explicit ``rho`` or ``rho`` is among the changes.
        """
        if "section" in changes and "rho" not in changes and self._rho_from_section:
            changes["rho"] = None
        return dataclasses.replace(self, **changes)

    # -- matrices ----------------------------------------------------------
    def state_matrices(self, U: float) -> tuple[np.ndarray, np.ndarray]:
        """State matrix ``A`` and input matrix ``B`` (columns :attr:`input_names`) at ``U`` [m/s].

        ``x' = A x + B u`` with ``A = A0 + U A1 + U^2 A2`` (Eqs. 6, 15, 20).

        Parameters
        ----------
        U : float
            Airspeed [m/s], > 0.
        """
        U = check_positive("U", U)
        A0, A1, A2, B0, B1 = self._poly
        with np.errstate(over="ignore", invalid="ignore"):
            A, B = A0 + U * A1 + U * U * A2, B0 + U * B1
        if not (np.isfinite(A).all() and np.isfinite(B).all()):
            raise ValueError(f"U={U:.6g} m/s is too large: the state matrices overflow (airspeeds of a typical "
                             "section are below a few hundred m/s)")
        return A, B

    def output_matrices(self, U: float, aero_outputs: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Output matrices ``C, D`` of the outputs :meth:`output_names` (``y = C x + D u``).

        The displacements and the aerodynamic states are states; the rates
        are the velocity states plus ``s w_g`` (nonzero for ROM-SC only).

        Parameters
        ----------
        U : float
            Airspeed [m/s], > 0 (``C`` and ``D`` do not depend on it).
        aero_outputs : bool
            Include the aerodynamic states as outputs.
        """
        check_positive("U", U)
        n_out = len(self.output_names(aero_outputs))
        C = np.eye(n_out, len(self.state_names))
        D = np.zeros((n_out, len(self.input_names)))
        nd = len(self.section.dofs)
        D[nd:2 * nd, -1] = self._gust_velocity_shift
        return C, D

    def eigenvalues(self, U) -> np.ndarray:
        """Eigenvalues of ``A(U)`` [1/s]; for an array of speeds, one row per speed.

        Parameters
        ----------
        U : float or array_like
            Airspeed(s) [m/s], > 0.
        """
        U_arr = np.atleast_1d(np.asarray(U, dtype=float))
        if U_arr.ndim != 1 or np.any(~np.isfinite(U_arr)) or np.any(U_arr <= 0):
            raise ValueError("airspeeds U must be finite and > 0")
        A0, A1, A2, _, _ = self._poly
        out = np.array([np.linalg.eigvals(A0 + u * A1 + u * u * A2) for u in U_arr])
        return out[0] if np.ndim(U) == 0 else out

    def _aero_subsystem(self):
        """``(F, g, h, e)`` of the aerodynamic states (real), ``F = E^-1``, see module docstring."""
        inflow = peters_inflow(self.N)
        if self.kind == "peters":
            return inflow.A_inv, inflow.c_coef, 0.5 * inflow.b_coef, 0.0
        m = self._modes
        M = int(self.M)
        R, L = m.R[:, :M], m.L[:, :M]
        V = _real_modal_basis(m.p[:M])
        Vinv = np.linalg.inv(V) if M else V
        F = _real(Vinv @ np.diag(-m.p[:M]) @ V, "F")  # E^-1 = diag(1/sigma) = diag(-p)
        g = _real(Vinv @ (L.T @ inflow.c_coef), "g")
        h = _real(0.5 * (inflow.b_coef @ R) @ V, "h")
        e = 0.0
        if self.kind == "rom-sc":
            P = np.eye(self.N) - R @ L.T
            e = float(_real(np.atleast_1d(0.5 * inflow.b_coef @ P @ inflow.c_coef), "e")[0])
        return F, g, h, e

    def _build(self):
        s, ld = self.section, self.loads
        b, nd = s.b, len(s.dofs)
        F, g, h, e = self._aero_subsystem()
        K = len(g)
        Ms, Cs, Ks = s.mass_matrix, s.damping_matrix, s.stiffness_matrix(self.flap_stiffness)
        # static correction lambda_0 += (b/U) e Q', Q' = qv.y'' + U qd.y' + w_g'
        M_t = Ms + ld.M - b * e * np.outer(ld.f1, ld.qv)
        C1_t = ld.C1 - b * e * np.outer(ld.f1, ld.qd)
        sv = b * e * np.linalg.solve(M_t, ld.f1)  # velocity shift: v = y' - sv w_g
        Fg = F @ g if K else np.zeros(0)
        r = (1.0 + ld.qv @ sv) * Fg  # aerodynamic shift: zeta = z - r w_g
        object.__setattr__(self, "_gust_velocity_shift", sv)
        n_x, n_u = 2 * nd + K, len(self.input_names)
        A0, A1, A2 = (np.zeros((n_x, n_x)) for _ in range(3))
        B0, B1 = np.zeros((n_x, n_u)), np.zeros((n_x, n_u))
        iy, iv, iz, ig = slice(0, nd), slice(nd, 2 * nd), slice(2 * nd, n_x), n_u - 1
        A0[iy, iv] = np.eye(nd)
        B0[iy, ig] = sv
        # M_t v' = -Ks y - U^2 K2 y - (Cs + U C1_t)(v + sv w_g) + U f1 h.(zeta + r w_g) - U f1 w_g + e_beta u
        sol = lambda X: np.linalg.solve(M_t, X)  # noqa: E731
        A0[iv, iy] = -sol(Ks)
        A0[iv, iv] = -sol(Cs)
        A2[iv, iy] = -sol(ld.K2)
        A1[iv, iv] = -sol(C1_t)
        A1[iv, iz] = sol(np.outer(ld.f1, h))
        if not s.flap_locked:
            B0[iv, 0] = sol(np.eye(nd)[:, 2])
        B0[iv, ig] = -sol(Cs @ sv)
        B1[iv, ig] = sol(-C1_t @ sv + ld.f1 * ((h @ r if K else 0.0) - 1.0))
        # zeta' = F g [qv.v' + U qd.(v + sv w_g)] - (U/b) F (zeta + r w_g)
        Gv = np.outer(Fg, ld.qv)
        for Ap, Bp in ((A0, B0), (A1, B1), (A2, None)):
            Ap[iz, :] = Gv @ Ap[iv, :]
            if Bp is not None:
                Bp[iz, :] = Gv @ Bp[iv, :]
        A1[iz, iv] += np.outer(Fg, ld.qd)
        A1[iz, iz] += -F / b
        B1[iz, ig] += Fg * (ld.qd @ sv) - (F @ r) / b if K else 0.0
        return A0, A1, A2, B0, B1


def _valid(kind, modes) -> tuple[int, ...]:
    return tuple(M for M in modes.valid_M if M >= (0 if kind == "rom-sc" else 1))
