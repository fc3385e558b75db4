"""Linear response to Dryden vertical turbulence, open and closed loop: RMS of h, alpha, beta, hinge moment.

The gust ``w_g`` is the output of the Dryden shaping filter
(:func:`aeroctl.gusts.dryden_filter`) driven by unit-intensity white noise
``n``; the filter is put in series at the plant's ``gust`` input. For the
sampled loop the continuous process noise is sampled exactly (Van Loan:
``Q_d = int_0^Ts e^{A s} B_n B_n^T e^{A^T s} ds`` from one matrix
exponential), and the stationary covariance of the closed loop solves the
discrete Lyapunov equation ``X = A_cl X A_cl^T + G Q_d G^T``
(``scipy.linalg.solve_discrete_lyapunov``); for ``Ts = 0`` the continuous
one, ``A X + X A^T + B_n B_n^T = 0``. RMS values are ``sqrt`` of the
diagonal: at the sampling instants for the sampled loop.

The open loop (hinge-moment command zero) has a stationary response only
below the flutter speed; above it the RMS is reported as ``None``.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from aeroctl._validate import check_positive
from aeroctl.flap_controller import APPLIED, FlapController
from aeroctl.gusts import dryden_filter
from aeroctl.loop import DigitalLoop
from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import interconnect, is_stable, modal_equivalent

__all__ = ["gust_plant", "turbulence_rms"]

_SIGNALS = ("h", "alpha", "beta")


def gust_plant(model: AeroelasticModel, U: float, sigma: float, length_scale: float) -> control.StateSpace:
    """Continuous plant with the Dryden filter at its gust input (inputs ``hinge_moment``, ``white_noise``).

    Parameters
    ----------
    model : AeroelasticModel
        Plant (structural outputs: built on :func:`aeroctl.sampled.modal_equivalent`).
    U : float
        Airspeed [m/s].
    sigma : float
        RMS gust velocity [m/s].
    length_scale : float
        Turbulence length scale [m].

    Returns
    -------
    control.StateSpace
        States: the model's, then the filter's; outputs ``h, alpha, beta`` and rates.
    """
    P = to_statespace(modal_equivalent(model), U, gust=True)
    F = dryden_filter(sigma, length_scale, U)
    n, nf = P.nstates, F.nstates
    bu, bg = P.B[:, :1], P.B[:, 1:2]
    A = np.block([[P.A, bg @ F.C], [np.zeros((nf, n)), F.A]])
    B = np.block([[bu, bg @ F.D], [np.zeros((nf, 1)), F.B]])
    C = np.hstack([P.C, P.D[:, 1:2] @ F.C])
    D = np.hstack([P.D[:, :1], P.D[:, 1:2] @ F.D])
    return control.ss(A, B, C, D, inputs=["hinge_moment", "white_noise"], outputs=P.output_labels,
                      states=list(P.state_labels) + list(F.state_labels), name="gust_plant")


def _van_loan(A, B, Ts):
    n = A.shape[0]
    E = scipy.linalg.expm(np.block([[-A, B @ B.T], [np.zeros((n, n)), A.T]]) * Ts)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    return 0.5 * (Q + Q.T)


def _rms(X, rows):
    return {name: float(math.sqrt(max(r @ X @ r, 0.0))) for name, r in rows.items()}


def turbulence_rms(controller: FlapController | None, U: float, sigma: float = 1.0, length_scale: float = 1.0,
                   model: AeroelasticModel | None = None, loop: DigitalLoop | None = None) -> dict:
    """Stationary RMS of ``h`` [m], ``alpha``, ``beta`` [rad] and the hinge moment [N m/m] in Dryden turbulence.

    Parameters
    ----------
    controller : FlapController or None
        Fixed controller; None: the open loop (no hinge moment).
    U : float
        Airspeed [m/s].
    sigma : float
        RMS gust velocity [m/s].
    length_scale : float
        Dryden length scale [m].
    model : AeroelasticModel, optional
        Plant (default: the controller's model; required without a controller).
    loop : DigitalLoop, optional
        Loop (default: the controller's, else the default loop).

    Returns
    -------
    dict
        ``stable`` and ``rms`` (``h_m``, ``alpha_rad``, ``beta_rad``,
        ``hinge_moment_Nm_per_m`` at the flap, ``command_Nm_per_m``), or
        ``rms = None`` when the loop has no stationary response.
    """
    if controller is not None and not isinstance(controller, FlapController):
        raise TypeError(f"controller must be a FlapController or None, got {type(controller).__name__}")
    if model is None:
        if controller is None:
            raise ValueError("the open loop needs a model")
        model = controller.model
    loop = ((controller.loop if controller is not None else None) or DigitalLoop()) if loop is None else loop
    if not isinstance(loop, DigitalLoop):
        raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
    U = check_positive("U", U)
    Pc = gust_plant(model, U, sigma, length_scale)
    names = [s for s in (controller.inputs if controller is not None else _SIGNALS) if s != APPLIED]
    if any(s not in Pc.output_labels for s in names):
        raise ValueError(f"the turbulence response handles controllers of {', '.join(Pc.output_labels)} only")
    cont = loop.replace(Ts=0.0, delay_samples=0).discretize(Pc, outputs=names)  # servo in series, continuous
    n_c = cont.nstates
    P = loop.discretize(Pc, outputs=names)
    if controller is None:
        A, B_n, c_u = P.A, P.B[:, 1:], np.zeros((1, P.nstates))
    else:
        A, B_n, c_u = interconnect(controller, P, loop)
    n = A.shape[0]
    stable = is_stable(np.linalg.eigvals(A), loop.Ts)
    if loop.is_continuous:
        W = B_n @ B_n.T
    else:
        W = np.zeros((n, n))
        W[:n_c, :n_c] = _van_loan(cont.A, cont.B[:, 1:], loop.Ts)
    out = {"U_m_s": U, "stable": stable, "sigma_m_s": float(sigma), "length_scale_m": float(length_scale),
           "rms": None}
    if not stable:
        return out
    X = (scipy.linalg.solve_continuous_lyapunov(A, -W) if loop.is_continuous
         else scipy.linalg.solve_discrete_lyapunov(A, W))
    rows = {}
    for i, key in enumerate(("h_m", "alpha_rad", "beta_rad")):
        rows[key] = np.eye(n)[i]
    servo = loop.actuator()
    hinge = np.zeros(n)
    if servo is None:
        hinge = c_u[0] if not loop.delay_samples else np.eye(n)[P.state_labels.index("u_delay_1")]
    else:
        i0 = n_c - servo.nstates
        hinge[i0:n_c] = servo.C[0]
    rows["hinge_moment_Nm_per_m"] = hinge
    rows["command_Nm_per_m"] = c_u[0]
    out["rms"] = _rms(X, rows)
    return out
