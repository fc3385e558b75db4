"""Flap freeplay: hinge law (paper Eq. 2) and the exact piecewise-linear plant.

With the flap spring disengaged (``flap_stiffness = 0``) the freeplay
restoring moment ``M_fp(beta)`` enters the equations of motion exactly like
a hinge-moment input, ``u_total = u - M_fp(beta)``. The law is piecewise
linear, so in each of its three regions (below the gap, inside, above) the
plant is linear with a constant offset,

.. math::  \\dot x = A_r x + b_u (u - m_r) + b_w w,\\qquad
           A_r = A_{free} - k_r\\, b_u e_\\beta^T ,

and is propagated exactly with the matrix exponential of the augmented
matrix ``[[A_r, G_r], [0, 0]]`` (inputs held constant over an interval).
Crossings of ``beta = delta_lo`` / ``delta_hi`` are bracketed on a fine
sub-grid (endpoint signs plus a cubic Hermite test for grazing contacts)
and located by a safeguarded Newton iteration on the exact, expm-propagated
``beta(t)``, whose derivative ``beta_dot(t)`` is itself a state. Because the
law is continuous in ``beta`` the vector field is continuous: no state jump
and no saltation at a switch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from aeroctl._validate import check_finite, check_positive
from aeroctl.lti import OUTPUTS
from aeroctl.model import AeroelasticModel

__all__ = ["FreeplayHinge", "FreeplayPlant", "FreeplayResponse", "edge_initial_state"]

IB, IBD = 2, 5  # indices of beta and beta_dot in the state vector
BELOW, INSIDE, ABOVE = 0, 1, 2
_MAX_SWITCHES = 10_000  # per call of the propagator: guards against chattering
_BATCH = 64  # sub-steps propagated at once between crossing checks
_MODAL_COND = 1e3  # largest cond(V) of a region's eigenvectors for the modal event-driven run
_EPS = float(np.finfo(float).eps)


class _Modal:
    """One region in modal form, ``Z_r = V diag(lam) V^-1`` (complex), for the event-driven run.

    ``scan_rows`` (m, 2 + n_guards) gives, from modal coordinates, ``beta``,
    ``beta_dot`` and the guard functions ``g = s (beta - edge)`` of the
    region's exits (the constant ``1`` of the augmented state is a mode with
    eigenvalue 0, so the offset is part of the sum). ``guard_rows[i]``
    (3, m) gives ``g_i`` and its first two time derivatives; ``to[r']`` is
    ``V_r'^-1 V_r``.
    """

    def __init__(self, lam, V, Vi, guards):
        n = V.shape[0] - 3
        self.lam, self.V, self.VT, self.Vi = lam, V, V.T.copy(), Vi
        self.rho = float(np.abs(lam).max())
        self.guards = guards  # ((edge, s, next_region), ...)
        self.n_guards = len(guards)
        g_rows = [s * (V[IB] - edge * V[n + 2]) for edge, s, _ in guards]
        self.scan_rows = np.array([V[IB], V[IBD]] + g_rows).T.copy()
        self.guard_rows = [np.array([g, g * lam, g * lam ** 2]) for g in g_rows]
        self.to: dict = {}
        self._scans: dict = {}

    def scan(self, h: float) -> np.ndarray:
        """``exp(lam j h)`` for ``j = 0.._BATCH`` (rows), cached per ``h``."""
        G = self._scans.get(h)
        if G is None:
            G = self._scans[h] = np.exp(np.outer(np.arange(_BATCH + 1) * h, self.lam))
        return G

    def outputs(self, tau: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Augmented states ``Re V (exp(lam tau_i) * c_i)``; ``c`` one row per time or shared."""
        return ((np.exp(tau[:, None] * self.lam) * c) @ self.VT).real


@dataclass(frozen=True)
class FreeplayHinge:
    """Freeplay hinge law (paper Eq. 2), possibly asymmetric or preloaded.

    .. math::
        M_{fp}(\\beta) = \\begin{cases} K_\\beta(\\beta - \\delta_{hi}) & \\beta > \\delta_{hi}\\\\
        0 & \\delta_{lo} \\le \\beta \\le \\delta_{hi}\\\\
        K_\\beta(\\beta - \\delta_{lo}) & \\beta < \\delta_{lo} \\end{cases}

    ``M_fp`` is the restoring moment on the left-hand side of Eq. (1); the
    spring acts on the flap with ``-M_fp``. The paper's symmetric gap is
    ``delta_lo = -delta``, ``delta_hi = +delta``. A *preload* is the offset
    form of the law: a gap that does not contain ``beta = 0``, so the spring
    already carries a moment at zero flap angle (see :meth:`preloaded`).
    ``delta_lo == delta_hi`` is a linear spring about that angle.

    Parameters
    ----------
    delta_lo, delta_hi : float
        Lower and upper edge of the gap [rad], ``delta_lo <= delta_hi``.
    """

    delta_lo: float
    delta_hi: float

    def __post_init__(self):
        lo = check_finite("delta_lo", self.delta_lo)
        hi = check_finite("delta_hi", self.delta_hi)
        if lo > hi:
            raise ValueError(f"delta_lo={lo} must be <= delta_hi={hi}")

    @classmethod
    def symmetric(cls, delta: float) -> "FreeplayHinge":
        """The paper's symmetric gap ``+/- delta`` [rad], ``delta >= 0``."""
        delta = check_finite("delta", delta)
        if delta < 0:
            raise ValueError(f"freeplay half-gap delta must be >= 0, got {delta}")
        return cls(-delta, delta)

    @classmethod
    def from_deg(cls, gap_deg: float) -> "FreeplayHinge":
        """Symmetric gap ``+/- gap_deg`` given in degrees (the paper's 1.15, 1.83, 2.12)."""
        gap_deg = check_finite("gap_deg", gap_deg)
        if gap_deg < 0:
            raise ValueError(f"gap_deg must be >= 0, got {gap_deg}")
        return cls.symmetric(math.radians(gap_deg))

    @classmethod
    def preloaded(cls, delta: float, preload: float, K_beta: float) -> "FreeplayHinge":
        """Gap of half-width ``delta`` [rad] offset so the spring carries ``preload`` at ``beta = 0``.

        ``preload`` [N m/m] > 0 means the engaged spring pushes the flap
        towards positive ``beta`` at ``beta = 0`` (gap ``[p/K, p/K + 2 delta]``);
        < 0 the mirror image. ``K_beta`` [N m/rad per m] is the hinge spring.
        """
        delta = check_finite("delta", delta)
        if delta < 0:
            raise ValueError(f"freeplay half-gap delta must be >= 0, got {delta}")
        off = check_finite("preload", preload) / check_positive("K_beta", K_beta)
        return cls(off, off + 2 * delta) if off >= 0 else cls(off - 2 * delta, off)

    @property
    def width(self) -> float:
        """Total gap width ``delta_hi - delta_lo`` [rad]."""
        return self.delta_hi - self.delta_lo

    @property
    def half_width(self) -> float:
        """Half the gap width [rad]: the paper's ``delta`` for a symmetric gap."""
        return 0.5 * self.width

    def scaled(self, factor: float) -> "FreeplayHinge":
        """The same law with both edges multiplied by ``factor`` [-]."""
        factor = check_positive("factor", factor)
        return FreeplayHinge(self.delta_lo * factor, self.delta_hi * factor)

    def moment(self, beta, K_beta: float):
        """Restoring moment ``M_fp(beta)`` [N m/m] of Eq. (2) for flap angle(s) ``beta`` [rad].

        ``K_beta`` is the hinge spring [N m/rad per m].
        """
        beta = np.asarray(beta, dtype=float)
        out = K_beta * (np.minimum(beta - self.delta_lo, 0.0) + np.maximum(beta - self.delta_hi, 0.0))
        return float(out) if out.ndim == 0 else out

    def region(self, beta: float) -> int:
        """0 below the gap, 1 inside (edges included), 2 above."""
        return BELOW if beta < self.delta_lo else (ABOVE if beta > self.delta_hi else INSIDE)


def edge_initial_state(model: AeroelasticModel, hinge: FreeplayHinge, edge: str = "upper") -> np.ndarray:
    """The paper's initial condition: flap at rest at one edge of the gap, all else zero.

    Parameters
    ----------
    model : AeroelasticModel
        Gives the number of states.
    hinge : FreeplayHinge
        The gap.
    edge : {"upper", "lower"}
        ``beta = delta_hi`` or ``beta = delta_lo`` [rad].

    Returns
    -------
    ndarray
        State vector ``(h, alpha, beta, rates, aero states)`` [SI].
    """
    if edge not in ("upper", "lower"):
        raise ValueError(f"edge must be 'upper' or 'lower', got {edge!r}")
    x0 = np.zeros(len(model.state_names))
    x0[IB] = hinge.delta_hi if edge == "upper" else hinge.delta_lo
    return x0


@dataclass(frozen=True)
class FreeplayResponse:
    """Time response of the freeplay plant on an output grid.

    Attributes
    ----------
    t : ndarray (n_t,)  Times [s].
    x : ndarray (n_states, n_t)  States [SI], rows named by ``state_names``.
    u : ndarray (n_t,)  Control hinge moment held from each sample [N m/m].
    w : ndarray (n_t,)  Gust velocity held from each sample [m/s].
    freeplay_moment : ndarray (n_t,)  ``M_fp(beta)`` [N m/m] (Eq. 2).
    state_names : list of str
    n_switches : int  Number of region changes (located crossings).
    diverged : bool  The run stopped early because ``|beta|`` exceeded its bound.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    w: np.ndarray
    freeplay_moment: np.ndarray
    state_names: list = field(default_factory=list)
    n_switches: int = 0
    diverged: bool = False

    @property
    def signals(self) -> dict:
        """All signals by name: the states, ``hinge_moment``, ``gust``, ``freeplay_moment``."""
        out = {name: self.x[i] for i, name in enumerate(self.state_names)}
        out.update(hinge_moment=self.u, gust=self.w, freeplay_moment=self.freeplay_moment)
        return out

    def __getitem__(self, name: str) -> np.ndarray:
        sig = self.signals
        if name not in sig:
            raise KeyError(f"no signal {name!r}; available: {', '.join(sig)}")
        return sig[name]

    @property
    def final_state(self) -> np.ndarray:
        """State at the last output time [SI]."""
        return self.x[:, -1].copy()


class FreeplayPlant:
    """Typical section with flap freeplay at airspeed ``U``: exact switching simulation.

    Parameters
    ----------
    model : AeroelasticModel
        Any kind (Peters, ROM, ROM + static correction). Its flap spring is
        replaced by the freeplay law (``flap_stiffness = 0`` is set here).
    U : float
        Airspeed [m/s].
    hinge : FreeplayHinge
        The gap (Eq. 2); the spring stiffness is ``model.section.K_beta``.
    max_substep : float, optional
        Longest interval [s] between crossing checks (default: 1/64 of the
        shortest period among the three regions' oscillatory modes, at most
        1 ms). Crossings are exact; this only bounds how short a grazing
        contact can be and still be seen.
    """

    def __init__(self, model: AeroelasticModel, U: float, hinge: FreeplayHinge,
                 max_substep: float | None = None):
        if not isinstance(model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
        if not isinstance(hinge, FreeplayHinge):
            raise TypeError(f"hinge must be a FreeplayHinge, got {type(hinge).__name__}")
        self.U = check_positive("U", U)
        self.model = model.with_(flap_stiffness=0.0)
        self.hinge = hinge
        self.K_beta = float(model.section.K_beta)
        A, B = self.model.state_matrices(self.U)
        self.n = A.shape[0]
        self.A_free, self.b_u, self.b_w = A, B[:, 0].copy(), B[:, 1].copy()
        k = (self.K_beta, 0.0, self.K_beta)
        m = (-self.K_beta * hinge.delta_lo, 0.0, -self.K_beta * hinge.delta_hi)  # M_fp = k beta + m
        self._Z = [self._augmented(kr, mr) for kr, mr in zip(k, m)]
        # diagonal balancing Z = D Zb D^-1 (once per region): fewer squarings, better accuracy
        self._bal = [scipy.linalg.matrix_balance(Z, permute=False, separate=True) for Z in self._Z]
        self._bnorm = [float(np.abs(Zb).sum(axis=0).max()) for Zb, _ in self._bal]
        self._znorm = [float(np.linalg.norm(Z, 1)) for Z in self._Z]
        lo, hi = hinge.delta_lo, hinge.delta_hi
        self._bounds = ((-np.inf, lo), (lo, hi), (hi, np.inf))  # closed region r: lo <= beta <= hi
        self._linear = hinge.delta_lo == hinge.delta_hi  # zero gap: one linear region
        if max_substep is None:
            w = max(np.abs(np.linalg.eigvals(Z[:self.n, :self.n]).imag).max() for Z in self._Z)
            max_substep = min(1e-3, 2 * math.pi / max(w, 1.0) / 64)
        self.max_substep = check_positive("max_substep", max_substep)
        self._cache: dict = {}
        self._modal = self._modal_forms()

    # -- matrices ----------------------------------------------------------
    def _augmented(self, k: float, m: float) -> np.ndarray:
        """``Z_r = [[A_r, G_r], [0, 0]]`` acting on ``(x, u, w, 1)``."""
        n = self.n
        Z = np.zeros((n + 3, n + 3))
        Z[:n, :n] = self.A_free
        Z[:n, IB] -= k * self.b_u
        Z[:n, n], Z[:n, n + 1], Z[:n, n + 2] = self.b_u, self.b_w, -m * self.b_u
        return Z

    def state_matrix(self, region: int) -> np.ndarray:
        """``A_r`` of region 0 (below the gap), 1 (inside) or 2 (above) [1/s]."""
        return self._Z[region][:self.n, :self.n].copy()

    def _expm(self, r: int, tau: float) -> np.ndarray:
        """``expm(Z_r tau)`` through the balanced ``Z_r`` (exact flow map of region r over ``tau``)."""
        Zb, (sc, _) = self._bal[r]
        return expm(Zb * tau) * sc[:, None] / sc[None, :]

    def _flow(self, r: int, tau: float, y: np.ndarray) -> np.ndarray:
        """``expm(Z_r tau) @ y``: Taylor series on the vector when ``||Zb tau|| <= 2`` (no
        cancellation, summed until the terms are below rounding), else the matrix exponential."""
        Zb, (sc, _) = self._bal[r]
        if self._bnorm[r] * tau > 2.0:
            return self._expm(r, tau) @ y
        a, bound, K = self._bnorm[r] * tau, 1.0, 0
        while bound > 1e-17 and K < 40:  # terms needed: ||Zb tau||^K / K! below rounding
            K += 1
            bound *= a / K
        term = y / sc
        acc = term.copy()
        for k in range(1, K + 1):
            term = (Zb @ term) * (tau / k)
            acc += term
        return acc * sc

    def _modal_forms(self):
        """Eigen-decompositions ``Z_r = V diag(lam) V^-1`` of the three regions, or None.

        Used by the event-driven run when every region's eigenvector matrix
        (from the balanced ``Z_r``) is well conditioned, ``cond(V) <=
        _MODAL_COND``, with a residual at rounding: true of the ROMs, whose
        cond(V) is 5-40, so ``expm(Z_r tau) y = V (exp(lam tau) * (V^-1 y))``
        loses at most that factor over rounding. The full Peters model
        (cond(V) ~ 1e5) and a defective ``Z_r`` (singular ``A_r``: a Jordan
        block at 0) keep the Taylor-series / expm path.
        """
        forms = []
        for r, (Zb, (sc, _)) in enumerate(self._bal):
            try:
                lam, Vb = np.linalg.eig(Zb)
            except np.linalg.LinAlgError:
                return None
            Vb = Vb / np.linalg.norm(Vb, axis=0)
            if not np.all(np.isfinite(Vb)) or np.linalg.cond(Vb) > _MODAL_COND:
                return None
            if np.abs(Zb @ Vb - Vb * lam).max() > 1e-12 * max(self._bnorm):
                return None
            V = Vb * sc[:, None]  # Z = D Zb D^-1 with D = diag(sc)
            forms.append(_Modal(lam, V, np.linalg.inv(Vb) / sc[None, :], self._guards(r)))
        for f in forms:
            f.to = {nxt: forms[nxt].Vi @ f.V for _, _, nxt in f.guards}
        return forms

    def _E(self, r: int, h: float) -> np.ndarray:
        key = (r, h)
        E = self._cache.get(key)
        if E is None:
            E = self._expm(r, h)
            if len(self._cache) < 256:
                self._cache[key] = E
        return E

    def _powers(self, r: int, h: float, count: int) -> np.ndarray:
        """``expm(Z_r h)^j`` for ``j = 1..count`` (cached, grown on demand)."""
        key = ("pow", r, h)
        P = self._cache.get(key)
        if P is None or len(P) < count:
            E = self._E(r, h)
            size = max(count, _BATCH if P is None else 2 * len(P))
            Q = np.empty((size, self.n + 3, self.n + 3))
            Q[0] = E
            for j in range(1, size):
                Q[j] = E @ Q[j - 1]
            self._cache[key] = P = Q
        return P[:count]

    def rhs(self, x, u: float = 0.0, w: float = 0.0) -> np.ndarray:
        """Right-hand side ``x' = A_free x + b_u (u - M_fp(beta)) + b_w w`` [SI/s] (Eqs. 1, 2)."""
        x = np.asarray(x, dtype=float)
        beta, lo, hi = x[IB], self.hinge.delta_lo, self.hinge.delta_hi
        m_fp = self.K_beta * (beta - hi) if beta > hi else (self.K_beta * (beta - lo) if beta < lo else 0.0)
        return self.A_free @ x + self.b_u * (u - m_fp) + self.b_w * w

    def region_of(self, x) -> int:
        """Region (0 below, 1 inside, 2 above) of state ``x``; an edge counts as inside."""
        return self.hinge.region(float(x[IB]))

    # -- exact propagation -------------------------------------------------
    def _guards(self, r: int):
        """``(edge, sign, next_region)``: inside region r, ``sign*(beta - edge) >= 0``."""
        lo, hi = self.hinge.delta_lo, self.hinge.delta_hi
        if r == BELOW:
            return ((lo, -1.0, INSIDE),)
        if r == ABOVE:
            return ((hi, 1.0, INSIDE),)
        return ((lo, 1.0, BELOW), (hi, -1.0, ABOVE))

    def _exit(self, r, y0, y1, h, fresh):
        """First exit from region r in (0, h]: ``(tau, y(tau), next_region)`` or None."""
        best = None
        for edge, s, nxt in self._guards(r):
            g0, d0 = s * (y0[IB] - edge), s * y0[IBD]
            g1, d1 = s * (y1[IB] - edge), s * y1[IBD]
            on_surface = fresh or (g0 <= 0 and d0 >= 0)  # leaving the surface into the region
            found = self._crossing(r, y0, h, edge, s, max(g0, 0.0), d0, g1, d1, on_surface)
            if found is not None and (best is None or found[0] < best[0]):
                best = found + (nxt,)
        return best

    def _crossing(self, r, y0, h, edge, s, g0, d0, g1, d1, fresh):
        """Locate the first zero of ``g = s (beta - edge)`` in (0, h], if any.

        A cubic Hermite fit through the exact end values brackets the root
        (or predicts a grazing contact, then confirmed on the exact solution);
        the root is then located on the exact solution.
        """
        g0 = 0.0 if fresh else g0
        if min(g0, g1) > h * (abs(d0) + abs(d1)) + abs(g1 - g0):  # the cubic cannot reach 0
            return None
        root = _hermite_first_root(g0, h * d0, g1, h * d1)
        if root is None:
            return None
        s_root, s_end = root
        Z = self._Z[r]

        def g(tau):
            y = self._flow(r, tau, y0)
            return s * (y[IB] - edge), s * y[IBD], y

        hi = h
        if g1 >= 0:  # grazing contact predicted by the cubic: confirm on the exact solution
            hi = s_end * h
            if g(hi)[0] >= 0:
                return None
        return _locate(g, Z, self._znorm[r], 0.0, hi, s_root * h, h)

    def _propagate(self, y, r, h, record=None):
        """Exact propagation of the augmented state over ``h`` [s]; returns ``(y, r, n_switch)``."""
        n_sw, fresh = 0, False
        while True:
            y1 = self._flow(r, h, y) if fresh else self._E(r, h) @ y
            hit = None if self._linear else self._exit(r, y, y1, h, fresh)
            if hit is None:
                if record is not None:
                    record.append((r, h))
                return y1, r, n_sw
            tau, y, r_new = hit
            if record is not None:
                record.append((r, tau))
            r, h, fresh = r_new, h - tau, True
            n_sw += 1
            if n_sw > _MAX_SWITCHES:
                raise RuntimeError("freeplay plant: too many switches in one interval (chattering)")
            if h <= 1e-15 * max(1.0, tau):
                return y, r, n_sw

    def _augment(self, x, u, w):
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"state must have shape ({self.n},), got {x.shape}")
        return np.concatenate([x, [float(u), float(w), 1.0]])

    def step(self, x, u: float = 0.0, w_gust: float = 0.0, dt: float = 1e-3) -> np.ndarray:
        """Exact state after ``dt`` [s] with constant hinge moment ``u`` [N m/m] and gust ``w_gust`` [m/s].

        Crossings of the gap edges inside the interval are located and the
        region switched there (Eqs. 1, 2). Matrix exponentials are cached per
        region and ``dt``, so calling this at a fixed rate is cheap.
        """
        dt = check_positive("dt", dt)
        y = self._augment(x, u, w_gust)
        r = self.region_of(y)
        m = max(1, math.ceil(dt / self.max_substep - 1e-9))
        h = dt / m
        for _ in range(m):
            y, r, _ = self._propagate(y, r, h)
        return y[:self.n].copy()

    def transition(self, x0, T: float):
        """Free response over ``T`` [s] and its state-transition matrix.

        Returns ``(x(T), Phi)`` with ``Phi = d x(T) / d x0``: the product of
        the regions' matrix exponentials between the switches (the law is
        continuous, so the saltation matrices are the identity). Over one
        period of a limit cycle ``Phi`` is the monodromy matrix.
        """
        T = check_positive("T", T)
        y, r = self._augment(x0, 0.0, 0.0), self.region_of(x0)
        record: list = []
        m = max(1, math.ceil(T / self.max_substep - 1e-9))
        for _ in range(m):
            y, r, _ = self._propagate(y, r, T / m, record)
        Phi = np.eye(self.n)
        for reg, tau in record:
            E = self._E(reg, tau) if tau == T / m else self._expm(reg, tau)
            Phi = E[:self.n, :self.n] @ Phi
        return y[:self.n].copy(), Phi

    def simulate(self, x0, t_end: float, dt_out: float = 5e-3, u=None, gust=None,
                 beta_bound: float | None = None) -> FreeplayResponse:
        """Exact switching simulation from ``x0`` to ``t_end`` [s], sampled every ``dt_out`` [s].

        Parameters
        ----------
        x0 : array_like
            Initial state [SI] (see :func:`edge_initial_state`).
        t_end, dt_out : float
            Final time and output interval [s].
        u, gust : None, float, array or callable, optional
            Hinge moment [N m/m] and gust [m/s], held constant over each output
            interval (zero-order hold): a constant, an array with one value
            per output time, or ``f(t, x) -> float`` called at each output
            time (a sampled controller).
        beta_bound : float, optional
            Stop early (``diverged=True``) once ``|beta|`` exceeds this [rad].
        """
        t_end, dt_out = check_positive("t_end", t_end), check_positive("dt_out", dt_out)
        n_t = int(math.floor(t_end / dt_out + 1e-9)) + 1
        t = np.arange(n_t) * dt_out
        u_of, w_of = _sampler("u", u, n_t), _sampler("gust", gust, n_t)
        constant = not (callable(u) or callable(gust) or np.ndim(u) or np.ndim(gust))
        bound = np.inf if beta_bound is None else check_positive("beta_bound", beta_bound)
        m = max(1, math.ceil(dt_out / self.max_substep - 1e-9))
        h = dt_out / m
        X, U_, W_ = np.empty((self.n, n_t)), np.zeros(n_t), np.zeros(n_t)
        y = self._augment(x0, 0.0, 0.0)
        r, n_sw, k, diverged = self.region_of(y), 0, 0, False
        X[:, 0] = y[:self.n]
        if constant:  # event-driven: exact segments from crossing to crossing
            y[self.n], y[self.n + 1] = u_of(0, 0.0, y), w_of(0, 0.0, y)
            U_[:], W_[:] = y[self.n], y[self.n + 1]
            Y, r, n_sw = self._event_run(y, r, dt_out, n_t - 1, h, bound)
            k = len(Y)
            X[:, 1:k + 1] = Y[:, :self.n].T
            diverged = k < n_t - 1 or (k > 0 and abs(Y[-1, IB]) > bound)
        while not constant and k < n_t - 1:
            U_[k], W_[k] = u_of(k, t[k], y[:self.n]), w_of(k, t[k], y[:self.n])
            y[self.n], y[self.n + 1] = U_[k], W_[k]
            for _ in range(m):
                y, r, sw = self._propagate(y, r, h)
                n_sw += sw
            k += 1
            X[:, k] = y[:self.n]
            U_[k], W_[k] = U_[k - 1], W_[k - 1]
            if abs(y[IB]) > bound or not np.all(np.isfinite(y)):
                diverged = True
                break
        X = X[:, :k + 1]
        return FreeplayResponse(t=t[:k + 1], x=X, u=U_[:k + 1], w=W_[:k + 1],
                                freeplay_moment=self.hinge.moment(X[IB], self.K_beta),
                                state_names=self.model.state_names, n_switches=n_sw, diverged=diverged)

    def _event_run(self, y, r, dt_out, count, h, bound=np.inf, record=None):
        """Free run with constant inputs from crossing to crossing.

        From each switch point the trajectory is scanned ahead on a grid of
        sub-steps ``h`` (cached powers of ``expm(Z_r h)``); the first crossing
        is located exactly, and the ``count`` outputs every ``dt_out`` that
        fall in the segment are taken from the segment's start by one
        matrix exponential and cached powers of ``expm(Z_r dt_out)``.
        Returns ``(Y, r, n_switch)``, Y with one augmented state per output;
        fewer rows if ``|beta|`` exceeded ``bound``. ``record`` collects
        ``(region, duration)`` of the segments.
        """
        if self._modal is not None and record is None:
            return self._event_run_modal(y, r, dt_out, count, h, bound)
        out = np.empty((count, self.n + 3))
        t_now, k, n_sw, fresh = 0.0, 0, 0, False  # k outputs done; next output at (k+1) dt_out
        while k < count:
            Y = self._powers(r, h, _BATCH) @ y
            jj = self._first_suspect(r, y, Y, h)
            hit = None
            if jj is None:
                span, y_end = _BATCH * h, Y[-1]
            else:
                y_a = y if jj == 0 else Y[jj - 1]
                hit = self._exit(r, y_a, Y[jj], h, fresh and jj == 0)
                span, y_end = ((jj + 1) * h, Y[jj]) if hit is None else (jj * h + hit[0], hit[1])
            k_new = min(count, int(math.floor((t_now + span) / dt_out * (1 + 1e-14))))
            if k_new > k:
                first = self._flow(r, (k + 1) * dt_out - t_now, y)
                rows = np.empty((k_new - k, self.n + 3))
                rows[0] = first
                if k_new - k > 1:
                    rows[1:] = self._powers(r, dt_out, k_new - k - 1) @ first
                out[k:k_new] = rows
                big = np.flatnonzero(~(np.abs(rows[:, IB]) <= bound))
                if big.size:
                    return out[:k + big[0] + 1], r, n_sw
                k = k_new
            if record is not None:
                record.append((r, span))
            if hit is not None:
                r = hit[2]
                n_sw += t_now + span <= count * dt_out  # switches after the last output do not count
            t_now, y, fresh = t_now + span, y_end, hit is not None
        return out, r, n_sw

    def _event_run_modal(self, y, r, dt_out, count, h, bound):
        """:meth:`_event_run` in modal coordinates ``c = V_r^-1 y`` (well-conditioned models).

        Within region r the exact flow is ``y(tau) = V_r (exp(lam_r tau) * c)``.
        A scan of ``_BATCH`` sub-steps is one product of the cached
        ``exp(lam_r j h)`` with ``c`` and the rows giving ``beta``,
        ``beta_dot`` and the guard functions ``s (beta - edge)``; at any
        ``tau`` a guard and its first two derivatives are short sums of
        exponentials (the Newton iteration); a switch maps ``c`` to the next
        region's coordinates with ``V_r'^-1 V_r``. The outputs are not formed
        in the loop: each batch records ``(t_start, r, c)`` and the outputs
        of all batches are evaluated at the end in one product per region.
        The detection rules (suspect sub-steps, Hermite bracketing, graze
        confirmation) are those of the general path.
        """
        md = self._modal
        starts, regions, coords, k_done, switches = [], [], [], [], []
        t_end = count * dt_out
        t_now, k, fresh, stop = 0.0, 0, False, False
        lo, hi = self.hinge.delta_lo, self.hinge.delta_hi
        # |beta| > bound, for a bound outside the gap, in terms of the guard column: never inside,
        # guard > bound - hi above, guard > bound + lo below
        far = (bound + lo, np.inf, bound - hi) if bound >= max(abs(lo), abs(hi)) else None
        c = md[r].Vi @ y
        # the initial sample from y itself (not through V V^-1): a start at rest on an edge must
        # see beta_dot = 0 exactly, as the general path does
        row0 = [y[IB], y[IBD]] + [s * (y[IB] - edge) for edge, s, _ in md[r].guards]
        mr, G = md[r], md[r].scan(h)
        while k < count:
            bd = (G @ (c[:, None] * mr.scan_rows)).real  # beta, beta_dot, guards at j h, j = 0.._BATCH
            if row0 is not None:
                bd[0], row0 = row0, None
            j = None if self._linear else _suspect(bd, mr.n_guards, h)
            hit = None
            if j is None:
                span, c_end = _BATCH * h, c * G[_BATCH]
            else:
                ca = c * G[j]
                hit = _exit_modal(mr, ca, bd[j:j + 2].tolist(), h, fresh and j == 0)
                span, c_end = ((j + 1) * h, c * G[j + 1]) if hit is None else (j * h + hit[0], None)
            # (max: a root within rounding of a sub-step's start may be accepted a hair before it)
            k_new = max(k, min(count, int(math.floor((t_now + span) / dt_out * (1 + 1e-14)))))
            starts.append(t_now)
            regions.append(r)
            coords.append(c)
            k_done.append(k_new)
            beyond = (not np.abs(bd[:, 0]).max() <= bound) if far is None else (
                far[r] < np.inf and not bd[:, 2].max() <= far[r])
            if beyond and k_new > k:  # rare (divergence): check this batch's outputs now
                rows = mr.outputs(np.arange(k + 1, k_new + 1) * dt_out - t_now, c)
                stop = not np.all(np.abs(rows[:, IB]) <= bound)
            k = k_new
            if stop:
                break
            if hit is not None:
                if t_now + span <= t_end:  # switches after the last output do not count
                    switches.append(t_now + span)
                c = mr.to[hit[1]] @ (ca * np.exp(mr.lam * hit[0]))
                r = hit[1]
                mr, G = md[r], md[r].scan(h)
            else:
                c = c_end
            t_now, fresh = t_now + span, hit is not None
        # outputs: output i (1-based) lies in the batch b with k_done[b-1] < i <= k_done[b]
        ks = np.asarray(k_done)
        owner = np.repeat(np.arange(len(ks)), np.diff(ks, prepend=0))
        out = np.empty((k, self.n + 3))
        tau = np.arange(1, k + 1) * dt_out - np.asarray(starts)[owner]
        C, R = np.asarray(coords), np.asarray(regions)[owner]
        for reg in set(regions):
            sel = R == reg
            out[sel] = md[reg].outputs(tau[sel], C[owner[sel]])
        n_sw = len(switches)
        big = np.flatnonzero(~(np.abs(out[:, IB]) <= bound))
        if big.size:  # stop at the first output beyond the bound, count the switches before its batch
            out = out[:big[0] + 1]
            n_sw = int(np.searchsorted(switches, starts[owner[big[0]]], side="right"))
        return out, r, n_sw

    def _first_suspect(self, r, y0, Y, h):
        """Index j of the first sub-step (from ``Y[j-1]`` or y0 to ``Y[j]``) that may hold a crossing.

        Flags a sub-step whose end lies outside region r, or one containing a
        turning point of ``beta`` (sign change of ``beta_dot``) close enough
        to an edge for a grazing contact.
        """
        if self._linear:
            return None
        lo, hi = self._bounds[r]
        beta, bdot = Y[:, IB], Y[:, IBD]
        out = np.flatnonzero((beta < lo) | (beta > hi))
        first = int(out[0]) if out.size else None
        prev = np.empty_like(bdot)
        prev[0], prev[1:] = y0[IBD], bdot[:-1]
        for j in np.flatnonzero(prev * bdot <= 0):
            if first is not None and j >= first:
                break
            reach = (abs(prev[j]) + abs(bdot[j])) * h
            b_prev = y0[IB] if j == 0 else beta[j - 1]
            near = min(b_prev, beta[j]) - lo < reach or hi - max(b_prev, beta[j]) < reach
            if near:
                return int(j)
        return first

    # -- python-control export --------------------------------------------
    def to_nlsys(self, gust: bool = False, name: str | None = None) -> control.NonlinearIOSystem:
        """The plant as a ``control.nlsys`` with the named signals of :func:`aeroctl.lti.to_statespace`.

        Inputs ``hinge_moment`` [N m/m] (and ``gust`` [m/s]); outputs
        ``h, alpha, beta`` and rates; states named after the model.

        Notes
        -----
        python-control integrates this with ``solve_ivp`` and no event
        location: the kink of ``M_fp`` at the gap edges is stepped over, so
        its accuracy near switches is that of the adaptive step control
        (first-order error at each crossing, reduced by tight ``rtol`` /
        ``atol`` or a small ``max_step``). Use :meth:`simulate` or
        :meth:`step` when the switching instants matter.
        """
        n_in = 2 if gust else 1

        def updfcn(t, x, u, params):
            return self.rhs(x, u[0], u[1] if n_in == 2 else 0.0)

        def outfcn(t, x, u, params):
            return np.asarray(x)[:6]

        return control.nlsys(updfcn, outfcn, states=self.model.state_names,
                             inputs=self.model.input_names[:n_in], outputs=list(OUTPUTS),
                             name=name or f"freeplay_{self.model.kind.replace('-', '_')}_U{self.U:g}".replace(".", "p"))


