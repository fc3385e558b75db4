"""The typical section with flap freeplay (and an optional flap actuator): exact switching plant.

With the flap spring disengaged (``flap_stiffness = 0``) the freeplay
restoring moment ``M_fp(beta)`` (paper Eq. 2) enters the equations of motion
(Eq. 1) exactly like a hinge moment: the model's hinge-moment column carries
``M_h - M_fp(beta)``, where ``M_h`` is the hinge moment applied at the flap,
the command ``u`` itself or the output of an actuator driven by it. The law
is piecewise linear, so in each of its regions the plant is linear with a
constant offset,

.. math::  \\dot x = A_r x + b_u u - b_h m_r + b_w w,\\qquad
           A_r = A_{free} - k_r\\, b_h e_\\beta^T ,

(``M_fp = k_r beta + m_r``) and is propagated exactly, from crossing to
crossing of the gap edges, by :mod:`aeroctl.freeplay.propagate`.
"""

from __future__ import annotations

import math

import control
import numpy as np

from aeroctl._validate import check_choice, check_finite, check_positive
from aeroctl.freeplay._inputs import check_actuator, sampler
from aeroctl.freeplay._regions import ExpmRegions, ModalRegions, modal_forms, sub_step
from aeroctl.freeplay.export import to_nlsys
from aeroctl.freeplay.hinge import ABOVE, BELOW, IB, INSIDE, FreeplayHinge
from aeroctl.freeplay.propagate import propagate
from aeroctl.freeplay.response import FreeplayResponse
from aeroctl.model import AeroelasticModel

__all__ = ["FreeplayPlant", "edge_initial_state"]

BACKENDS = ("auto", "expm", "modal")


