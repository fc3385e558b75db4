"""One sampled-loop driver: any control policy x the exact (freeplay or linear) plant x a digital loop.

Every closed-loop simulation in the library runs through
:func:`simulate_loop`. At each sample ``t_k = k Ts``:

1. the loop's sensors read the plant (``h, alpha, beta`` ..., with white
   noise of the loop's intensities; a full-state policy reads every state it
   names, the ideal-information benchmark);
2. the policy returns a hinge-moment command ``u_k`` [N m/m];
3. the command is rate-limited and saturated (:meth:`DigitalLoop.apply_limits`),
   the policy is told the value it will apply (estimators need it: anti-windup),
   and it enters a delay line of ``delay_samples`` periods;
4. the command leaving the delay line is held over ``[t_k, t_{k+1})`` at the
   servo input, and the plant (with the servo in series at its hinge-moment
   input) is propagated exactly over the period
   (:meth:`aeroctl.freeplay.FreeplayPlant.step`).

Limits and delay commute (both act on the same command sequence in order),
so limiting before the delay line is the same as limiting after it.

A *policy* (:mod:`aeroctl.policies`) is anything with ``inputs``, ``reset()``,
``command(y)`` and ``applied(u)``: a linear controller, the NMPC, a user's function.

The result is the library's one response type,
:class:`aeroctl.freeplay.FreeplayResponse` (states x time), with the
airspeed, the hinge, the commanded and applied hinge moment, the policy's
description and the :func:`suppression_metrics` attached.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque

import numpy as np

from aeroctl._validate import check_finite, check_positive
from aeroctl.freeplay import IB, FreeplayHinge, FreeplayPlant, FreeplayResponse
from aeroctl.freeplay.export import gust_feedthrough
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.policies import POLICY_METHODS, CallablePolicy, LinearPolicy

__all__ = ["loop_plant", "simulate_loop", "lco_run", "suppression_metrics",
           "SUPPRESSION_THRESHOLD", "MAX_SAMPLES", "LinearPolicy", "CallablePolicy"]  # the policies re-exported

#: Default "suppressed" level of the trailing-window RMS flap angle [rad] (0.1 deg).
SUPPRESSION_THRESHOLD = math.radians(0.1)
#: Largest number of stored values (samples x states) a run may allocate [-] (about 400 MB of float64).
MAX_SAMPLES = 50_000_000


def loop_plant(model: AeroelasticModel, U: float, loop: DigitalLoop, hinge: FreeplayHinge | None = None,
               ) -> FreeplayPlant:
    """The exact plant of a loop: ``model`` at ``U`` [m/s] with the loop's servo at the hinge-moment input.

    Parameters
    ----------
    model : AeroelasticModel
        Plant model (any kind; the full Peters model is the reference).
    U : float
        Airspeed [m/s].
    loop : DigitalLoop
        Supplies the servo.
    hinge : FreeplayHinge, optional
        Freeplay law; None: the linear plant (flap spring engaged, no gap).
    """
    if not isinstance(loop, DigitalLoop):
        raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
    hinge = FreeplayHinge.symmetric(0.0) if hinge is None else hinge
    return FreeplayPlant(model, U, hinge, actuator=loop.actuator())


def _sampler(name, value, n):
    """Per-sample values [SI] of a constant, an array of ``n`` values or ``f(t)``."""
    if value is None:
        return lambda k, t: 0.0
    if callable(value):
        return lambda k, t: check_finite(f"{name}(t)", value(t))
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        c = check_finite(name, float(arr))
        return lambda k, t: c
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a number, f(t) or {n} finite values (one per sample), got shape {arr.shape}")
    return lambda k, t: float(arr[k])


def simulate_loop(policy, plant: FreeplayPlant, loop: DigitalLoop, x0, t_end: float, t_on: float = 0.0,
                  gust=None, seed: int | None = 0, beta_bound: float = 1.0,
                  threshold: float = SUPPRESSION_THRESHOLD, window: float = 0.5) -> FreeplayResponse:
    """Run ``policy`` in ``loop`` on ``plant`` from ``x0`` for ``t_end`` seconds.

    Parameters
    ----------
    policy : LinearPolicy, CallablePolicy, FreeplayNMPC or any policy (see the module docstring)
        The control law.
    plant : FreeplayPlant
        Exact plant; its actuator must be the loop's servo (see :func:`loop_plant`).
    loop : DigitalLoop
        Sample time, delay, servo, limits and sensors (``Ts > 0``).
    x0 : array_like
        Initial plant state [SI], servo states included.
    t_end : float
        Duration [s].
    t_on : float
        Controller switch-on [s] (zero command before; the policy is reset then).
    gust : None, float, array or callable, optional
        Vertical gust [m/s]: constant, one value per sample, or ``f(t)``; held per sample.
    seed : int or None
        Seed of the sensor noise.
    beta_bound : float
        The run stops (``diverged=True``) once ``|beta|`` exceeds this [rad].
    threshold, window : float
        Of :func:`suppression_metrics` [rad], [s].

    Returns
    -------
    FreeplayResponse
        States at the samples (``x``: states x time), ``u`` the command held at
        the servo input over each sample, ``u_cmd`` the policy's command, the
        airspeed, hinge, policy description and metrics attached.
    """
    if not isinstance(plant, FreeplayPlant):
        raise TypeError(f"plant must be a FreeplayPlant, got {type(plant).__name__}")
    if not isinstance(loop, DigitalLoop):
        raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
    if loop.is_continuous:
        raise ValueError("a simulated loop is sampled: give a DigitalLoop with Ts > 0")
    for attr in POLICY_METHODS:
        if not hasattr(policy, attr):
            raise TypeError(f"policy {type(policy).__name__} has no {attr!r} (see aeroctl.simulate)")
    n_act = 0 if loop.actuator() is None else loop.actuator().nstates
    if plant.n - len(plant.model.state_names) != n_act:
        raise ValueError(f"the plant's actuator has {plant.n - len(plant.model.state_names)} states, the loop's servo "
                         f"{n_act}: build the plant with loop_plant(model, U, loop, hinge)")
    dt = getattr(policy, "dt", None)
    if dt is not None and not math.isclose(dt, loop.Ts):
        raise ValueError(f"the policy runs every {dt:g} s but the loop samples every {loop.Ts:g} s")
    names = list(plant.state_names)
    missing = [s for s in policy.inputs if s not in names]
    if missing:
        raise ValueError(f"the plant has no signal(s) {missing} that the policy reads")
    t_end, Ts = check_positive("t_end", t_end), loop.Ts
    t_on = check_finite("t_on", t_on)
    if not 0 <= t_on < t_end:
        raise ValueError(f"need 0 <= t_on < t_end, got t_on={t_on}, t_end={t_end}")
    beta_bound = check_positive("beta_bound", beta_bound)
    n_t = int(round(t_end / Ts)) + 1
    if n_t * (len(names) + 4) > MAX_SAMPLES:
        raise ValueError(f"t_end={t_end:g} s at Ts={Ts:g} s needs {n_t:,} samples of {len(names)} states, more than "
                         f"this run may store ({MAX_SAMPLES:,} values); shorten t_end or lengthen Ts")
    x = np.asarray(x0, dtype=float).copy()
    if x.shape != (plant.n,):
        raise ValueError(f"x0 must have shape ({plant.n},) (plant states {', '.join(names)}), got {x.shape}")
    w_of = _sampler("gust", gust, n_t)
    read = [names.index(s) for s in policy.inputs]
    rng = np.random.default_rng(seed)
    noise = np.array([loop.noise.get(s, 0.0) for s in policy.inputs])
    gust_feed = gust_feedthrough(plant, policy.inputs)
    t = np.arange(n_t) * Ts
    X, U_app, U_cmd, W = np.empty((plant.n, n_t)), np.zeros(n_t), np.zeros(n_t), np.zeros(n_t)
    line = deque([0.0] * loop.delay_samples)
    held, on, diverged, k = 0.0, False, False, 0
    for k in range(n_t):
        X[:, k] = x
        W[k] = w_of(k, t[k])
        if t[k] >= t_on - 1e-12:
            if not on:
                policy.reset()
                on = True
            y = x[read] + gust_feed * W[k] + (noise * rng.standard_normal(len(read)) if noise.any() else 0.0)
            U_cmd[k] = policy.command(y)
            limited = loop.apply_limits(U_cmd[k], line[-1] if line else held)
            policy.applied(limited)
        else:
            limited = 0.0
        line.append(limited)
        held = line.popleft()
        U_app[k] = held
        if abs(x[IB]) > beta_bound or not np.all(np.isfinite(x)):
            diverged = True
            break
        if k < n_t - 1:
            x = plant.step(x, held, W[k], Ts)
    keep = slice(0, k + 1)
    describe = getattr(policy, "describe", None)
    resp = FreeplayResponse(t=t[keep], x=X[:, keep], u=U_app[keep], w=W[keep],
                            freeplay_moment=plant.hinge.moment(X[IB, keep], plant.K_beta), state_names=names,
                            diverged=diverged, U=plant.U, hinge=plant.hinge, u_cmd=U_cmd[keep], t_on=t_on,
                            controller=describe() if callable(describe) else {"policy": type(policy).__name__},
                            info={"loop": loop.as_dict()})
    return dataclasses.replace(resp, metrics=suppression_metrics(resp, threshold=threshold, window=window))


def lco_run(policy, model: AeroelasticModel, U: float, hinge: FreeplayHinge, loop: DigitalLoop,
            t_settle: float = 20.0, t_on: float = 2.0, t_end: float = 6.0, x0=None, **options) -> FreeplayResponse:
    """A freeplay limit cycle, then ``policy`` switched on: the standard suppression experiment.

    The plant (:func:`loop_plant`) starts from the paper's initial condition
    (flap at the upper gap edge, everything else at rest) unless ``x0`` is
    given and runs open loop for ``t_settle`` s so the limit cycle settles;
    the recorded run then shows ``t_on`` s of the cycle and the controller
    from ``t_on`` to ``t_end``.

    Parameters
    ----------
    policy : policy
        The control law (see :func:`simulate_loop`).
    model : AeroelasticModel
        Plant model.
    U : float
        Airspeed [m/s].
    hinge : FreeplayHinge
        Freeplay law [rad].
    loop : DigitalLoop
        The digital loop.
    t_settle : float
        Open-loop settling before the recorded run [s] (>= 0).
    t_on, t_end : float
        Switch-on and end of the recorded run [s].
    x0 : array_like, optional
        Initial plant state [SI] (servo states included).
    **options
        ``gust``, ``seed``, ``beta_bound``, ``threshold``, ``window`` of :func:`simulate_loop`.

    Returns
    -------
    FreeplayResponse
    """
    allowed = {"gust", "seed", "beta_bound", "threshold", "window"}
    unknown = set(options) - allowed
    if unknown:
        raise TypeError(f"lco_run got unknown option(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    plant = loop_plant(model, U, loop, hinge)
    if x0 is None:
        x0 = plant.edge_initial_state()
    t_settle = check_finite("t_settle", t_settle)
    if t_settle < 0:
        raise ValueError(f"t_settle must be >= 0 [s], got {t_settle}")
    x = np.asarray(x0, dtype=float)
    if t_settle > 0:
        x = plant.simulate(x, t_settle, dt_out=0.01).final_state
    return simulate_loop(policy, plant, loop, x, t_end, t_on, **options)


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def suppression_metrics(response: FreeplayResponse, threshold: float = SUPPRESSION_THRESHOLD,
                        window: float = 0.5) -> dict:
    """How well a closed-loop run suppressed the flap motion (one definition for every controller).

    Parameters
    ----------
    response : FreeplayResponse
        A run with ``t_on`` set (:func:`simulate_loop`).
    threshold : float
        Suppressed once the trailing-window RMS of ``beta`` stays below this [rad].
    window : float
        RMS window [s].

    Returns
    -------
    dict
        ``rms_beta_before_rad`` (the ``2 window`` before ``t_on``; nan if
        none), ``rms_beta_after_rad`` (the last ``2 window`` of the run),
        ``time_to_suppress_s`` (from ``t_on`` to the end of the first window
        after which the trailing RMS stays below ``threshold``; None if it
        never does or the run diverged), ``peak_hinge_moment_Nm_per_m``
        (largest applied command after ``t_on``), ``peak_command_Nm_per_m``
        (largest command the policy asked for), ``diverged``.
    """
    if not isinstance(response, FreeplayResponse) or response.t_on is None:
        raise TypeError("response must be a closed-loop FreeplayResponse (with t_on)")
    threshold, window = check_positive("threshold", threshold), check_positive("window", window)
    t, beta, t_on = response.t, response.x[IB], response.t_on
    if len(t) < 2:
        raise ValueError("response has fewer than two samples")
    dt = t[1] - t[0]
    before = beta[(t >= t_on - 2 * window) & (t < t_on)]
    after = beta[t >= t[-1] - 2 * window]
    nw = max(1, int(round(window / dt)))
    tts = None
    if len(beta) >= nw and not response.diverged:
        sq = np.concatenate([[0.0], np.cumsum(beta ** 2)])
        trailing = np.sqrt(np.maximum(sq[nw:] - sq[:-nw], 0.0) / nw)  # window ending at sample i + nw - 1
        t_end_w = t[nw - 1:]
        ok = (trailing < threshold) & (t_end_w >= t_on)
        if ok[-1]:
            bad = np.flatnonzero(~ok)
            first = bad[-1] + 1 if bad.size else 0
            tts = float(max(t_end_w[first] - t_on, 0.0))
    on = t >= t_on
    u_cmd = response.u_cmd if response.u_cmd is not None else response.u
    return {"rms_beta_before_rad": _rms(before), "rms_beta_after_rad": _rms(after), "time_to_suppress_s": tts,
            "peak_hinge_moment_Nm_per_m": float(np.max(np.abs(response.u[on]))) if on.any() else 0.0,
            "peak_command_Nm_per_m": float(np.max(np.abs(u_cmd[on]))) if on.any() else 0.0,
            "diverged": bool(response.diverged)}
