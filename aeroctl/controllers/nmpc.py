"""Nonlinear model-predictive flap control over the freeplay plant (CasADi), as a rig would run it.

:class:`FreeplayNMPC` is a policy of :func:`aeroctl.simulate.simulate_loop`.
Every sample ``k`` it

1. estimates the prediction state from the loop's sensors (``h, alpha,
   beta``, sampled, noisy) with an EKF or an MHE
   (:mod:`aeroctl.controllers.estimators`) fed the hinge-moment command that
   acts on the servo; with ``estimator="none"`` it reads the full state (the
   ideal-information benchmark; the plant must then be the prediction model);
2. predicts the state ``d`` samples ahead through the commands already in the
   loop's delay line (computation delay): the new command acts from
   ``t_{k+d}``;
3. solves the optimal-control problem (:mod:`aeroctl.controllers.nmpc_solver`:
   multiple shooting on the discrete prediction model of
   :mod:`aeroctl.controllers.nmpc_model`, hinge-moment bounds, quadratic cost
   with the discrete LQR terminal weight of the engaged linear plant),
   warm-started with the shifted primal and dual solution of the last
   accepted solve;
4. checks the result (solver status, finiteness, bounds, dynamics) and its
   wall time against the budget (default: the period). A refused or late
   solve is replaced by the **fallback**: the previous accepted plan shifted
   by the samples since it was computed, then, once the plan is used up (or
   before any plan exists), a linear controller (the terminal LQR on the
   estimate, or a :class:`~aeroctl.feedback.FlapController` of the user's
   choice run in parallel so that the switch is bumpless). Failures,
   overruns and fallbacks are counted (:meth:`FreeplayNMPC.statistics`).
"""

from __future__ import annotations

import time
from collections import Counter, deque

import control
import numpy as np

from aeroctl._validate import check_bool, check_choice, check_finite, check_int, check_positive, merge_options
from aeroctl.controllers.estimators import ExtendedKalmanFilter, MovingHorizonEstimator
from aeroctl.controllers.nmpc_model import DEFAULT_SMOOTHING, PredictionModel
from aeroctl.controllers.nmpc_solver import DEFAULT_SOLVER, SOLVERS, ShootingProblem
from aeroctl.flap_controller import FlapController
from aeroctl.freeplay import FreeplayHinge
from aeroctl.loop import DigitalLoop, Servo
from aeroctl.model import AeroelasticModel
from aeroctl.simulate import LinearPolicy

__all__ = ["FreeplayNMPC", "ESTIMATORS", "NMPC_WEIGHTS", "OBSERVE_S"]

#: Estimators of :class:`FreeplayNMPC` ("none": full-state, ideal information).
ESTIMATORS = ("ekf", "mhe", "none")
#: Estimator-only time before the first solve when switching on into a running limit cycle [s].
OBSERVE_S = 0.05
#: Default weights: on ``h/b``, ``alpha``, ``beta``, on the rates times ``b/U`` and on ``(u/u_max)^2`` [-].
NMPC_WEIGHTS = {"h": 1.0, "alpha": 1.0, "beta": 100.0, "rates": 0.05, "u": 1e-3}


#: Weights that must be > 0 (the rest must be >= 0): the hinge-moment weight keeps the problem well posed.
_POSITIVE_WEIGHTS = ("u",)


def _nmpc_weights(weights) -> dict:
    """:data:`NMPC_WEIGHTS` updated by ``weights``: unknown keys refused, each weight finite and >= 0, ``u`` > 0."""
    out = merge_options("weight", weights, NMPC_WEIGHTS, check=check_finite)
    for key, value in out.items():
        if key in _POSITIVE_WEIGHTS and value <= 0:
            raise ValueError(f"weight[{key!r}] must be > 0 (it weights the hinge-moment command; the terminal "
                             f"LQR's Riccati equation needs it positive), got {value}")
        if value < 0:
            raise ValueError(f"weight[{key!r}] must be >= 0 (0 drops the term), got {value}")
    return out


