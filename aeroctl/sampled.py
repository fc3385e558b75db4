"""The linear loop of a flap controller in its digital loop: discrete plant, closed loop, broken loop.

Everything here is linear algebra on the loop of :mod:`aeroctl.loop`
(sampling with a zero-order hold, computation delay, servo; no saturation):

* :func:`modal_equivalent`: the full Peters model written in its inflow
  eigenmode basis (the eigenmode ROM with every mode kept, ``M = N``): the
  same transfer function, a realisation with ``||A||`` about 2e4 instead of
  7e7 and a state basis whose condition number is about 4e2 instead of 1e6.
  Discretisation and Riccati equations are done on it.
* :func:`sampled_plant`: the plant the control law sees (``control.c2d`` +
  servo + delay, :meth:`aeroctl.loop.DigitalLoop.discretize`).
* :func:`sampled_controller`: the controller as it runs (a continuous one is
  sampled by zero-order hold at ``Ts``, as :class:`aeroctl.simulate.LinearPolicy` does).
* :func:`closed_loop_matrix` / :func:`closed_loop_poles`: plant + controller,
  the estimator fed the applied command (input ``hinge_moment_applied``).
* :func:`broken_loop`: the loop opened at the command (between the control
  law and the digital-to-analogue stage), the SISO transfer function the
  stability margins are taken on.
* :func:`damping_ratios`: ``zeta = -Re(s) / |s|`` with ``s = ln(z) / Ts``.

A continuous loop (``Ts = 0``) gives the same objects in continuous time.
"""

from __future__ import annotations

import functools
import math

import control
import numpy as np

from aeroctl._validate import check_positive
from aeroctl.flap_controller import APPLIED, FlapController
from aeroctl.loop import DigitalLoop
from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel

__all__ = ["resolve_loop", "modal_equivalent", "sampled_plant", "sampled_controller", "interconnect",
           "closed_loop_matrix", "closed_loop_poles", "pitch_command", "broken_loop", "damping_ratios", "is_stable"]


@functools.lru_cache(maxsize=32)
def _modal(model: AeroelasticModel) -> AeroelasticModel:
    return model.with_(kind="rom", M=model.N)


def modal_equivalent(model: AeroelasticModel) -> AeroelasticModel:
    """The model in the inflow eigenmode basis: ``kind="rom"`` with ``M = N`` for a full Peters model.

    The transfer function is the Peters model's (every aerodynamic
    eigenmode kept; the two agree to about 1e-7 relative, the round-off of
    the Peters realisation); ROMs are returned unchanged.

    Parameters
    ----------
    model : AeroelasticModel
        Any model.
    """
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    return _modal(model) if model.kind == "peters" else model


def _signals(controller: FlapController) -> list:
    return [s for s in controller.inputs if s != APPLIED]


def sampled_plant(model: AeroelasticModel, U: float, loop: DigitalLoop, outputs=None,
                  extra_delay: float = 0.0) -> control.StateSpace:
    """The plant a control law sees in ``loop``: servo in series, ZOH-sampled, delayed command.

    Parameters
    ----------
    model : AeroelasticModel
        Plant. Outputs among ``h, alpha, beta`` and rates are taken from
        :func:`modal_equivalent` (same transfer function, well conditioned);
        outputs naming aerodynamic states use ``model``'s own states.
    U : float
        Airspeed [m/s].
    loop : DigitalLoop
        Sample time, delay, servo.
    outputs : sequence of str, optional
        Measured signals (default: the loop's sensors).
    extra_delay : float
        Additional command delay [s] (see :meth:`aeroctl.loop.DigitalLoop.discretize`).

    Returns
    -------
    control.StateSpace
        Inputs ``hinge_moment`` (the command entering the delay line) and
        ``gust`` [m/s]; outputs ``outputs``; discrete with ``dt = Ts`` (continuous for ``Ts = 0``).
    """
    if not isinstance(loop, DigitalLoop):
        raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
    U = check_positive("U", U)
    outputs = list(loop.sensors if outputs is None else outputs)
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    structural = set(model.structural_state_names)
    full = any(s not in structural for s in outputs)
    plant = to_statespace(model if full else modal_equivalent(model), U, gust=True, aero_outputs=full)
    return loop.discretize(plant, outputs=outputs, extra_delay=extra_delay)


