"""The NMPC's optimal-control problem and its solvers (CasADi), every solve checked.

Multiple shooting over ``H`` periods of the prediction model
(:class:`aeroctl.controllers.nmpc_model.PredictionModel`), decision
variables ordered stage-wise ``(x_0, u_0, x_1, u_1, ..., x_H)`` so the
structure-exploiting interior-point solver ``fatrop`` detects the stages::

    min  sum_k x_k' Q x_k + r u_k^2 + x_H' P x_H
    s.t. x_0 = x_init,  x_{k+1} = F(x_k, u_k),  |u_k| <= u_max,  |beta_k| <= beta_max (k >= 1, optional)

Solvers (:data:`SOLVERS`): ``fatrop``, ``ipopt``, ``sqpmethod`` with the
``qrqp`` active-set QP (``sqp-qrqp``) or OSQP (``sqp-osqp``). Primal values
*and multipliers* of the last accepted solution, shifted by one stage, warm
start the next solve; the warm-start states are re-simulated from the new
initial state under the shifted commands, so the guess satisfies the dynamics.
:meth:`ShootingProblem.solve` accepts a result only if the solver reports
success at its own tolerance (IPOPT's "acceptable" exit is refused), the
values are finite, the input bounds and the dynamics hold to tolerance;
anything else is returned as a failure and never used, not even as a warm
start. Optional just-in-time compilation of the problem's functions
(``codegen=True``) needs a C compiler; without one the
interpreted solver is built, with a warning.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from aeroctl._validate import check_choice, check_int, check_positive
from aeroctl.controllers.nmpc_model import PredictionModel
from aeroctl.freeplay import IB

_JIT_COUNT = itertools.count()

__all__ = ["SOLVERS", "DEFAULT_SOLVER", "SolveResult", "ShootingProblem", "compiler_available"]

#: Solvers offered (the CasADi plugins shipped with the wheel).
SOLVERS = ("fatrop", "ipopt", "sqp-qrqp", "sqp-osqp")
#: Default solver (fastest real-time solver of ``benchmarks/bench_nmpc.py``).
DEFAULT_SOLVER = "fatrop"
#: KKT tolerance of fatrop [-]: one interior-point iteration per sample in the median; the first move agrees
#: with a 1e-9 solve to 2e-5 N m/m in the median and 4e-3 N m/m at worst over an LCO suppression (designs/nmpc.md).
FATROP_TOL = 1e-4
#: Accepted violation of the dynamics (max over stages, relative to the state scale) and of the input bound.
DYNAMICS_TOL, BOUND_TOL = 1e-6, 1e-6


def compiler_available() -> str | None:
    """Path of a C compiler on ``PATH`` (``gcc``, ``cc`` or ``clang``), or None."""
    for name in ("gcc", "cc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class SolveResult:
    """One solve of the optimal-control problem.

    Attributes
    ----------
    success : bool
        Accepted (solver success, finite, bounds and dynamics within tolerance).
    status : str
        The solver's return status, or the reason the result was refused.
    u : ndarray or None
        Planned commands ``u_0 .. u_{H-1}`` [N m/m] (None on failure).
    x : ndarray or None
        Planned states ``x_0 .. x_H`` (rows) [SI] (None on failure).
    iterations : int
        Solver iterations.
    time_s : float
        Wall time of the solve [s].
    cpu_s : float
        CPU time of the solving thread [s] (insensitive to other processes
        sharing the core).
    """

    success: bool
    status: str
    u: np.ndarray | None
    x: np.ndarray | None
    iterations: int
    time_s: float
    cpu_s: float = float("nan")


def _solver_options(solver: str, max_iter: int) -> tuple[str, dict]:
    quiet = {"print_time": False}
    if solver == "ipopt":
        return "ipopt", {**quiet, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": max_iter,
                         "ipopt.tol": 1e-8, "ipopt.warm_start_init_point": "yes",
                         "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                         "ipopt.mu_init": 1e-5}
    if solver == "fatrop":
        return "fatrop", {**quiet, "structure_detection": "auto", "fatrop.print_level": 0,
                          "fatrop.max_iter": max_iter, "fatrop.tol": FATROP_TOL, "fatrop.mu_init": 1e-5}
    qp = solver.split("-", 1)[1]
    qp_opts = {"error_on_fail": False}
    qp_opts.update({"print_iter": False, "print_header": False} if qp == "qrqp" else
                   {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 4000}})
    # the softplus curvature times the multipliers can make the Lagrangian Hessian indefinite: clip its eigenvalues
    return "sqpmethod", {**quiet, "qpsol": qp, "qpsol_options": qp_opts, "max_iter": max_iter,
                         "convexify_strategy": "eigen-clip",
                         "print_header": False, "print_iteration": False, "print_status": False,
                         "tol_pr": 1e-9, "tol_du": 1e-9, "error_on_fail": False}


class ShootingProblem:
    """The NMPC's nonlinear program, built once, solved from a new initial state every sample.

    Parameters
    ----------
    prediction : PredictionModel
        Discrete prediction model.
    horizon : int
        Number of periods ``H`` [-], >= 1.
    Q, P : ndarray
        Stage and terminal state weights (n x n, symmetric PSD) [1/SI^2].
    r : float
        Weight on the command [1/(N m/m)^2], > 0.
    hinge_limit : float
        ``|u_k| <= hinge_limit`` [N m/m], > 0.
    solver : str
        One of :data:`SOLVERS`.
    max_iter : int
        Iteration limit of the solver [-], >= 1.
    beta_limit : float or None
        Optional state bound ``|beta_k| <= beta_limit`` for ``k >= 1`` [rad].
    codegen : bool
        Just-in-time compile the problem's functions (needs a C compiler;
        degrades to the interpreted solver with a warning).
    """

    def __init__(self, prediction: PredictionModel, horizon: int, Q, P, r: float, hinge_limit: float,
                 solver: str = DEFAULT_SOLVER, max_iter: int = 50, beta_limit: float | None = None,
                 codegen: bool = False):
        if not isinstance(prediction, PredictionModel):
            raise TypeError(f"prediction must be a PredictionModel, got {type(prediction).__name__}")
        self.solver_name = check_choice("solver", solver, SOLVERS)
        self.horizon = H = check_int("horizon", horizon, 1, 1000)
        self.hinge_limit = check_positive("hinge_limit", hinge_limit)
        self.max_iter = check_int("max_iter", max_iter, 1)
        self.beta_limit = None if beta_limit is None else check_positive("beta_limit", beta_limit)
        self.prediction = prediction
        n = self.n = prediction.n
        Q, P = (np.asarray(M, dtype=float) for M in (Q, P))
        r = check_positive("r", r)
        x_init = ca.SX.sym("x_init", n)
        X = [ca.SX.sym(f"x{k}", n) for k in range(H + 1)]
        Uk = [ca.SX.sym(f"u{k}") for k in range(H)]
        w, g, cost = [], [], 0
        for k in range(H):
            w += [X[k], Uk[k]]
            if k == 0:
                g.append(X[0] - x_init)
            g.append(X[k + 1] - prediction.F(X[k], Uk[k]))
            cost += ca.bilin(ca.DM(Q), X[k], X[k]) + r * Uk[k] ** 2
        w.append(X[H])
        cost += ca.bilin(ca.DM(P), X[H], X[H])
        nlp = {"x": ca.vertcat(*w), "p": x_init, "f": cost, "g": ca.vertcat(*g)}
        plugin, opts = _solver_options(self.solver_name, self.max_iter)
        if plugin == "fatrop":
            opts["equality"] = [True] * (n * (H + 1))
        self.codegen = False
        if codegen:
            if compiler_available() is None:
                warnings.warn("codegen requested but no C compiler (gcc, cc, clang) is on PATH; "
                              "using the interpreted solver", RuntimeWarning, stacklevel=2)
            else:
                # objects go to the system's temporary folder; CasADi writes the C source into the working
                # directory whatever it is told, so it gets a known name and is moved there too (where
                # CasADi's own clean-up removes it when the solver is unloaded)
                name = f"aeroctl_nmpc_jit_{os.getpid()}_{next(_JIT_COUNT)}"
                jit_options = {"flags": ["-O2"], "verbose": False, "directory": tempfile.gettempdir() + os.sep}
                jit = {**opts, "jit": True, "compiler": "shell", "jit_options": jit_options, "jit_name": name,
                       "jit_temp_suffix": False}
                try:
                    self._solver = ca.nlpsol("nmpc", plugin, nlp, jit)
                    self.codegen = True
                except RuntimeError as exc:
                    warnings.warn(f"codegen failed ({str(exc).splitlines()[0][:120]}); using the interpreted "
                                  "solver", RuntimeWarning, stacklevel=2)
                finally:
                    with contextlib.suppress(FileNotFoundError):
                        os.replace(f"{name}.c", os.path.join(tempfile.gettempdir(), f"{name}.c"))
        if not self.codegen:
            self._solver = ca.nlpsol("nmpc", plugin, nlp, opts)
        nz = nlp["x"].shape[0]
        self._iu = np.array([k * (n + 1) + n for k in range(H)])
        self._ix = np.array([[k * (n + 1) + i for i in range(n)] for k in range(H + 1)])
        self.lbx, self.ubx = np.full(nz, -np.inf), np.full(nz, np.inf)
        self.lbx[self._iu], self.ubx[self._iu] = -self.hinge_limit, self.hinge_limit
        if self.beta_limit is not None:
            self.lbx[self._ix[1:, IB]], self.ubx[self._ix[1:, IB]] = -self.beta_limit, self.beta_limit
        self.ng = n * (H + 1)
        #: ``X = rollout(x_init, u_1..u_H)``: the states the planned commands give (warm start of the states).
        self._rollout = prediction.F.mapaccum(H)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start."""
        nz = len(self.lbx)
        self._z, self._lam_x, self._lam_g = np.zeros(nz), np.zeros(nz), np.zeros(self.ng)

    @staticmethod
    def _shift(v: np.ndarray, block: int) -> np.ndarray:
        """Drop the first stage of a stage-wise vector (``block`` entries per stage) and repeat the last."""
        return np.concatenate([v[block:], v[len(v) - block:]])

    def solve(self, x_init) -> SolveResult:
        """Solve from ``x_init`` [SI]; on success the shifted solution warm-starts the next solve.

        Parameters
        ----------
        x_init : array_like (n,)
            State at the first planned command [SI].
        """
        t0, c0 = time.perf_counter(), time.thread_time()
        # states of the warm start re-simulated from the new initial state under the shifted commands, so the
        # initial guess satisfies the dynamics however far the estimate moved
        x_init = np.asarray(x_init, dtype=float)
        X = np.asarray(self._rollout(x_init, self._z[self._iu][None, :]))
        if not (np.all(np.isfinite(x_init)) and np.all(np.isfinite(X))):  # a solver can stall on these
            return SolveResult(False, "non-finite initial state or warm start (a diverged estimate)", None, None,
                               0, time.perf_counter() - t0, time.thread_time() - c0)
        self._z[self._ix[0]], self._z[self._ix[1:].T] = x_init, X
        try:
            sol = self._solver(x0=self._z, lam_x0=self._lam_x, lam_g0=self._lam_g, p=x_init, lbx=self.lbx,
                               ubx=self.ubx, lbg=0.0, ubg=0.0)
        except RuntimeError as exc:  # CasADi reports a solver's internal error this way
            return SolveResult(False, f"solver error: {str(exc).splitlines()[-1][:160]}", None, None, -1,
                               time.perf_counter() - t0, time.thread_time() - c0)
        elapsed, cpu = time.perf_counter() - t0, time.thread_time() - c0
        stats = self._solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        z = np.asarray(sol["x"]).ravel()
        lam_x, lam_g = np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel()
        reason = self._refuse(stats, z, lam_x, lam_g, np.asarray(sol["g"]).ravel(), x_init)
        if reason:
            return SolveResult(False, f"{status}: {reason}", None, None, iterations, elapsed, cpu)
        n = self.n
        # warm start of the next solve: everything shifted one stage (stage block n + 1, last block n)
        self._z = self._shift(z, n + 1)
        self._lam_x = self._shift(lam_x, n + 1)
        self._lam_g = self._shift(lam_g, n)
        return SolveResult(True, status, z[self._iu].copy(), z[self._ix].copy(), iterations, elapsed, cpu)

    def _refuse(self, stats, z, lam_x, lam_g, g, x_init) -> str:
        """Why a solution is refused ('' if accepted)."""
        if not stats.get("success", False):
            return "solver reported failure"
        if "acceptable" in str(stats.get("return_status", "")).lower():  # IPOPT's looser second tolerance
            return "converged only to the acceptable tolerance"
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(lam_x)) and np.all(np.isfinite(lam_g))):
            return "non-finite values"
        u = z[self._iu]
        if np.max(np.abs(u)) > self.hinge_limit * (1 + BOUND_TOL):
            return f"hinge-moment bound violated by {np.max(np.abs(u)) - self.hinge_limit:.2e} N m/m"
        scale = 1.0 + np.max(np.abs(np.asarray(x_init, dtype=float)))
        if np.max(np.abs(g)) > DYNAMICS_TOL * scale:
            return f"dynamics violated by {np.max(np.abs(g)):.2e}"
        return ""