def edge_initial_state(model: AeroelasticModel, hinge: FreeplayHinge, edge: str = "upper",
                       n_actuator: int = 0) -> np.ndarray:
    """The paper's initial condition: flap at rest at one edge of the gap, all else zero.

    Parameters
    ----------
    model : AeroelasticModel
        Gives the number of states.
    hinge : FreeplayHinge
        The gap.
    edge : {"upper", "lower"}
        ``beta = delta_hi`` or ``beta = delta_lo`` [rad].
    n_actuator : int
        Number of actuator states appended (at zero) [-]; see
        :meth:`FreeplayPlant.edge_initial_state`.

    Returns
    -------
    ndarray
        State vector ``(h, alpha, beta, rates, aero states, actuator states)`` [SI].
    """
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    if not isinstance(hinge, FreeplayHinge):
        raise TypeError(f"hinge must be a FreeplayHinge, got {type(hinge).__name__}")
    check_choice("edge", edge, ("upper", "lower"))
    x0 = np.zeros(len(model.state_names) + int(n_actuator))
    x0[IB] = hinge.delta_hi if edge == "upper" else hinge.delta_lo
    return x0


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
        A zero gap (``FreeplayHinge.linear()`` or ``symmetric(0.0)``) gives
        the linear plant, flap spring engaged, through the same class.
    actuator : control.StateSpace, optional
        Continuous SISO flap actuator from the hinge-moment command [N m/m]
        to the hinge moment applied at the flap [N m/m], e.g. a servo
        ``1/(tau s + 1)``. Its states are appended to the plant state
        (named ``servo_0, servo_1, ..``); the command ``u`` of :meth:`step`,
        :meth:`simulate` and :meth:`rhs` is its input. The freeplay moment
        acts on the flap directly, not through the actuator.
    max_substep : float, optional
        Longest interval [s] between crossing checks (default: 1/64 of the
        shortest period among the regions' oscillatory modes, at most
        1 ms). Crossings are exact; this only bounds how short a grazing
        contact can be and still be seen.
    backend : {"auto", "expm", "modal"}
        Representation of the exact flow: matrix exponentials (any model),
        modal coordinates (well-conditioned models, the ROMs; faster), or
        the modal one where it is well conditioned.

    Attributes
    ----------
    n, n_model : int
        Number of plant states, and of the model's (the rest are the actuator's).
    A_free : ndarray (n, n)
        State matrix with the flap spring released [1/s].
    b_u, b_h, b_w : ndarray (n,)
        Input columns of the command, of a hinge moment acting at the flap
        (where ``-M_fp`` enters) and of the gust:
        ``x' = A_free x + b_u u - b_h M_fp(beta) + b_w w``.
    c_app, d_app : ndarray (n,), float
        Applied hinge moment ``c_app x + d_app u`` [N m/m].
    K_beta : float
        Hinge spring stiffness [N m/rad per m].
    """

    def __init__(self, model: AeroelasticModel, U: float, hinge: FreeplayHinge, actuator=None,
                 max_substep: float | None = None, backend: str = "auto"):
        if not isinstance(model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
        if not isinstance(hinge, FreeplayHinge):
            raise TypeError(f"hinge must be a FreeplayHinge, got {type(hinge).__name__}")
        if model.section.flap_locked:
            raise ValueError("the section's flap is locked (2-DOF): there is no flap hinge for freeplay")
        check_choice("backend", backend, BACKENDS)
        self.U = check_positive("U", U)
        self.model = model if model.flap_stiffness == 0.0 else model.with_(flap_stiffness=0.0)
        self.hinge = hinge
        self.actuator = check_actuator(actuator)
        self.K_beta = float(model.section.K_beta)
        A, B = self.model.state_matrices(self.U)
        n_m, n_a = A.shape[0], 0 if actuator is None else actuator.nstates
        self.n_model, self.n = n_m, n_m + n_a
        n = self.n
        # x' = A_free x + b_u u - b_h M_fp(beta) + b_w w ; applied hinge moment = c_app x + d_app u
        self.A_free = np.zeros((n, n))
        self.A_free[:n_m, :n_m] = A
        self.b_h, self.b_w, self.b_u = np.zeros(n), np.zeros(n), np.zeros(n)
        self.b_h[:n_m], self.b_w[:n_m] = B[:, 0], B[:, 1]
        self.c_app, self.d_app = np.zeros(n), 1.0
        if actuator is None:
            self.b_u[:] = self.b_h
        else:
            Aa, Ba, Ca, Da = (np.asarray(M, dtype=float) for M in (actuator.A, actuator.B, actuator.C, actuator.D))
            self.A_free[n_m:, n_m:] = Aa
            self.A_free[:n_m, n_m:] = np.outer(B[:, 0], Ca[0])
            self.b_u[:n_m], self.b_u[n_m:] = B[:, 0] * Da[0, 0], Ba[:, 0]
            self.c_app[n_m:], self.d_app = Ca[0], float(Da[0, 0])
        self._pieces = hinge.pieces(self.K_beta)
        self._Z = [self._augmented(k, m) for k, m in self._pieces]
        forms = None if backend == "expm" else modal_forms(self._Z)
        if backend == "modal" and forms is None:
            raise ValueError("backend='modal' needs well-conditioned eigenvectors in every region; "
                             "use 'expm' or 'auto' for this model")
        self._guards_all = [self._guards(r) for r in (BELOW, INSIDE, ABOVE)]
        self._lam = [f[0] for f in forms] if forms else [np.linalg.eigvals(Z) for Z in self._Z]
        self._expm_regions = None
        self._regions = self._expm if forms is None else ModalRegions(self._Z, self._guards_all,
                                                                       hinge.is_linear, forms)
        if max_substep is None:  # the eigenvalues of Z_r are those of A_r and three zeros
            w = max(float(np.abs(lam.imag).max()) for lam in self._lam)
            max_substep = min(1e-3, 2 * math.pi / max(w, 1.0) / 64)
        self.max_substep = check_positive("max_substep", max_substep)

    # -- description -------------------------------------------------------
    @property
    def _expm(self) -> ExpmRegions:
        """The matrix-exponential representation (built on first use; also serves :meth:`transition`)."""
        if self._expm_regions is None:
            self._expm_regions = ExpmRegions(self._Z, self._guards_all, self.hinge.is_linear, self._lam)
        return self._expm_regions

    @property
    def backend(self) -> str:
        """``"modal"`` or ``"expm"``: the representation of the exact flow in use."""
        return "modal" if isinstance(self._regions, ModalRegions) else "expm"

    @property
    def state_names(self) -> list[str]:
        """The model's state names, then the actuator's (``servo_0, ..``)."""
        return self.model.state_names + [f"servo_{i}" for i in range(self.n - self.n_model)]

    def state_matrix(self, region: int) -> np.ndarray:
        """State matrix ``A_r`` [1/s] of one region of the hinge law.

        Parameters
        ----------
        region : int
            0 below the gap, 1 inside, 2 above.
        """
        check_choice("region", region, (BELOW, INSIDE, ABOVE))
        return self._Z[region][:self.n, :self.n].copy()

    def _augmented(self, k: float, m: float) -> np.ndarray:
        """``Z_r = [[A_r, G_r], [0, 0]]`` acting on ``(x, u, w, 1)``."""
        n = self.n
        Z = np.zeros((n + 3, n + 3))
        Z[:n, :n] = self.A_free
        Z[:n, IB] -= k * self.b_h
        Z[:n, n], Z[:n, n + 1], Z[:n, n + 2] = self.b_u, self.b_w, -m * self.b_h
        return Z

    def _guards(self, r: int):
        """``(edge, sign, next_region)``: inside region r, ``sign * (beta - edge) >= 0``."""
        lo, hi = self.hinge.delta_lo, self.hinge.delta_hi
        if r == BELOW:
            return ((lo, -1.0, INSIDE),)
        if r == ABOVE:
            return ((hi, 1.0, INSIDE),)
        return ((lo, 1.0, BELOW), (hi, -1.0, ABOVE))

    def rhs(self, x, u: float = 0.0, w: float = 0.0) -> np.ndarray:
        """Right-hand side ``x' = A_free x + b_u u - b_h M_fp(beta) + b_w w`` [SI/s] (Eqs. 1, 2).

        Parameters
        ----------
        x : array_like (n,)
            State [SI].
        u : float
            Hinge-moment command [N m/m] (the actuator input if there is one).
        w : float
            Gust velocity [m/s].
        """
        x = np.asarray(x, dtype=float)
        beta = float(x[IB])
        k_r, m_r = self._pieces[self.hinge.region(beta)]  # Eq. (2) in the region of beta
        return self.A_free @ x + self.b_u * u - self.b_h * (k_r * beta + m_r) + self.b_w * w

    def region_of(self, x) -> int:
        """Region (0 below, 1 inside, 2 above) of a state; an edge counts as inside (see
        :meth:`FreeplayHinge.region` for a zero gap).

        Parameters
        ----------
        x : array_like (n,)
            State [SI].
        """
        return self.hinge.region(float(x[IB]))

    def applied_moment(self, x, u):
        """Hinge moment applied at the flap [N m/m]: the actuator's output, or ``u`` without one.

        Parameters
        ----------
        x : array_like (n,) or (n, n_t)
            State(s) [SI].
        u : float or array_like (n_t,)
            Hinge-moment command(s) [N m/m].
        """
        return self.c_app @ np.asarray(x, dtype=float) + self.d_app * np.asarray(u, dtype=float)

    def edge_initial_state(self, edge: str = "upper") -> np.ndarray:
        """:func:`edge_initial_state` of this plant (actuator states at zero).

        Parameters
        ----------
        edge : {"upper", "lower"}
            Flap at rest on ``delta_hi`` or ``delta_lo`` [rad].
        """
        return edge_initial_state(self.model, self.hinge, edge, self.n - self.n_model)

    # -- exact propagation -------------------------------------------------
    def _augment(self, x, u, w):
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"state must have shape ({self.n},) (states {', '.join(self.state_names)}), "
                             f"got {x.shape}")
        return np.concatenate([x, [float(u), float(w), 1.0]])

    def step(self, x, u: float = 0.0, w_gust: float = 0.0, dt: float = 1e-3) -> np.ndarray:
        """Exact state after ``dt`` with the command and the gust held (zero-order hold).

        Crossings of the gap edges inside the interval are located and the
        region switched there (Eqs. 1, 2). Matrix exponentials are cached per
        region and ``dt``, so calling this at a fixed rate is cheap (single
        intervals always use the matrix-exponential representation: no
        change of coordinates in and out).

        Parameters
        ----------
        x : array_like (n,)
            State [SI].
        u : float
            Hinge-moment command [N m/m].
        w_gust : float
            Gust velocity [m/s].
        dt : float
            Interval [s].
        """
        dt = dt if isinstance(dt, float) and 0.0 < dt < math.inf else check_positive("dt", dt)  # fast path: a float
        u = u if isinstance(u, float) and math.isfinite(u) else check_finite("u", u)
        w_gust = w_gust if isinstance(w_gust, float) and math.isfinite(w_gust) else check_finite("w_gust", w_gust)
        y = self._augment(x, u, w_gust)
        _, h = sub_step(dt, self.max_substep)
        run = propagate(self._expm, y, self.region_of(y), dt, 1, h)  # one interval: cached expm(Z dt)
        return run.out[0, :self.n].copy()

    def transition(self, x0, T: float):
        """Free response over ``T`` [s] and its state-transition matrix.

        Returns ``(x(T), Phi)`` with ``Phi = d x(T) / d x0``: the product of
        the regions' matrix exponentials between the switches (the law is
        continuous, so the saltation matrices are the identity). Over one
        period of a limit cycle ``Phi`` is the monodromy matrix.

        Parameters
        ----------
        x0 : array_like (n,)
            Initial state [SI].
        T : float
            Duration [s].
        """
        x_end, regions, times = self.switching_sequence(x0, T)
        Phi, edges = np.eye(self.n), np.r_[0.0, times, T]
        for r, t_a, t_b in zip(regions, edges[:-1], edges[1:]):
            if t_b > t_a:
                Phi = self._expm.expm(r, t_b - t_a)[:self.n, :self.n] @ Phi
        return x_end, Phi

    def switching_sequence(self, x0, T: float):
        """Free response over ``T`` [s] with the regions it passes through and the switching times.

        Returns ``(x(T), regions, times)``: ``regions[0]`` is the region of
        ``x0`` (an edge counts as inside), ``regions[i]`` the one entered at
        ``times[i-1]`` [s], crossings located to rounding.

        Parameters
        ----------
        x0 : array_like (n,)
            Initial state [SI].
        T : float
            Duration [s].
        """
        T = check_positive("T", T)
        y = self._augment(x0, 0.0, 0.0)
        r = self.region_of(y)
        run = propagate(self._regions, y, r, T, 1, sub_step(T, self.max_substep)[1])
        regions = (r,) + tuple(int(r_new) for _, r_new in run.switches)
        return run.out[0, :self.n].copy(), regions, np.array([t for t, _ in run.switches], dtype=float)

    def simulate(self, x0, t_end: float, dt_out: float = 5e-3, u=None, gust=None,
                 beta_bound: float | None = None) -> FreeplayResponse:
        """Exact switching simulation from ``x0`` to ``t_end``, sampled every ``dt_out``.

        Parameters
        ----------
        x0 : array_like (n,)
            Initial state [SI] (see :meth:`edge_initial_state`).
        t_end, dt_out : float
            Final time and output interval [s].
        u, gust : None, float, array or callable, optional
            Hinge-moment command [N m/m] and gust [m/s], held constant over
            each output interval (zero-order hold): a constant, an array with
            one value per output time, or ``f(t, x) -> float`` called at each
            output time (a sampled controller).
        beta_bound : float, optional
            Stop early (``diverged=True``) once ``|beta|`` exceeds this [rad].

        Returns
        -------
        FreeplayResponse
            With ``U`` and ``hinge`` set; ``u`` is the applied hinge moment
            and, with an actuator, ``u_cmd`` the command.
        """
        t_end, dt_out = check_positive("t_end", t_end), check_positive("dt_out", dt_out)
        n_t = int(math.floor(t_end / dt_out + 1e-9)) + 1
        t = np.arange(n_t) * dt_out
        u_of, w_of = sampler("u", u, n_t), sampler("gust", gust, n_t)
        constant = not (callable(u) or callable(gust) or np.ndim(u) or np.ndim(gust))
        bound = math.inf if beta_bound is None else check_positive("beta_bound", beta_bound)
        _, h = sub_step(dt_out, self.max_substep)
        X, U_, W_ = np.empty((self.n, n_t)), np.zeros(n_t), np.zeros(n_t)
        y = self._augment(x0, 0.0, 0.0)
        r, n_sw, k, diverged = self.region_of(y), 0, 0, False
        X[:, 0] = y[:self.n]
        if constant:  # event-driven from crossing to crossing over the whole run
            y[self.n], y[self.n + 1] = u_of(0, 0.0, y), w_of(0, 0.0, y)
            U_[:], W_[:] = y[self.n], y[self.n + 1]
            run = propagate(self._regions, y, r, dt_out, n_t - 1, h, bound)
            k, n_sw = len(run.out), len(run.switches)
            X[:, 1:k + 1] = run.out[:, :self.n].T
            diverged = k < n_t - 1 or (k > 0 and abs(run.out[-1, IB]) > bound)
        while not constant and k < n_t - 1:
            U_[k], W_[k] = u_of(k, t[k], y[:self.n]), w_of(k, t[k], y[:self.n])
            y[self.n], y[self.n + 1] = U_[k], W_[k]
            run = propagate(self._expm, y, r, dt_out, 1, h)
            y, r, n_sw = run.out[0], run.region, n_sw + len(run.switches)
            k += 1
            X[:, k] = y[:self.n]
            U_[k], W_[k] = U_[k - 1], W_[k - 1]
            if abs(y[IB]) > bound or not np.all(np.isfinite(y)):
                diverged = True
                break
        X, U_ = X[:, :k + 1], U_[:k + 1]
        act = self.actuator is not None
        return FreeplayResponse(t=t[:k + 1], x=X, u=self.applied_moment(X, U_) if act else U_, w=W_[:k + 1],
                                freeplay_moment=self.hinge.moment(X[IB], self.K_beta),
                                state_names=self.state_names, n_switches=n_sw, diverged=diverged,
                                U=self.U, hinge=self.hinge, u_cmd=U_ if act else None)

    # -- python-control export --------------------------------------------
    def to_nlsys(self, gust: bool = False, name: str | None = None) -> control.NonlinearIOSystem:
        """The plant as a ``control.nlsys``: :func:`aeroctl.freeplay.export.to_nlsys` of this plant.

        Parameters
        ----------
        gust : bool
            Add the second input ``gust`` [m/s].
        name : str, optional
            System name (default from the model kind and ``U``).
        """
        return to_nlsys(self, gust, name)
