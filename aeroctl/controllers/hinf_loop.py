"""H-infinity flap controller for the digital loop: servo and delay in the generalized plant, then sampled.

The generalized plant of :func:`aeroctl.controllers.hinf.generalized_plant`
(gust, hinge-moment noise, sensor noise -> weighted structural states and
command) gets the loop's actuator path in series at its control input:
the servo and a Pade approximant of the loop's dead time, the computation
delay plus half a sample for the zero-order hold
(``delay_samples Ts + Ts / 2``). The continuous controller of that plant
(slycot ``sb10ad`` through :func:`aeroctl.controllers.hinf.hinf_controller`)
is discretised by the bilinear (Tustin) map at ``Ts`` and then checked in
the sampled loop itself (:mod:`aeroctl.sampled`: ZOH plant, servo, the
real delay line): the first back-off factor of gamma whose discrete
controller keeps the sampled loop stable over the speed band is taken.
"""

from __future__ import annotations

import math

import control
import numpy as np

from aeroctl._validate import check_int, check_positive
from aeroctl.controllers.hinf import (
    BACKOFF_FACTORS,
    backed_off_controllers,
    check_factors,
    generalized_plant,
    resolve_stable_band,
)
from aeroctl.flap_controller import MEASURED, FlapController
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.norms import hinf_norm
from aeroctl.sampled import closed_loop_poles

__all__ = ["HINF_LOOP_WEIGHTS", "actuator_path", "loop_generalized_plant", "design_hinf_digital"]

#: Overrides of :data:`aeroctl.controllers.hinf.HINF_DEFAULTS` for the loop design: half the sensor noise
#: and three times the hinge-moment input noise (the only setting of a 3 x 4 x 3 x 2 grid of design speed,
#: sensor noise, input noise and u_max that stays stable from 1 m/s to 1.2 U_f with the largest gain
#: margin; see designs/control.md).
HINF_LOOP_WEIGHTS = {"noise_h": 2e-4, "noise_alpha": math.radians(0.1), "noise_beta": math.radians(0.1),
                     "input_noise": 0.3}


def actuator_path(loop: DigitalLoop, pade_order: int = 3) -> control.StateSpace:
    """Servo times a Pade approximant of ``delay_samples Ts + Ts / 2`` [s] (SISO, unit static gain).

    Parameters
    ----------
    loop : DigitalLoop
        Sampled loop.
    pade_order : int
        Order of the Pade approximant of the dead time.
    """
    if not isinstance(loop, DigitalLoop) or loop.is_continuous:
        raise ValueError("actuator_path needs a sampled DigitalLoop (Ts > 0)")
    pade_order = check_int("pade_order", pade_order, 1, 10)
    num, den = control.pade(loop.delay_samples * loop.Ts + loop.Ts / 2, pade_order)
    path = control.ss(control.tf(num, den))
    servo = loop.actuator()
    return path if servo is None else control.series(path, control.ss(servo.A, servo.B, servo.C, servo.D))


def loop_generalized_plant(model: AeroelasticModel, U: float, loop: DigitalLoop, weights: dict | None = None,
                           pade_order: int = 3) -> control.StateSpace:
    """The generalized plant at ``U`` [m/s] with :func:`actuator_path` at its control input.

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    U : float
        Design airspeed [m/s].
    loop : DigitalLoop
        Sampled loop.
    weights : dict, optional
        Overrides of :data:`aeroctl.controllers.hinf.HINF_DEFAULTS`.
    pade_order : int
        Order of the dead-time approximant.

    Returns
    -------
    control.StateSpace
        Same inputs and outputs as :func:`~aeroctl.controllers.hinf.generalized_plant`
        (the weighted command ``z_u`` is the command itself, before the servo).
    """
    P = generalized_plant(model, U, weights)
    a = actuator_path(loop, pade_order)
    n, na = P.nstates, a.nstates
    bu = P.B[:, -1:]
    A = np.block([[P.A, bu @ a.C], [np.zeros((na, n)), a.A]])
    B = np.block([[P.B[:, :-1], bu @ a.D], [np.zeros((na, P.ninputs - 1)), a.B]])
    C = np.hstack([P.C, np.zeros((P.noutputs, na))])
    return control.ss(A, B, C, P.D, inputs=P.input_labels, outputs=P.output_labels, name="loop_generalized_plant")