def sampled_controller(controller: FlapController, loop: DigitalLoop) -> control.StateSpace:
    """The controller as it runs in ``loop`` (a continuous one ZOH-sampled at ``Ts``; discrete ones as they are).

    Parameters
    ----------
    controller : FlapController
        The controller.
    loop : DigitalLoop
        Its loop; for ``Ts = 0`` the controller must be continuous.
    """
    if not isinstance(controller, FlapController):
        raise TypeError(f"controller must be a FlapController, got {type(controller).__name__}")
    sys = controller.sys
    if controller.is_discrete:
        if loop.is_continuous or not math.isclose(sys.dt, loop.Ts):
            raise ValueError(f"the controller samples every {sys.dt} s but the loop has Ts={loop.Ts} s")
        return sys
    if loop.is_continuous or not sys.nstates:
        return sys if loop.is_continuous else control.ss(sys.A, sys.B, sys.C, sys.D, loop.Ts,
                                                          inputs=sys.input_labels, outputs=sys.output_labels)
    return control.c2d(sys, loop.Ts, method="zoh")


def resolve_loop(controller, loop=None) -> DigitalLoop:
    """The loop an analysis of ``controller`` runs in: ``loop`` if given, else the controller's own, else
    the default :class:`DigitalLoop`.

    Parameters
    ----------
    controller : FlapController
        The controller.
    loop : DigitalLoop, optional
        An explicit loop.

    Raises
    ------
    TypeError
        ``controller`` is not a FlapController or ``loop`` not a DigitalLoop.
    """
    if not isinstance(controller, FlapController):
        raise TypeError(f"controller must be a FlapController, got {type(controller).__name__}")
    loop = (controller.loop or DigitalLoop()) if loop is None else loop
    if not isinstance(loop, DigitalLoop):
        raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
    return loop


def _parts(controller, P, loop):
    """Controller matrices split into the measured and the applied-command inputs, checked against ``P``."""
    names = _signals(controller)
    if list(P.output_labels[:len(names)]) != names:
        raise ValueError(f"the plant's first outputs must be the controller's inputs {names}")
    if np.any(P.D[:, 0]):
        raise ValueError("the sampled plant has a direct feedthrough of the command; the loop is not causal")
    K = sampled_controller(controller, loop)
    iy = [controller.inputs.index(s) for s in names]
    has_u = APPLIED in controller.inputs
    Ba = K.B[:, [controller.inputs.index(APPLIED)]] if has_u else np.zeros((K.nstates, 1))
    if has_u and K.D[0, controller.inputs.index(APPLIED)] != 0:
        raise ValueError("the controller's output may not depend directly on hinge_moment_applied")
    return K, K.B[:, iy], Ba, K.D[:, iy]


def interconnect(controller: FlapController, P: control.StateSpace, loop: DigitalLoop):
    """Closed-loop matrices of ``controller`` on a sampled plant ``P`` (first input: the command).

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    P : control.StateSpace
        Plant as :func:`sampled_plant` returns it (its first outputs are the
        controller's measured inputs, in order; further outputs are ignored).
    loop : DigitalLoop
        The loop (sample time of ``P``).

    Returns
    -------
    (ndarray, ndarray, ndarray)
        ``A_cl`` (states: plant then controller), ``B_cl`` (the plant's
        other inputs, e.g. ``gust``, into the closed loop) and ``c_u``, the
        row giving the command ``u = c_u x_cl``.
    """
    K, By, Ba, Dy = _parts(controller, P, loop)
    ny = By.shape[1]
    A, b, C = P.A, P.B[:, :1], P.C[:ny]
    A_cl = np.block([[A + b @ Dy @ C, b @ K.C], [(By + Ba @ Dy) @ C, K.A + Ba @ K.C]])
    B_cl = np.vstack([P.B[:, 1:], np.zeros((K.nstates, P.ninputs - 1))])
    c_u = np.hstack([Dy @ C, K.C])
    return A_cl, B_cl, c_u


def closed_loop_matrix(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                       loop: DigitalLoop | None = None, extra_delay: float = 0.0) -> np.ndarray:
    """State matrix of the linear loop (plant, servo, delay, controller) at ``U`` [m/s].

    With the sampled plant ``x+ = A x + b u``, ``y = C x`` and the controller
    ``x_k+ = A_k x_k + B_y y + b_a u``, ``u = C_k x_k + D_y y`` (``b_a``: the
    estimator's applied-command input):

    .. math:: A_{cl} = \\begin{bmatrix} A + b D_y C & b C_k \\\\ (B_y + b_a D_y) C & A_k + b_a C_k \\end{bmatrix}

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model), e.g. with ``flap_stiffness=0``.
    loop : DigitalLoop, optional
        Loop (default: the controller's, else the default :class:`DigitalLoop`).
    extra_delay : float
        Additional command delay [s] beyond the loop's (delay margins).

    Returns
    -------
    ndarray
        Discrete (``x_{k+1} = A_cl x_k``) or, for ``Ts = 0``, continuous state matrix.
    """
    loop = resolve_loop(controller, loop)
    model = controller.model if model is None else model
    P = sampled_plant(model, U, loop, outputs=_signals(controller), extra_delay=extra_delay)
    return interconnect(controller, P, loop)[0]


