"""Closed loops of a flap controller with the aeroelastic plant.

* Linear plant: ``control.interconnect`` on named signals
  (:func:`closed_loop`), the closed-loop state matrix for fast speed sweeps
  (:func:`closed_loop_matrix`), the stable speed ranges of a *fixed*
  controller by a fine sweep from 1 m/s (:func:`stable_ranges`), the
  hinge-moment demand after a pitch disturbance (:func:`pitch_response`) and
  the stability map over the effective flap stiffness of freeplay
  (:func:`stiffness_map`).
* Nonlinear freeplay plant (exact switching, :mod:`aeroctl.freeplay`): the
  controller sampled with a zero-order hold (default 1 kHz) and the hinge
  moment saturated (:func:`simulate_freeplay`, :func:`lco_suppression`).

Signals: ``hinge_moment`` [N m/m], ``gust`` [m/s], ``h`` [m], ``alpha``,
``beta`` [rad] and rates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize

from aeroctl._validate import check_finite, check_positive
from aeroctl.controllers._base import FlapController
from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel

__all__ = ["closed_loop", "closed_loop_matrix", "closed_loop_poles", "stable_ranges", "first_loss_speed",
           "pitch_response", "peak_hinge_moment", "stiffness_map", "FreeplayRun", "simulate_freeplay",
           "lco_suppression", "suppression_metrics", "HINGE_LIMIT_NM_PER_M"]

#: Baseline hinge-moment limit of the flap servo [N m per m span] (about 1.5 deg of the flap spring).
HINGE_LIMIT_NM_PER_M = 0.1


def _check(controller, model):
    if not isinstance(controller, FlapController):
        raise TypeError(f"controller must be a FlapController, got {type(controller).__name__}")
    model = controller.model if model is None else model
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    missing = [s for s in controller.inputs if s not in model.state_names]
    if missing:
        raise ValueError(f"the plant ({model.kind}) has no signal(s) {missing} that the controller reads")
    return model


def _selector(controller, model) -> np.ndarray:
    """``C_y`` with ``y = C_y x``: the plant signals the controller reads."""
    names = model.state_names
    C = np.zeros((len(controller.inputs), len(names)))
    for i, s in enumerate(controller.inputs):
        C[i, names.index(s)] = 1.0
    return C


def closed_loop_matrix(controller: FlapController, U: float, model: AeroelasticModel | None = None) -> np.ndarray:
    """State matrix of plant + controller at ``U`` [m/s]; states ``(plant, controller)`` [1/s].

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's design model), e.g. with another
        ``flap_stiffness``.
    """
    model = _check(controller, model)
    A, B = model.state_matrices(U)
    Bu = B[:, :1]
    Cy = _selector(controller, model)
    k = controller.sys
    top = np.hstack([A + Bu @ k.D @ Cy, Bu @ k.C])
    bottom = np.hstack([k.B @ Cy, k.A])
    return np.vstack([top, bottom])


def closed_loop_poles(controller: FlapController, U: float, model: AeroelasticModel | None = None) -> np.ndarray:
    """Closed-loop poles at ``U`` [m/s] [1/s]."""
    return np.linalg.eigvals(closed_loop_matrix(controller, U, model))


def closed_loop(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                gust: bool = True) -> control.StateSpace:
    """Plant and controller connected on named signals with ``control.interconnect``.

    Parameters
    ----------
    controller : FlapController
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the design model).
    gust : bool
        Keep the ``gust`` input [m/s] (else an additive ``hinge_disturbance``
        input only).

    Returns
    -------
    control.StateSpace
        Inputs ``hinge_disturbance`` [N m/m] (added to the commanded hinge
        moment) [and ``gust``]; outputs ``h, alpha, beta`` and rates and the
        commanded ``hinge_moment``.
    """
    model = _check(controller, model)
    U = check_positive("U", U)
    P = to_statespace(model, U, gust=gust, name="plant")
    if controller.full_state:
        n = P.nstates
        P = control.ss(P.A, P.B, np.eye(n), np.zeros((n, P.ninputs)), inputs=P.input_labels,
                       outputs=model.state_names, states=model.state_names, name="plant")
    K = control.ss(controller.sys.A, controller.sys.B, controller.sys.C, controller.sys.D,
                   inputs=controller.inputs, outputs=["u_cmd"], name="controller")
    total = control.summing_junction(inputs=["u_cmd", "hinge_disturbance"], output="hinge_moment", name="sum")
    inplist = ["hinge_disturbance"] + (["gust"] if gust else [])
    outlist = ["h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot", "hinge_moment"]
    return control.interconnect([P, K, total], inplist=inplist, outlist=outlist, inputs=inplist,
                                outputs=outlist, name=f"closed_loop_{controller.kind}")


def _abscissa(controller, model, U):
    return float(np.max(closed_loop_poles(controller, U, model).real))


def stable_ranges(controller: FlapController, model: AeroelasticModel | None = None, U_min: float = 1.0,
                  U_max: float = 60.0, dU: float = 0.02) -> list:
    """Speed intervals [m/s] where the fixed closed loop is stable.

    A sweep in steps of ``dU`` from ``U_min`` finds sign changes of the
    closed-loop spectral abscissa; each edge is refined by Brent's method to
    1e-6 m/s. Windows narrower than ``dU`` can be missed: keep ``dU`` small.

    Parameters
    ----------
    controller : FlapController
    model : AeroelasticModel, optional
        Plant (default: the design model).
    U_min, U_max, dU : float
        Sweep limits and step [m/s].

    Returns
    -------
    list of (float, float)
        Stable intervals ``(lo, hi)``; ``hi = U_max`` if still stable there.
    """
    model = _check(controller, model)
    U_min, U_max, dU = (check_positive(n, v) for n, v in (("U_min", U_min), ("U_max", U_max), ("dU", dU)))
    if U_max <= U_min:
        raise ValueError(f"U_max={U_max} must exceed U_min={U_min}")
    U = np.linspace(U_min, U_max, int(math.ceil((U_max - U_min) / dU)) + 1)
    s = np.array([_abscissa(controller, model, u) for u in U])
    f = lambda u: _abscissa(controller, model, u)  # noqa: E731
    ranges, lo = [], (U_min if s[0] < 0 else None)
    for i in range(1, len(U)):
        if (s[i - 1] < 0) != (s[i] < 0):
            edge = scipy.optimize.brentq(f, U[i - 1], U[i], xtol=1e-6)
            if s[i] < 0:
                lo = edge
            else:
                ranges.append((lo, edge))
                lo = None
    if lo is not None:
        ranges.append((lo, U_max))
    return ranges


def first_loss_speed(controller: FlapController, model: AeroelasticModel | None = None, U_min: float = 1.0,
                     U_max: float = 60.0, dU: float = 0.02) -> float:
    """First speed above ``U_min`` [m/s] where the fixed closed loop loses stability.

    ``U_min`` itself if the loop is unstable there, ``inf`` if stable up to ``U_max``.
    """
    r = stable_ranges(controller, model, U_min, U_max, dU)
    if not r or r[0][0] > U_min:
        return float(U_min)
    return float("inf") if r[0][1] >= U_max else float(r[0][1])


def pitch_response(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                   alpha0_deg: float = 1.0, t_end: float = 5.0, dt: float = 1e-3):
    """Linear closed-loop response to an initial pitch ``alpha0_deg`` [deg], everything else at rest.

    Returns
    -------
    control.TimeResponseData
        From ``control.initial_response`` of :func:`closed_loop`; outputs
        include ``hinge_moment`` [N m/m].
    """
    model = _check(controller, model)
    cl = closed_loop(controller, U, model, gust=False)
    x0 = np.zeros(cl.nstates)
    x0[cl.state_labels.index("plant_alpha")] = math.radians(check_finite("alpha0_deg", alpha0_deg))
    t = np.arange(0.0, check_positive("t_end", t_end) + dt / 2, dt)
    return control.initial_response(cl, t, x0)


def peak_hinge_moment(controller: FlapController, speeds, model: AeroelasticModel | None = None,
                      alpha0_deg: float = 1.0, t_end: float = 5.0) -> dict:
    """Peak ``|hinge_moment|`` [N m/m] after a pitch disturbance, at each of ``speeds`` [m/s].

    Returns
    -------
    dict
        ``{"peak_Nm_per_m": max over speeds, "per_speed": {U: peak}}``.
    """
    per = {}
    for U in speeds:
        r = pitch_response(controller, float(U), model, alpha0_deg, t_end)
        per[float(U)] = float(np.max(np.abs(r.outputs[r.output_labels.index("hinge_moment")])))
    return {"peak_Nm_per_m": max(per.values()) if per else float("nan"), "per_speed": per}


def stiffness_map(controller: FlapController, speeds, flap_stiffness=tuple(i / 10 for i in range(11)),
                  model: AeroelasticModel | None = None) -> np.ndarray:
    """Closed-loop spectral abscissa [1/s] on a grid of effective flap stiffness x speed.

    Freeplay makes the flap spring act with any factor ``nu`` in [0, 1]
    (0 inside the gap); a freeplay-robust controller needs every entry < 0.

    Returns
    -------
    ndarray (n_nu, n_U)
    """
    model = _check(controller, model)
    out = np.empty((len(flap_stiffness), len(speeds)))
    for i, nu in enumerate(flap_stiffness):
        m = model.with_(flap_stiffness=float(nu))
        out[i] = [_abscissa(controller, m, float(U)) for U in speeds]
    return out


# -- nonlinear freeplay plant ------------------------------------------------
@dataclass(frozen=True)
class FreeplayRun:
    """Sampled closed loop on the freeplay plant: LCO, then the controller switched on.

    Attributes
    ----------
    t : ndarray  Sample times [s] (0 = start of the recorded window).
    x : ndarray (n_states, n_t)  Plant states [SI].
    u : ndarray  Applied (saturated) hinge moment [N m/m], held over each sample.
    u_cmd : ndarray  Commanded hinge moment before saturation [N m/m].
    t_on : float  Controller switch-on time [s].
    metrics : dict  See :func:`suppression_metrics`.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_cmd: np.ndarray
    t_on: float
    metrics: dict

    @property
    def beta_deg(self) -> np.ndarray:
        """Flap angle [deg]."""
        return np.degrees(self.x[2])

    @property
    def alpha_deg(self) -> np.ndarray:
        """Pitch angle [deg]."""
        return np.degrees(self.x[1])


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def suppression_metrics(t, beta_deg, u, t_on: float, threshold_deg: float = 0.1, window: float = 0.5) -> dict:
    """RMS flap angle before/after, time to suppress and peak hinge moment.

    Parameters
    ----------
    t, beta_deg, u : ndarray
        Times [s], flap angle [deg], applied hinge moment [N m/m].
    t_on : float
        Controller switch-on [s].
    threshold_deg : float
        Suppressed when the trailing-window RMS of beta stays below this [deg].
    window : float
        RMS window [s].

    Returns
    -------
    dict
        ``rms_beta_deg_before`` (last ``2 window`` before ``t_on``),
        ``rms_beta_deg_after`` (last ``2 window`` of the run),
        ``time_to_suppress_s`` (after ``t_on``; None if never),
        ``peak_hinge_moment_Nm_per_m`` (after ``t_on``).
    """
    dt = t[1] - t[0]
    before = beta_deg[(t >= t_on - 2 * window) & (t < t_on)]
    after = beta_deg[t >= t[-1] - 2 * window]
    nw = max(1, int(round(window / dt)))
    sq = np.concatenate([[0.0], np.cumsum(beta_deg ** 2)])
    trailing = np.sqrt((sq[nw:] - sq[:-nw]) / nw)  # trailing[i]: window ending at sample i + nw - 1
    t_end_w = t[nw - 1:]
    ok = (trailing < threshold_deg) & (t_end_w >= t_on)
    tts = None
    if ok[-1]:
        bad = np.flatnonzero(~ok)
        first = bad[-1] + 1 if bad.size else 0
        tts = float(max(t_end_w[first] - t_on, 0.0))
    return {"rms_beta_deg_before": _rms(before), "rms_beta_deg_after": _rms(after), "time_to_suppress_s": tts,
            "peak_hinge_moment_Nm_per_m": float(np.max(np.abs(u[t >= t_on]))) if np.any(t >= t_on) else 0.0}


