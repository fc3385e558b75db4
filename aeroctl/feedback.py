"""Linear feedback: the continuous closed-loop algebra of a flap controller.

The controller container :class:`~aeroctl.flap_controller.FlapController`
lives in :mod:`aeroctl.flap_controller` and is re-exported here; the
sampled loop (servo, delay, zero-order hold) is :mod:`aeroctl.sampled`.

The closed loop of a fixed controller with the aeroelastic plant (signals
``hinge_moment`` [N m/m], ``gust`` [m/s], ``h`` [m], ``alpha``, ``beta``
[rad] and rates):

* :func:`closed_loop_matrix` / :func:`closed_loop_poles`: the state matrix
  for fast speed sweeps (the plant's ``A(U) = A0 + U A1 + U^2 A2``);
* :func:`closed_loop`: the same loop from ``control.interconnect`` on named
  signals, with a hinge-moment disturbance and the gust as inputs;
* :func:`stable_ranges`, :func:`first_loss_speed`: the stable speed ranges
  of a fixed controller from 1 m/s, edges refined by Brent's method;
* :func:`pitch_response`, :func:`peak_hinge_moment`: the hinge-moment demand
  after a pitch disturbance;
* :func:`stiffness_map`: stability over the effective flap stiffness of
  freeplay.

The controllers (``aeroctl.controllers``) are built on this module; the
sampled simulation (``aeroctl.simulate``) runs them.
"""

from __future__ import annotations

import math

import control
import numpy as np

from aeroctl._ranges import speed_ranges
from aeroctl._validate import check_finite, check_positive
from aeroctl.flap_controller import APPLIED, CONTROLLER_KINDS, MEASURED, FlapController
from aeroctl.lti import to_statespace
from aeroctl.model import STRUCTURAL_STATES, AeroelasticModel

__all__ = ["FlapController", "CONTROLLER_KINDS", "MEASURED", "APPLIED", "closed_loop_matrix", "closed_loop_poles",
           "closed_loop", "spectral_abscissa_sweep", "stable_ranges", "first_loss_speed", "pitch_response",
           "peak_hinge_moment", "stiffness_map", "siso_root_locus"]


# -- the closed loop ---------------------------------------------------------------
def _check(controller, model):
    if not isinstance(controller, FlapController):
        raise TypeError(f"controller must be a FlapController, got {type(controller).__name__}")
    if controller.is_discrete:
        raise ValueError("this is continuous-loop algebra; analyse a discrete controller in its sampled loop")
    model = controller.model if model is None else model
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    missing = [s for s in controller.inputs if s not in model.state_names]
    if missing:
        raise ValueError(f"the plant ({model.kind}) has no signal(s) {missing} that the controller reads")
    return model


def _selector(names, model) -> np.ndarray:
    """``C_y`` with ``y = C_y x``: the plant states named ``names``."""
    C = np.zeros((len(names), len(model.state_names)))
    for i, s in enumerate(names):
        C[i, model.state_names.index(s)] = 1.0
    return C


def closed_loop_matrix(controller: FlapController, U: float, model: AeroelasticModel | None = None) -> np.ndarray:
    """State matrix of plant + continuous controller at ``U`` [m/s]; states ``(plant, controller)`` [1/s].

    With the plant ``x' = A x + b_u u``, ``y = C_y x`` and the controller
    ``x_k' = A_k x_k + B_k y``, ``u = C_k x_k + D_k y``:

    .. math:: A_{cl} = \\begin{bmatrix} A + b_u D_k C_y & b_u C_k \\\\ B_k C_y & A_k \\end{bmatrix}

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's design model), e.g. with another
        ``flap_stiffness``.
    """
    model = _check(controller, model)
    A, B = model.state_matrices(U)
    Bu = B[:, :1]
    Cy = _selector(controller.inputs, model)
    k = controller.sys
    return np.block([[A + Bu @ k.D @ Cy, Bu @ k.C], [k.B @ Cy, k.A]])


def closed_loop_poles(controller: FlapController, U: float, model: AeroelasticModel | None = None) -> np.ndarray:
    """Closed-loop poles at ``U`` [m/s] [1/s] (eigenvalues of :func:`closed_loop_matrix`).

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the design model).
    """
    return np.linalg.eigvals(closed_loop_matrix(controller, U, model))


def closed_loop(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                gust: bool = True) -> control.StateSpace:
    """Plant and controller connected on named signals with ``control.interconnect``.

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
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
    outlist = list(STRUCTURAL_STATES) + ["hinge_moment"]
    return control.interconnect([P, K, total], inplist=inplist, outlist=outlist, inputs=inplist,
                                outputs=outlist, name=f"closed_loop_{controller.kind}")


def spectral_abscissa_sweep(controller: FlapController, speeds, model: AeroelasticModel | None = None) -> np.ndarray:
    """Largest real part of the closed-loop poles [1/s] at each of ``speeds`` [m/s].

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    speeds : array_like
        Airspeeds [m/s].
    model : AeroelasticModel, optional
        Plant (default: the design model).
    """
    model = _check(controller, model)
    return np.array([float(np.max(closed_loop_poles(controller, float(U), model).real)) for U in speeds])


def stable_ranges(controller: FlapController, model: AeroelasticModel | None = None, U_min: float = 1.0,
                  U_max: float = 60.0, dU: float = 0.02) -> list:
    """Speed intervals [m/s] where the fixed closed loop is stable.

    A sweep in steps of ``dU`` from ``U_min`` finds sign changes of the
    closed-loop spectral abscissa; each edge is refined by Brent's method to
    1e-6 m/s. Windows narrower than ``dU`` can be missed: keep ``dU`` small.

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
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

    def abscissa(u):
        return float(np.max(closed_loop_poles(controller, u, model).real))

    return speed_ranges(abscissa, lambda s: s < 0, U_min, U_max, dU, xtol=1e-6)