_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
           40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with the [13/13] Pade approximant.

    The standard algorithm (Higham, SIAM J. Matrix Anal. Appl. 26, 2005),
    written with plain matrix products and one linear solve so it stays fast
    for the small matrices here even where a threaded LAPACK makes
    ``scipy.linalg.expm`` slow; agrees with it to rounding.
    """
    norm = float(np.abs(A).sum(axis=0).max())
    s = max(0, math.ceil(math.log2(norm / _THETA13))) if norm > _THETA13 else 0
    A = A / 2.0**s
    b, eye = _PADE13, np.eye(A.shape[0])
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * eye
    R = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    return R


def _sampler(name, value, n_t):
    """``f(k, t, x) -> float`` for a None / constant / per-sample array / callable input."""
    if value is None:
        return lambda k, t, x: 0.0
    if callable(value):
        return lambda k, t, x: check_finite(f"{name}(t, x)", value(t, x))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        c = check_finite(name, float(arr))
        return lambda k, t, x: c
    if arr.shape != (n_t,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite with one value per output time ({n_t}), got shape {arr.shape}")
    return lambda k, t, x: float(arr[k])


def _hermite_first_root(g0, d0, g1, d1):
    """First root in (0, 1] of the cubic Hermite ``p`` with ``p(0)=g0 >= 0, p'(0)=d0, p(1)=g1, p'(1)=d1``.

    Returns ``(s_root, s_end)``: the root and the end of the monotone piece
    that contains it (``p(s_end) < 0``), or None if ``p >= 0`` on (0, 1].
    """
    c = -3 * g0 - 2 * d0 + 3 * g1 - d1
    d = 2 * g0 + d0 - 2 * g1 + d1

    def p(s):
        return g0 + s * (d0 + s * (c + s * d))

    knots = [0.0] + sorted(_stationary_points(d0, c, d)) + [1.0]
    for a, b in zip(knots[:-1], knots[1:]):
        pb = g1 if b == 1.0 else p(b)
        if pb < 0:  # root in (a, b]: p(a) >= 0 > p(b), p monotone; Newton with bisection fallback
            end, s = b, a + (b - a) * p(a) / (p(a) - pb) if p(a) != pb else 0.5 * (a + b)
            for _ in range(50):
                ps = p(s)
                if ps < 0:
                    b = s
                else:
                    a = s
                slope = d0 + s * (2 * c + 3 * s * d)
                new = s - ps / slope if slope != 0 else 0.5 * (a + b)
                if not a < new < b:
                    new = 0.5 * (a + b)
                if abs(new - s) < 1e-13 or b - a < 1e-13:
                    return new, end
                s = new
            return s, end
    return None


def _suspect(bd, n_guards, h):
    """First sub-step j (from sample j to j+1) that may hold a crossing, or None.

    The rule of :meth:`FreeplayPlant._first_suspect` on a whole scan ``bd``
    (columns ``beta, beta_dot, guards``; a guard is >= 0 inside the region):
    the end lies outside the region, or ``beta_dot`` changes sign within
    ``reach = (|beta_dot_j| + |beta_dot_j+1|) h`` of an edge.
    """
    dist = bd[:, 2] if n_guards == 1 else np.minimum(bd[:, 2], bd[:, 3])
    out = dist[1:] < 0
    first = int(out.argmax())
    if not out[first]:
        first = len(out)
    bdot = bd[:, 1]
    for j in (bdot[:first] * bdot[1:first + 1] <= 0).nonzero()[0].tolist():
        reach = (abs(bdot[j]) + abs(bdot[j + 1])) * h
        if min(dist[j], dist[j + 1]) < reach:
            return j
    return first if first < len(out) else None


def _exit_modal(mr, ca, ends, h, fresh):
    """First exit from region ``mr`` within a sub-step that starts at modal state ``ca``.

    ``ends`` are the scan rows (``beta, beta_dot, guards``) at both ends of
    the sub-step. Same rules as :meth:`FreeplayPlant._exit` /
    :meth:`FreeplayPlant._crossing`, on the exact modal guard function.
    Returns ``(tau, next_region)`` or None.
    """
    best = None
    (_, bd0, *gs0), (_, bd1, *gs1) = ends
    for i, (_, s, nxt) in enumerate(mr.guards):
        g0, d0, g1, d1 = gs0[i], s * bd0, gs1[i], s * bd1
        on_surface = fresh or (g0 <= 0 and d0 >= 0)
        g0 = 0.0 if on_surface else max(g0, 0.0)
        if min(g0, g1) > h * (abs(d0) + abs(d1)) + abs(g1 - g0):
            continue
        root = _cubic_bracket(g0, h * d0, g1, h * d1)
        if root is None:
            continue
        s_root, s_end = root
        W = mr.guard_rows[i] * ca  # g, g', g'' at tau: Re(W @ exp(lam tau))
        top = h
        if g1 >= 0:  # grazing contact predicted by the cubic: confirm on the exact solution
            top = s_end * h
            if (W[0] @ np.exp(mr.lam * top)).real >= 0:
                continue
        tau = _locate_modal(W, mr.lam, mr.rho, top, s_root * h, h)
        if best is None or tau < best[0]:
            best = (tau, nxt)
    return best


def _cubic_bracket(g0, d0, g1, d1):
    """:func:`_hermite_first_root` with a fast path for a cubic monotone on (0, 1).

    Then the root exists iff ``g1 < 0`` and is refined by three Newton steps
    on the cubic from the secant guess (the cubic's own accuracy, ~(omega
    h)^4, is plenty: the exact Newton iteration takes over).
    """
    c = -3 * g0 - 2 * d0 + 3 * g1 - d1
    d = 2 * g0 + d0 - 2 * g1 + d1
    if _stationary_points(d0, c, d):
        return _hermite_first_root(g0, d0, g1, d1)
    if g1 >= 0:
        return None
    s = g0 / (g0 - g1)
    for _ in range(3):
        slope = d0 + s * (2 * c + 3 * s * d)
        if slope == 0:
            break
        new = s - (g0 + s * (d0 + s * (c + s * d))) / slope
        if not 0.0 < new < 1.0:
            break
        s = new
    return s, 1.0


def _locate_modal(W, lam, rho, hi, tau, h):
    """Root in ``[0, hi]`` of ``g(tau) = Re(W[0] @ exp(lam tau))``, ``g(0) >= 0 > g(hi)``.

    Safeguarded Newton iteration with the exact derivatives (rows 1, 2 of
    ``W``). A step is accepted once its own predicted error ``|g''|
    delta^2 / (2 |g'|)`` is below ``eps / rho`` (the state then moves by
    less than rounding), so the crossing time is exact to rounding.
    """
    lo = 0.0
    tau = tau if lo < tau <= hi else 0.5 * (lo + hi)
    tol = 2 * _EPS / rho
    for _ in range(100):
        val, der, curv = (W @ np.exp(lam * tau)).real.tolist()
        if val < 0:
            hi = tau
        else:
            lo = tau
        new = math.inf
        if der != 0:
            delta = -val / der
            new = tau + delta
            if abs(curv / der) * delta * delta <= tol and lo - abs(delta) <= new <= hi + abs(delta):
                return new
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if hi - lo <= 4 * _EPS * h:
            return tau
        tau = new
    return tau


def _stationary_points(b, c, d):
    """Roots in (0, 1) of ``b + 2 c s + 3 d s^2``."""
    if abs(d) < 1e-300:
        return [-b / (2 * c)] if c != 0 and 0 < -b / (2 * c) < 1 else []
    disc = 4 * c * c - 12 * d * b
    if disc < 0:
        return []
    q = math.sqrt(disc)
    return [s for s in ((-2 * c - q) / (6 * d), (-2 * c + q) / (6 * d)) if 0 < s < 1]


def _locate(g, Z, znorm, lo, hi, tau, h):
    """Root of the exact ``g(tau) -> (value, derivative, state)`` in ``[lo, hi]``, ``g(hi) < 0``.

    Safeguarded Newton iteration (bisection when a step leaves the bracket).
    Once the Newton correction ``delta`` is tiny (``|delta| ||Z|| <= 1e-5``)
    the state is carried to the root by the Taylor series of the exact
    solution to second order, whose remainder is below rounding; the crossing
    time is then accurate to a few ulps.
    """
    tau = tau if lo < tau <= hi else 0.5 * (lo + hi)
    for _ in range(100):
        val, der, y = g(tau)
        if val < 0:
            hi = tau
        else:
            lo = tau
        delta = -val / der if der != 0 else math.inf
        if abs(delta) * znorm <= 1e-5 and lo - abs(delta) <= tau + delta <= hi + abs(delta):
            zy = Z @ y
            return tau + delta, y + delta * (zy + 0.5 * delta * (Z @ zy))
        new = tau + delta
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if hi - lo <= 4 * np.finfo(float).eps * h:
            return tau, y
        tau = new
    return tau, y