def closed_loop_poles(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                      loop: DigitalLoop | None = None) -> np.ndarray:
    """Eigenvalues of :func:`closed_loop_matrix` (``z`` for a sampled loop, ``s`` [1/s] for ``Ts = 0``).

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's, else the default :class:`DigitalLoop`).
    """
    return np.linalg.eigvals(closed_loop_matrix(controller, U, model, loop))


def broken_loop(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                loop: DigitalLoop | None = None) -> control.StateSpace:
    """The loop opened at the command: ``L`` with the closed loop ``1 + L = 0`` (negative feedback).

    The break is between the control law and the digital-to-analogue stage:
    the test signal ``v`` enters the delay line (and the estimator's
    applied-command input), and ``L = -u / v``. Gain and phase margins of the
    real loop are margins of ``L``.

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's, else the default :class:`DigitalLoop`).

    Returns
    -------
    control.StateSpace
        SISO, input ``hinge_moment_test``, output ``loop_return``; discrete
        (``dt = Ts``) or continuous.
    """
    loop = resolve_loop(controller, loop)
    model = controller.model if model is None else model
    P = sampled_plant(model, U, loop, outputs=_signals(controller))
    K, By, Ba, Dy = _parts(controller, P, loop)
    A, b, C = P.A, P.B[:, :1], P.C
    n, nk = A.shape[0], K.nstates
    AL = np.block([[A, np.zeros((n, nk))], [By @ C, K.A]])
    BL = np.vstack([b, Ba])
    CL = -np.hstack([Dy @ C, K.C])
    dt = () if loop.is_continuous else (loop.Ts,)
    return control.ss(AL, BL, CL, np.zeros((1, 1)), *dt, inputs=["hinge_moment_test"], outputs=["loop_return"])


def damping_ratios(poles, Ts: float) -> np.ndarray:
    """Damping ratio of each pole [-]: ``-Re(s) / |s|`` with ``s = ln(z) / Ts`` (``s`` itself for ``Ts = 0``).

    Poles at ``z = 0`` (pure delays) count as ``zeta = 1``.

    Parameters
    ----------
    poles : array_like
        Poles ``z`` (sampled) or ``s`` [1/s] (continuous).
    Ts : float
        Sample time [s] (0: continuous).
    """
    p = np.asarray(poles, dtype=complex)
    if Ts > 0:
        zero = np.abs(p) < 1e-300
        s = np.where(zero, -1.0, np.log(np.where(zero, 1.0, p)) / Ts)
    else:
        s = p
    mag = np.abs(s)
    return np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 1.0)


def is_stable(poles, Ts: float) -> bool:
    """True when every pole is inside the unit circle (``Ts > 0``) or in the open left half plane.

    Parameters
    ----------
    poles : array_like
        Closed-loop poles.
    Ts : float
        Sample time [s] (0: continuous).
    """
    p = np.asarray(poles)
    return bool(np.all(np.abs(p) < 1.0)) if Ts > 0 else bool(np.all(p.real < 0))


def pitch_command(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                  loop: DigitalLoop | None = None, alpha0: float = math.radians(1.0), t_end: float = 5.0) -> dict:
    """Linear loop (no saturation) after an initial pitch ``alpha0`` [rad]: the hinge-moment demand.

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's); ``Ts > 0``.
    alpha0 : float
        Initial pitch [rad]; every other state at rest.
    t_end : float
        Duration [s].

    Returns
    -------
    dict
        ``t`` [s], ``u`` the command at each sample [N m/m], ``alpha`` [rad]
        and ``peak_Nm_per_m`` (largest ``|u|``).
    """
    loop = resolve_loop(controller, loop)
    if loop.is_continuous:
        raise ValueError("pitch_command runs a sampled loop; for Ts = 0 use aeroctl.feedback.pitch_response")
    model = controller.model if model is None else model
    P = sampled_plant(model, check_positive("U", U), loop, outputs=_signals(controller))
    A_cl, _, c_u = interconnect(controller, P, loop)
    n = int(round(check_positive("t_end", t_end) / loop.Ts)) + 1
    x = np.zeros(A_cl.shape[0])
    x[1] = float(alpha0)  # structural states come first: h, alpha, ...
    u, alpha = np.empty(n), np.empty(n)
    for k in range(n):
        u[k], alpha[k] = c_u[0] @ x, x[1]
        x = A_cl @ x
    return {"t": np.arange(n) * loop.Ts, "u": u, "alpha": alpha, "peak_Nm_per_m": float(np.abs(u).max())}