def simulate_freeplay(controller: FlapController, U: float, gap_deg: float = 2.12,
                      model: AeroelasticModel | None = None, hinge_limit: float = HINGE_LIMIT_NM_PER_M,
                      dt: float = 1e-3, t_settle: float = 20.0, t_on: float = 2.0, t_end: float = 6.0,
                      x0=None) -> FreeplayRun:
    """LCO on the freeplay plant, then the sampled, saturated controller switched on.

    The plant (:class:`aeroctl.freeplay.FreeplayPlant`, exact switching)
    starts from the paper's initial condition (flap at the upper gap edge)
    and runs open loop for ``t_settle`` s so the LCO settles; the recorded
    window then shows ``t_on`` s of LCO and the controller from ``t_on`` to
    ``t_end``. The controller is discretized by zero-order hold at ``dt``
    (``control.c2d``); its command is clipped to ``+/- hinge_limit``.

    Parameters
    ----------
    controller : FlapController
    U : float
        Airspeed [m/s].
    gap_deg : float
        Freeplay half-gap [deg] (symmetric, paper: 2.12).
    model : AeroelasticModel, optional
        Plant model (default: the design model, with its flap spring
        replaced by the freeplay law).
    hinge_limit : float
        Hinge-moment saturation [N m/m].
    dt : float
        Sample time [s] (1e-3: 1 kHz).
    t_settle, t_on, t_end : float
        Open-loop settling before the window, switch-on and end of the window [s].
    x0 : array_like, optional
        Initial plant state [SI] (default: flap at the upper edge).

    Returns
    -------
    FreeplayRun
    """
    from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state

    model = _check(controller, model)
    hinge_limit = check_positive("hinge_limit", hinge_limit)
    dt, t_end = check_positive("dt", dt), check_positive("t_end", t_end)
    t_on = check_finite("t_on", t_on)
    if not 0 <= t_on < t_end:
        raise ValueError(f"need 0 <= t_on < t_end, got t_on={t_on}, t_end={t_end}")
    hinge = FreeplayHinge.from_deg(gap_deg)
    plant = FreeplayPlant(model, U, hinge)
    x = edge_initial_state(plant.model, hinge) if x0 is None else np.asarray(x0, dtype=float)
    if t_settle > 0:
        x = plant.simulate(x, t_settle, dt_out=0.01).final_state
    Kd = control.c2d(controller.sys, dt, method="zoh") if controller.sys.nstates else controller.sys
    Cy = _selector(controller, model)
    n_t = int(round(t_end / dt)) + 1
    t = np.arange(n_t) * dt
    X, u_app, u_cmd = np.empty((len(x), n_t)), np.zeros(n_t), np.zeros(n_t)
    xk = np.zeros(Kd.nstates)
    for k in range(n_t):
        X[:, k] = x
        if t[k] >= t_on - 1e-12:
            y = Cy @ x
            u_cmd[k] = float((Kd.C @ xk + Kd.D @ y)[0]) if Kd.nstates else float((Kd.D @ y)[0])
            if Kd.nstates:
                xk = Kd.A @ xk + Kd.B @ y
            u_app[k] = min(max(u_cmd[k], -hinge_limit), hinge_limit)
        if k < n_t - 1:
            x = plant.step(x, u_app[k], 0.0, dt)
    metrics = suppression_metrics(t, np.degrees(X[2]), u_app, t_on)
    metrics["peak_command_Nm_per_m"] = float(np.max(np.abs(u_cmd)))
    return FreeplayRun(t=t, x=X, u=u_app, u_cmd=u_cmd, t_on=t_on, metrics=metrics)


def lco_suppression(controller: FlapController, U_ratios=(0.27, 0.49, 0.73), gap_deg: float = 2.12,
                    U_flutter: float | None = None, **kwargs) -> dict:
    """:func:`simulate_freeplay` at several fractions of the open-loop flutter speed.

    Parameters
    ----------
    controller : FlapController
    U_ratios : sequence of float
        ``U / U_f`` [-].
    gap_deg : float
        Freeplay half-gap [deg].
    U_flutter : float, optional
        Open-loop flutter speed [m/s] (default: computed from the design model).
    **kwargs
        Passed to :func:`simulate_freeplay`.

    Returns
    -------
    dict
        ``{U_ratio: metrics}``.
    """
    from aeroctl.flutter import flutter_speed

    Uf = flutter_speed(controller.model).speed_m_s if U_flutter is None else check_positive("U_flutter", U_flutter)
    return {float(r): simulate_freeplay(controller, r * Uf, gap_deg, **kwargs).metrics for r in U_ratios}