def design_hinf_digital(model: AeroelasticModel, U: float, loop: DigitalLoop | None = None,
                        weights: dict | None = None, factors=BACKOFF_FACTORS, stable_band="default",
                        band_points: int = 25, pade_order: int = 3) -> FlapController:
    """H-infinity controller designed with the loop's servo and delay, discretised and checked in the sampled loop.

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    U : float
        Design airspeed [m/s].
    loop : DigitalLoop, optional
        Sampled loop (default :class:`~aeroctl.loop.DigitalLoop`).
    weights : dict, optional
        Overrides of :data:`aeroctl.controllers.hinf.HINF_DEFAULTS` (default :data:`HINF_LOOP_WEIGHTS`).
    factors : sequence of float
        Multiples of the optimal gamma tried in order (each > 1).
    stable_band : (float, float) or "default"
        Airspeeds [m/s] over which the sampled loop must be stable
        (``band_points`` speeds); "default": 1 m/s to 1.2 U_f of ``model``.
    band_points : int
        Speeds of the band check.
    pade_order : int
        Order of the dead-time approximant.

    Returns
    -------
    FlapController
        ``kind="hinf"``, discrete (``dt = Ts``), inputs ``h, alpha, beta``;
        ``info`` holds ``gamma_opt``, ``gamma_reported``, ``gamma_achieved``
        and ``gamma_system_norm`` (closed-loop norm of the continuous design
        on the loop's generalized plant, dense sweep and ``control.system_norm``),
        ``backoff``, ``meets_stable_band`` and ``tried``.
    """
    loop = DigitalLoop() if loop is None else loop
    U = check_positive("U", U)
    factors = check_factors(factors)
    band = resolve_stable_band(model, stable_band)
    if band is None:
        raise ValueError("stable_band must be (U_lo, U_hi) or 'default': the digital design is verified over it")
    speeds = np.linspace(band[0], band[1], check_int("band_points", band_points, 2))
    weights = dict(HINF_LOOP_WEIGHTS) if weights is None else weights
    P = loop_generalized_plant(model, U, loop, weights, pade_order)
    tried, first = [], None
    for f, K, gam, gamma_opt in backed_off_controllers(P, factors, tried):
        norm = hinf_norm(P.lft(K, nu=1, ny=len(MEASURED)))  # the continuous design's closed-loop norm
        Kd = control.c2d(K, loop.Ts, method="tustin")
        sys = control.ss(Kd.A, Kd.B, Kd.C, Kd.D, loop.Ts, inputs=list(MEASURED), outputs=["hinge_moment"],
                         name="hinf_digital")
        info = {"gamma_opt": gamma_opt, "gamma_reported": gam, "gamma_achieved": norm.sweep,
                "gamma_system_norm": norm.system_norm, "backoff": f, "stable_band_m_s": list(band),
                "pade_order": pade_order, "digital": True}
        ctrl = FlapController(sys=sys, kind="hinf", design_speed_m_s=U, model=model, info=info, loop=loop)
        rho = max(float(np.abs(closed_loop_poles(ctrl, float(u))).max()) for u in speeds)
        tried.append([f, rho])
        if first is None:
            first = ctrl
        if rho < 1:
            info["meets_stable_band"] = True
            info["tried"] = tried
            return ctrl
    if first is None:
        raise ValueError(f"no H-infinity controller at U={U}: tried {tried}")
    return first.with_(info=dict(first.info, meets_stable_band=False, tried=tried))