class FreeplayNMPC:
    """Nonlinear MPC of the hinge moment for a wing with flap freeplay, with output feedback and fallbacks.

    Parameters
    ----------
    model : AeroelasticModel
        Prediction model (its flap spring is released internally); a small
        ROM (``kind="rom-sc", M=2..4``) keeps it fast.
    U : float
        Airspeed [m/s].
    hinge : FreeplayHinge
        The freeplay law [rad].
    dt : float, optional
        Controller period [s]; default the loop's ``Ts`` (0.01 s without a loop).
    horizon : int
        Prediction horizon in periods [-], >= 1.
    hinge_limit : float, optional
        Bound on the planned hinge moment ``|u| <= hinge_limit`` [N m/m];
        default the loop's saturation (0.1 N m/m without a loop).
    weights : dict, optional
        Overrides of :data:`NMPC_WEIGHTS`.
    smoothing : float
        Softplus width of the smooth hinge law as a fraction of the gap [-].
    loop : DigitalLoop, optional
        The loop the controller runs in (period, delay, servo, sensors); the
        same object must be given to :func:`aeroctl.simulate.simulate_loop`.
        Default: ideal loop at ``dt`` (no delay, no servo dynamics).
    estimator : {"ekf", "mhe", "none"}
        State estimator from the loop's sensors; "none" reads the full state.
    estimator_noise : dict, optional
        Noise model of the estimator (:data:`aeroctl.controllers.estimators.ESTIMATOR_DEFAULTS`).
    solver : str
        One of :data:`aeroctl.controllers.nmpc_solver.SOLVERS`.
    max_iter : int
        Solver iteration limit [-], >= 1.
    time_budget : float or None
        Longest accepted solve [s]; a slower one is treated as failed (its
        result arrives too late). Default: the period; None: no budget.
    fallback : "lqr" or FlapController
        Linear controller once the shifted plan is used up: the discrete LQR
        of the terminal weight on the state estimate, or a controller of the
        user's choice (its inputs must be among the NMPC's readings; a
        ``hinge_moment_applied`` input is fed the applied command).
    beta_limit : float, optional
        State bound ``|beta| <= beta_limit`` on the predicted flap angle [rad].
    codegen : bool
        Just-in-time compile the solver's functions (C compiler needed).
    observe : float
        After switch-on, run the estimator alone for this long before the
        first solve, commanding nothing [s] (as a rig starts its estimator
        before it engages the controller: solves from an unconverged estimate
        take many iterations). :data:`OBSERVE_S` suits switching on into a
        running limit cycle.
    """

    def __init__(self, model: AeroelasticModel, U: float, hinge: FreeplayHinge, dt: float | None = None,
                 horizon: int = 40, hinge_limit: float | None = None, weights: dict | None = None,
                 smoothing: float = DEFAULT_SMOOTHING, *, loop: DigitalLoop | None = None, estimator: str = "none",
                 estimator_noise: dict | None = None, solver: str = DEFAULT_SOLVER, max_iter: int = 50,
                 time_budget: float | str | None = "period", fallback="lqr", beta_limit: float | None = None,
                 codegen: bool = False, observe: float = 0.0):
        if not isinstance(model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
        if not isinstance(hinge, FreeplayHinge):
            raise TypeError(f"hinge must be a FreeplayHinge, got {type(hinge).__name__}")
        check_choice("solver", solver, SOLVERS)
        check_choice("estimator", estimator, ESTIMATORS)
        loop = self._loop(loop, dt, hinge_limit)
        self.loop, self.dt, self.U, self.hinge = loop, loop.Ts, check_positive("U", U), hinge
        self.horizon = check_int("horizon", horizon, 1, 1000)
        self.hinge_limit = loop.hinge_limit if hinge_limit is None else check_positive("hinge_limit", hinge_limit)
        if self.hinge_limit > loop.hinge_limit * (1 + 1e-12):
            raise ValueError(f"hinge_limit={self.hinge_limit} exceeds the loop's saturation {loop.hinge_limit} N m/m")
        self.weights = _nmpc_weights(weights)
        self.prediction = pred = PredictionModel(model, self.U, hinge, loop, smoothing)
        self.model = pred.model
        self.time_budget = self.dt if time_budget == "period" else (
            None if time_budget is None else check_positive("time_budget", time_budget))
        Q, r = self._state_weight(), self.weights["u"] / self.hinge_limit ** 2
        P, _, K = control.dare(pred.Ad_engaged, pred.bd_engaged, Q + 1e-9 * np.eye(pred.n), [[r]])
        self.K_lqr = np.asarray(K, dtype=float)[0]
        self.problem = ShootingProblem(pred, self.horizon, Q, P, r, self.hinge_limit, solver, max_iter,
                                       beta_limit, check_bool("codegen", codegen))
        self.estimator_kind = estimator
        self.estimator = {"ekf": ExtendedKalmanFilter, "mhe": MovingHorizonEstimator}[estimator](
            pred, noise=estimator_noise) if estimator != "none" else None
        self.inputs = list(loop.sensors) if self.estimator else list(pred.state_names)
        observe = check_finite("observe", observe)
        if observe < 0:
            raise ValueError(f"observe must be >= 0 [s], got {observe}")
        self.observe_samples = int(round(observe / self.dt))
        self._linear, self._linear_read = self._fallback(fallback)
        self.reset()

    # -- construction helpers ------------------------------------------------
    @staticmethod
    def _loop(loop, dt, hinge_limit) -> DigitalLoop:
        if loop is None:
            return DigitalLoop(Ts=0.01 if dt is None else check_positive("dt", dt), delay_samples=0,
                               servo=Servo.ideal(), hinge_limit=0.1 if hinge_limit is None else
                               check_positive("hinge_limit", hinge_limit))
        if not isinstance(loop, DigitalLoop):
            raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
        if loop.is_continuous:
            raise ValueError("the NMPC runs in a sampled loop: give a DigitalLoop with Ts > 0")
        if dt is not None and abs(check_positive("dt", dt) - loop.Ts) > 1e-12 * loop.Ts:
            raise ValueError(f"dt={dt} s differs from the loop's Ts={loop.Ts} s")
        return loop

    def _state_weight(self) -> np.ndarray:
        b, w = self.model.section.b, self.weights
        q = np.zeros(self.prediction.n)
        q[:3] = [w["h"] / b ** 2, w["alpha"], w["beta"]]
        q[3:6] = w["rates"] * np.array([1 / b ** 2, 1.0, 1.0]) * (b / self.U) ** 2
        return np.diag(q)

    def _fallback(self, fallback):
        if isinstance(fallback, str):
            check_choice("fallback", fallback, ("lqr",))
            return None, None
        if not isinstance(fallback, FlapController):
            raise TypeError(f"fallback must be 'lqr' or a FlapController, got {type(fallback).__name__}")
        policy = LinearPolicy(fallback, self.loop)
        missing = [s for s in policy.inputs if s not in self.inputs]
        if missing:
            raise ValueError(f"the fallback controller reads {missing}, which the NMPC does not read "
                             f"({', '.join(self.inputs)})")
        return policy, [self.inputs.index(s) for s in policy.inputs]

    # -- the policy interface of aeroctl.simulate --------------------------------
    def reset(self) -> None:
        """Forget the estimate, the warm start, the plan, the delay line and the statistics."""
        if self.estimator is not None:
            self.estimator.reset()
        self.problem.reset()
        if self._linear is not None:
            self._linear.reset()
        self._line = deque([0.0] * self.loop.delay_samples)
        self._plan, self._plan_age = None, 0
        self._solve_s, self._solve_cpu_s, self._command_s, self._sources, self._iterations = [], [], [], [], []
        self._statuses = Counter()
        self.n_failed = self.n_overrun = 0
        self.estimates = []

    def command(self, y) -> float:
        """Hinge-moment command [N m/m] for this sample: the first planned move or a fallback.

        Parameters
        ----------
        y : array_like
            Readings of :attr:`inputs` (the loop's sensors, or the full state
            without an estimator) [SI].
        """
        t0 = time.perf_counter()
        y = np.asarray(y, dtype=float)
        if y.shape != (len(self.inputs),):
            raise ValueError(f"readings must have shape ({len(self.inputs)},) ({', '.join(self.inputs)}), "
                             f"got {y.shape}")
        x = self.estimator.update(y) if self.estimator is not None else y
        self.estimates.append(x)
        u_linear = self._linear_command(x, y)
        if len(self._sources) < self.observe_samples:
            self._sources.append("observe")
            self._command_s.append(time.perf_counter() - t0)
            return 0.0
        x_init = x
        for u_acting in self._line:  # commands already in the delay line
            x_init = self.prediction.step(x_init, u_acting)
        result = self.problem.solve(x_init)
        self._solve_s.append(result.time_s)
        self._solve_cpu_s.append(result.cpu_s)
        self._iterations.append(result.iterations)
        ok = result.success
        if ok and self.time_budget is not None and result.time_s > self.time_budget:
            ok, status = False, "over the time budget"
            self.n_overrun += 1
        else:
            status = result.status
        self._statuses[status] += 1
        if ok:
            self._plan, self._plan_age, source = result.u, 0, "nmpc"
            u = float(result.u[0])
        else:
            self.n_failed += 1
            if self._plan is not None and self._plan_age + 1 < len(self._plan):
                self._plan_age += 1
                u, source = float(self._plan[self._plan_age]), "plan"
            else:
                self._plan, u, source = None, u_linear, "linear"
        if not np.isfinite(u):  # the linear fallback on a diverged estimate: command nothing
            u, source = 0.0, "zero"
        self._sources.append(source)
        self._command_s.append(time.perf_counter() - t0)
        return u

    def _linear_command(self, x, y) -> float:
        if self._linear is None:
            return float(-self.K_lqr @ x)
        return self._linear.command(y[self._linear_read])

    def applied(self, u: float) -> None:
        """Record the limited command entering the delay line; advance the estimator with the one acting now.

        Parameters
        ----------
        u : float
            The rate-limited, saturated command the loop will apply [N m/m]
            (also fed to a linear fallback).
        """
        u = float(u)
        if self._linear is not None:
            self._linear.applied(u)
        self._line.append(u)
        acting = self._line.popleft()
        if self.estimator is not None:
            self.estimator.predict(acting)

    # -- reporting ---------------------------------------------------------
    @property
    def sources(self) -> list:
        """Per sample since the last reset: ``"observe"`` (estimator only, no command), ``"nmpc"``, ``"plan"``
        (shifted plan), ``"linear"`` or ``"zero"``."""
        return list(self._sources)

    def statistics(self) -> dict:
        """Solve times and failure counts since the last reset.

        Returns
        -------
        dict
            ``solver``, ``n_solves``, ``solve_ms_median``, ``solve_ms_p95``,
            ``solve_ms_max`` (all excluding the first solve, which pays the
            one-off set-up) [ms] of wall time, ``solve_cpu_ms_median``,
            ``solve_cpu_ms_p95``, ``solve_cpu_ms_max``: the same in CPU time of
            the solving thread (what a dedicated core would see when other
            processes share this one) [ms], ``command_ms_max`` (estimator + solve +
            bookkeeping) [ms], ``n_failed`` (refused or over budget),
            ``n_overrun``, ``n_fallback`` (samples commanded by a fallback),
            ``n_linear_fallback``, ``real_time`` (every solve after the first
            within the period), ``real_time_cpu`` (the same in CPU time), ``iterations_median``, ``iterations_max``,
            ``statuses`` (counts per return status), ``innovation_rms`` (the
            estimator's RMS one-step prediction error per sensor after its
            first 0.1 s [SI]: the model mismatch and noise seen at the sensors;
            None without an estimator).
        """
        s = np.array(self._solve_s[1:]) * 1e3
        cpu = np.array(self._solve_cpu_s[1:]) * 1e3
        c = np.array(self._command_s[self.observe_samples + 1:]) * 1e3
        it = np.array(self._iterations[1:])
        src = Counter(self._sources)
        out = {"solver": self.problem.solver_name, "codegen": self.problem.codegen, "n_solves": len(self._solve_s)}
        for label, v in (("solve_ms", s), ("solve_cpu_ms", cpu)):
            out.update({f"{label}_median": float(np.median(v)) if v.size else None,
                        f"{label}_p95": float(np.percentile(v, 95)) if v.size else None,
                        f"{label}_max": float(np.max(v)) if v.size else None})
        return {**out, "command_ms_max": float(c.max()) if c.size else None,
                "n_failed": self.n_failed, "n_overrun": self.n_overrun,
                "n_fallback": src["plan"] + src["linear"] + src["zero"], "n_linear_fallback": src["linear"],
                "real_time": bool(s.size == 0 or s.max() < self.dt * 1e3),
                "real_time_cpu": bool(cpu.size == 0 or cpu.max() < self.dt * 1e3),
                "iterations_median": float(np.median(it)) if it.size else None,
                "iterations_max": int(it.max()) if it.size else None, "statuses": dict(self._statuses),
                "innovation_rms": self._innovation_rms()}

    def _innovation_rms(self) -> dict | None:
        """RMS one-step prediction error at each sensor after the estimator's first 0.1 s [SI]."""
        if self.estimator is None:
            return None
        v = np.array(self.estimator.innovations[int(round(0.1 / self.dt)):])
        return {s: float(np.sqrt(np.mean(v[:, i] ** 2))) for i, s in enumerate(self.estimator.sensors)} \
            if v.size else None

    def describe(self) -> dict:
        """JSON-able description of the policy, with :meth:`statistics`."""
        out = {"policy": "nmpc", "model": self.model.kind, "M": self.model.M, "dt_s": self.dt,
               "horizon": self.horizon, "hinge_limit_Nm_per_m": self.hinge_limit, "estimator": self.estimator_kind,
               "fallback": "lqr" if self._linear is None else self._linear.describe(),
               "delay_samples": self.loop.delay_samples, "smoothing_rad": self.prediction.eps,
               "observe_s": self.observe_samples * self.dt}
        out.update(self.statistics())
        return out
