"""Typical section with a trailing-edge flap: structural mass, stiffness, damping.

Coordinates ``y = (h, alpha, beta)``: plunge ``h`` [m] positive down, pitch
``alpha`` [rad] nose up about the elastic axis ``x = a*b``, flap ``beta`` [rad]
trailing edge down about the hinge ``x = c*b`` (relative to the wing chord).
All quantities are per unit span and SI. This is the left-hand side of the
paper's Eq. (1): ``M_s y'' + C_s y' + K_s y``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from aeroctl._validate import check_finite, check_positive, check_range

__all__ = ["TypicalSection"]

# The paper's wind-tunnel wing ("Numerical Results").  The printed stiffnesses
# are per unit reference mass: K_h/m, K_alpha/(m b^2), K_beta/(m b^2) [1/s^2].
_B = 0.127
_M_REF = 1.558
_WING_KG, _AILERON_KG, _BLOCK_KG = 0.62868, 0.18597, 0.47485
_SPAN_M = 0.52
_PLUNGE_MASS = _M_REF * (_WING_KG + _AILERON_KG + 2 * _BLOCK_KG) / (_WING_KG + _AILERON_KG)


@dataclasses.dataclass(frozen=True)
class TypicalSection:
    """Three-degree-of-freedom typical section (plunge, pitch, flap), per unit span.

    The default instance is the paper's wing (Tang, Conner & Dowell 1998,
    "Numerical Results"); any other wing is given through the constructor.

    Parameters
    ----------
    b : float
        Semichord [m].
    a : float
        Elastic-axis position from mid-chord in semichords [-], ``-1 < a < 1``.
    c : float
        Flap hinge position from mid-chord in semichords [-], ``a < c < 1``.
    m : float
        Reference mass of wing + flap per span, ``M_r`` [kg/m]; inertias are
        referred to it.
    m_h : float
        Total plunging mass per span [kg/m] (wing + flap + support blocks,
        which move in plunge only), ``m_h >= m``.
    x_alpha, x_beta : float
        Static unbalances ``S_alpha/(m b)`` about the elastic axis and
        ``S_beta/(m b)`` of the flap about the hinge [-].
    r_alpha, r_beta : float
        Radii of gyration ``sqrt(I_alpha/(m b^2))`` (wing + flap about the
        elastic axis) and ``sqrt(I_beta/(m b^2))`` (flap about the hinge) [-].
    K_h, K_alpha, K_beta : float
        Plunge [N/m per m], pitch and flap [N m/rad per m] stiffness.
    zeta_h, zeta_alpha, zeta_beta : float
        Viscous damping ratios of the plunge-, torsion- and flap-dominated
        coupled in-vacuo modes [-].
    """

    b: float = _B
    a: float = -0.5
    c: float = 0.5
    m: float = _M_REF
    m_h: float = _PLUNGE_MASS
    x_alpha: float = 0.434
    x_beta: float = 0.01996
    r_alpha: float = 0.7321
    r_beta: float = 0.11397
    K_h: float = 1809.0 * _M_REF
    K_alpha: float = 1486.0 * _M_REF * _B**2
    K_beta: float = 155.0 * _M_REF * _B**2
    zeta_h: float = 0.0113
    zeta_alpha: float = 0.01626
    zeta_beta: float = 0.0115

    def __post_init__(self):
        for f in dataclasses.fields(self):
            check_finite(f.name, getattr(self, f.name))
        for name in ("b", "m", "m_h", "r_alpha", "r_beta", "K_h", "K_alpha", "K_beta"):
            check_positive(name, getattr(self, name))
        check_range("a", self.a, -1.0, 1.0, "the elastic axis must lie on the chord")
        check_range("c", self.c, -1.0, 1.0, "the hinge must lie on the chord")
        if self.c <= self.a:
            raise ValueError(f"hinge c={self.c} must lie aft of the elastic axis a={self.a}")
        if self.m_h < self.m:
            raise ValueError(f"plunging mass m_h={self.m_h} must be >= reference mass m={self.m}")
        for name in ("zeta_h", "zeta_alpha", "zeta_beta"):
            check_range(name, getattr(self, name), 0.0, 1.0, "damping ratios lie in [0, 1)",
                        closed_low=True)
        if np.linalg.eigvalsh(self._mass()).min() <= 0:
            raise ValueError("mass matrix is not positive definite: check x_alpha, x_beta, "
                             "r_alpha, r_beta (need r_alpha^2 > x_alpha^2 etc.)")

    # -- derived inertias ------------------------------------------------
    @property
    def S_alpha(self) -> float:
        """Static moment of wing + flap about the elastic axis [kg m/m]."""
        return self.m * self.x_alpha * self.b

    @property
    def S_beta(self) -> float:
        """Static moment of the flap about the hinge [kg m/m]."""
        return self.m * self.x_beta * self.b

    @property
    def I_alpha(self) -> float:
        """Pitch inertia of wing + flap about the elastic axis [kg m^2/m]."""
        return self.m * self.r_alpha**2 * self.b**2

    @property
    def I_beta(self) -> float:
        """Flap inertia about the hinge [kg m^2/m]."""
        return self.m * self.r_beta**2 * self.b**2

    def _mass(self) -> np.ndarray:
        b, a, c = self.b, self.a, self.c
        S_a = self.m * self.x_alpha * b
        S_b = self.m * self.x_beta * b
        I_a = self.m * self.r_alpha**2 * b**2
        I_b = self.m * self.r_beta**2 * b**2
        I_ab = I_b + b * (c - a) * S_b
        return np.array([[self.m_h, S_a, S_b], [S_a, I_a, I_ab], [S_b, I_ab, I_b]])

    # -- structural matrices (paper Eq. 1) ---------------------------------
    @property
    def mass_matrix(self) -> np.ndarray:
        """Structural mass matrix ``M_s`` (3x3) [kg/m, kg m/m, kg m^2/m] (Eq. 1).

        From the kinetic energy of the displacement
        ``z(x) = h + b (x - a) alpha + b (x - c) beta H(x - c)``.
        """
        return self._mass()

    def stiffness_matrix(self, flap_stiffness: float = 1.0) -> np.ndarray:
        """Structural stiffness ``K_s = diag(K_h, K_alpha, nu K_beta)`` (Eq. 1).

        Parameters
        ----------
        flap_stiffness : float
            The factor ``nu`` on ``K_beta`` [-]: 1 for the linear hinge, 0 with
            the freeplay spring disengaged, anything in between for an
            effective (describing-function) flap stiffness.
        """
        nu = check_finite("flap_stiffness", flap_stiffness)
        if nu < 0:
            raise ValueError(f"flap_stiffness must be >= 0, got {nu}")
        return np.diag([self.K_h, self.K_alpha, nu * self.K_beta])

    def in_vacuo_modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Coupled in-vacuo modes with the flap spring engaged.

        Returns
        -------
        omega : ndarray (3,)
            Natural frequencies, ascending [rad/s].
        shapes : ndarray (3, 3)
            Mass-normalised mode shapes as columns (``Phi^T M Phi = I``),
            sign fixed so the largest component is positive.
        """
        lam, phi = scipy.linalg.eigh(self.stiffness_matrix(), self.mass_matrix)
        phi = phi * np.sign(phi[np.argmax(np.abs(phi), axis=0), range(3)])
        return np.sqrt(lam), phi

    def frequencies_hz(self) -> np.ndarray:
        """Coupled in-vacuo natural frequencies, ascending [Hz] (paper Table 1)."""
        return self.in_vacuo_modes()[0] / (2 * math.pi)

    def mode_labels(self) -> list[str]:
        """Dominant degree of freedom ('h', 'alpha', 'beta') of each in-vacuo mode.

        Dominance is by share of modal kinetic energy in each coordinate's
        diagonal mass term; each coordinate is assigned to exactly one mode.
        """
        _, phi = self.in_vacuo_modes()
        share = np.diag(self.mass_matrix)[:, None] * phi**2
        share = share / share.sum(axis=0)
        labels = [None] * 3
        names = ["h", "alpha", "beta"]
        for _ in range(3):  # greedy one-to-one assignment, strongest first
            i, j = np.unravel_index(np.nanargmax(share), share.shape)
            labels[j] = names[i]
            share[i, :] = np.nan
            share[:, j] = np.nan
        return labels

    @property
    def damping_matrix(self) -> np.ndarray:
        """Viscous modal damping ``C_s`` in physical coordinates (3x3) (Eq. 1).

        ``C_s = M Phi diag(2 zeta_i omega_i) Phi^T M`` with mass-normalised
        in-vacuo modes ``Phi``; the damping ratio of each mode is the one of
        its dominant coordinate (``zeta_h`` for the plunge-dominated mode...).
        The matrix is built from the modes with the flap spring engaged and
        is kept when the spring is released (freeplay): it is a property of
        the hardware, not of the operating point.
        """
        omega, phi = self.in_vacuo_modes()
        zeta = {"h": self.zeta_h, "alpha": self.zeta_alpha, "beta": self.zeta_beta}
        z = np.array([zeta[lab] for lab in self.mode_labels()])
        M = self.mass_matrix
        return M @ phi @ np.diag(2 * z * omega) @ phi.T @ M

    @property
    def kappa(self) -> float:
        """Mass ratio ``pi rho b^2 / m`` at sea-level density 1.225 kg/m^3 [-]."""
        return math.pi * 1.225 * self.b**2 / self.m

    def replace(self, **changes) -> "TypicalSection":
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)