def first_loss_speed(controller: FlapController, model: AeroelasticModel | None = None, U_min: float = 1.0,
                     U_max: float = 60.0, dU: float = 0.02) -> float:
    """First speed above ``U_min`` [m/s] where the fixed closed loop loses stability.

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    model : AeroelasticModel, optional
        Plant (default: the design model).
    U_min, U_max, dU : float
        Sweep limits and step [m/s].

    Returns
    -------
    float
        ``U_min`` itself if the loop is unstable there, ``inf`` if stable up
        to ``U_max`` [m/s].
    """
    r = stable_ranges(controller, model, U_min, U_max, dU)
    if not r or r[0][0] > U_min:
        return float(U_min)
    return float("inf") if r[0][1] >= U_max else float(r[0][1])


def pitch_response(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                   alpha0: float = math.radians(1.0), t_end: float = 5.0, dt: float = 1e-3):
    """Linear closed-loop response to an initial pitch ``alpha0`` [rad], everything else at rest.

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the design model).
    alpha0 : float
        Initial pitch angle [rad].
    t_end, dt : float
        Duration and output step [s].

    Returns
    -------
    control.TimeResponseData
        From ``control.initial_response`` of :func:`closed_loop`; outputs
        include ``hinge_moment`` [N m/m].
    """
    model = _check(controller, model)
    cl = closed_loop(controller, U, model, gust=False)
    x0 = np.zeros(cl.nstates)
    x0[cl.state_labels.index("plant_alpha")] = check_finite("alpha0", alpha0)
    t = np.arange(0.0, check_positive("t_end", t_end) + dt / 2, check_positive("dt", dt))
    return control.initial_response(cl, t, x0)


def peak_hinge_moment(controller: FlapController, speeds, model: AeroelasticModel | None = None,
                      alpha0: float = math.radians(1.0), t_end: float = 5.0) -> dict:
    """Peak ``|hinge_moment|`` [N m/m] after a pitch disturbance, at each of ``speeds`` [m/s].

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    speeds : iterable of float
        Airspeeds [m/s].
    model : AeroelasticModel, optional
        Plant (default: the design model).
    alpha0 : float
        Initial pitch angle [rad].
    t_end : float
        Duration of each response [s].

    Returns
    -------
    dict
        ``{"peak_Nm_per_m": max over speeds (nan if none), "per_speed": {U: peak}}``.
    """
    per = {}
    for U in speeds:
        r = pitch_response(controller, float(U), model, alpha0, t_end)
        per[float(U)] = float(np.max(np.abs(r.outputs[r.output_labels.index("hinge_moment")])))
    return {"peak_Nm_per_m": max(per.values()) if per else float("nan"), "per_speed": per}


def stiffness_map(controller: FlapController, speeds, flap_stiffness=tuple(i / 10 for i in range(11)),
                  model: AeroelasticModel | None = None) -> np.ndarray:
    """Closed-loop spectral abscissa [1/s] on a grid of effective flap stiffness x speed.

    Freeplay makes the flap spring act with any factor ``nu`` in [0, 1]
    (0 inside the gap); a freeplay-robust controller needs every entry < 0.

    Parameters
    ----------
    controller : FlapController
        Fixed continuous-time controller.
    speeds : sequence of float
        Airspeeds [m/s].
    flap_stiffness : sequence of float
        Factors ``nu`` [-].
    model : AeroelasticModel, optional
        Plant (default: the design model).

    Returns
    -------
    ndarray (n_nu, n_U)
    """
    model = _check(controller, model)
    return np.array([spectral_abscissa_sweep(controller, speeds, model.with_(flap_stiffness=float(nu)))
                     for nu in flap_stiffness])


def siso_root_locus(model: AeroelasticModel, U: float, signal: str, gains) -> dict:
    """Root locus of the proportional loop ``hinge_moment = -k * signal`` at ``U`` [m/s].

    Parameters
    ----------
    model : AeroelasticModel
        Plant.
    U : float
        Airspeed [m/s].
    signal : str
        Fed-back output of :func:`aeroctl.lti.to_statespace` (e.g. ``"alpha"``).
    gains : array_like
        Gains ``k`` [N m/m per unit of ``signal``], increasing, ``>= 0``.

    Returns
    -------
    dict
        ``gains``, ``loci`` (n_gains x n closed-loop poles [1/s], from
        ``control.root_locus_map``), ``poles`` and ``zeros`` of the channel
        [1/s] and ``stable`` (per gain, all poles in the left half plane).
    """
    U = check_positive("U", U)
    gains = np.asarray(gains, dtype=float)
    if gains.ndim != 1 or gains.size < 2 or np.any(gains < 0) or np.any(np.diff(gains) <= 0):
        raise ValueError("gains must be an increasing 1-D array of at least two values >= 0")
    P = to_statespace(model, U, name="plant")
    if signal not in P.output_labels:
        raise ValueError(f"signal must be one of {', '.join(P.output_labels)}; got {signal!r}")
    G = P[signal, "hinge_moment"]
    loci = control.root_locus_map(G, gains=gains).loci
    stable = [bool(np.all(np.linalg.eigvals(G.A - k * G.B @ G.C).real < 0)) for k in gains]
    return {"gains": gains, "loci": loci, "poles": G.poles(), "zeros": G.zeros(), "stable": stable}
