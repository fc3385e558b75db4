"""Gain scheduling on measured airspeed: a family of digital LQGs interpolated between design speeds.

Every member is designed by :func:`aeroctl.controllers.digital.design_digital_lqg`
at its own speed (regulator and estimator at that speed, the same weights,
noise model and design flap stiffness). All members are realised in the
same state coordinates (the estimate of the plant in the inflow eigenmode
basis, the servo and the delay line), so the controller at a measured
speed ``U`` between two design speeds is the linear interpolation of their
matrices: the estimator then models the wing at (nearly) the speed it
flies at, and the regulator gain changes continuously.

Two checks, both linear (the saturation is not modelled):

* :func:`frozen_clearance`: the clearance analysis of the interpolated
  controller frozen at each speed of a grid (also between design speeds);
* :func:`ramp_response`: the loop while the airspeed ramps (the plant and
  the scheduled controller follow the speed sample by sample, piecewise
  constant on a 0.05 m/s grid), from a pitch disturbance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from aeroctl._validate import check_finite, check_positive
from aeroctl.clearance import WORST_KEYS, clearance, worst_case
from aeroctl.controllers.digital import DLQG_VARIANTS, design_digital_lqg
from aeroctl.flap_controller import FlapController
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import closed_loop_matrix

__all__ = ["SCHEDULE_DEFAULTS", "ScheduledController", "design_scheduled_lqg", "frozen_clearance", "ramp_response"]

#: Weights, noise and design flap stiffness of the members: the "margins" tuning of the fixed digital LQG
#: (local designs with the fixed "clearance" tuning keep only 3 dB of gain margin; see designs/control.md).
SCHEDULE_DEFAULTS = {"weights": DLQG_VARIANTS["margins"]["weights"], "noise": DLQG_VARIANTS["margins"]["noise"],
                     "flap_stiffness": DLQG_VARIANTS["margins"]["design"]["flap_stiffness"]}
#: The worst values :func:`frozen_clearance` reports: those of :func:`aeroctl.clearance.clearance` but the
#: one-sided gain margins (``gain_margin_dB`` is already the smaller of the two).
_FROZEN_WORST_KEYS = tuple(k for k in WORST_KEYS if k not in ("gain_margin_up_dB", "gain_margin_down_dB"))


@dataclass(frozen=True)
class ScheduledController:
    """Discrete controllers at increasing design speeds, interpolated linearly in between.

    Attributes
    ----------
    speeds_m_s : tuple of float
        Design speeds [m/s], increasing.
    members : tuple of FlapController
        One controller per speed, same inputs, loop and state dimension.
    """

    speeds_m_s: tuple
    members: tuple

    def __post_init__(self):
        speeds = tuple(float(u) for u in self.speeds_m_s)
        if len(speeds) < 2 or len(speeds) != len(self.members) or np.any(np.diff(speeds) <= 0):
            raise ValueError("a schedule needs at least two increasing speeds, one controller each")
        first = self.members[0]
        for c in self.members:
            if not isinstance(c, FlapController) or not c.is_discrete:
                raise TypeError("every member must be a discrete FlapController")
            if c.inputs != first.inputs or c.loop != first.loop or c.sys.nstates != first.sys.nstates:
                raise ValueError("members must share inputs, loop and state dimension")
        object.__setattr__(self, "speeds_m_s", speeds)
        object.__setattr__(self, "members", tuple(self.members))

    @property
    def loop(self) -> DigitalLoop:
        """The loop of the members."""
        return self.members[0].loop

    def at(self, U: float) -> FlapController:
        """The scheduled controller frozen at the measured airspeed ``U`` [m/s] (clamped to the design range).

        Parameters
        ----------
        U : float
            Measured airspeed [m/s].
        """
        U = min(max(check_positive("U", U), self.speeds_m_s[0]), self.speeds_m_s[-1])
        i = int(np.clip(np.searchsorted(self.speeds_m_s, U) - 1, 0, len(self.speeds_m_s) - 2))
        lo, hi = self.members[i], self.members[i + 1]
        w = (U - self.speeds_m_s[i]) / (self.speeds_m_s[i + 1] - self.speeds_m_s[i])
        mats = [(1 - w) * np.asarray(a) + w * np.asarray(b) for a, b in zip((lo.sys.A, lo.sys.B, lo.sys.C, lo.sys.D),
                                                                            (hi.sys.A, hi.sys.B, hi.sys.C, hi.sys.D))]
        sys = control.ss(*mats, lo.sys.dt, inputs=lo.inputs, outputs=["hinge_moment"], name="scheduled")
        info = dict(lo.info, scheduled_at_m_s=U)
        return lo.with_(sys=sys, design_speed_m_s=U, info=info)


def design_scheduled_lqg(model: AeroelasticModel, speeds, loop: DigitalLoop | None = None,
                         weights: dict | None = None, noise: dict | None = None,
                         flap_stiffness: float | None = None) -> ScheduledController:
    """A digital LQG at each of ``speeds`` [m/s] (regulator and estimator there), as one schedule.

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    speeds : sequence of float
        Design speeds [m/s], increasing, at least two.
    loop : DigitalLoop, optional
        Loop (default :class:`~aeroctl.loop.DigitalLoop`).
    weights, noise : dict, optional
        See :func:`~aeroctl.controllers.digital.design_digital_lqg` (default: :data:`SCHEDULE_DEFAULTS`).
    flap_stiffness : float, optional
        Design flap-stiffness factor [-] (default: :data:`SCHEDULE_DEFAULTS`).
    """
    speeds = [check_positive("speed", u) for u in speeds]
    weights = SCHEDULE_DEFAULTS["weights"] if weights is None else weights
    noise = SCHEDULE_DEFAULTS["noise"] if noise is None else noise
    flap_stiffness = SCHEDULE_DEFAULTS["flap_stiffness"] if flap_stiffness is None else flap_stiffness
    members = [design_digital_lqg(model, U, loop, weights=weights, U_observer=U, noise=noise,
                                  flap_stiffness=flap_stiffness) for U in speeds]
    return ScheduledController(speeds_m_s=tuple(speeds), members=tuple(members))


def frozen_clearance(schedule: ScheduledController, speeds, model: AeroelasticModel | None = None,
                     nu0: bool = True) -> dict:
    """:func:`aeroctl.clearance.clearance` with the scheduled controller frozen at each airspeed [m/s].

    Parameters
    ----------
    schedule : ScheduledController
        The schedule.
    speeds : sequence of float
        Airspeeds [m/s] (the controller is scheduled on each).
    model : AeroelasticModel, optional
        Plant (default: the members' model).
    nu0 : bool
        Also check the flap spring lost.

    Returns
    -------
    dict
        As :func:`aeroctl.clearance.clearance`, but ``worst`` leaves out the
        one-sided gain margins.
    """
    rows = [clearance(schedule.at(U), [U], model=model, nu0=nu0)["rows"][0] for U in speeds]
    return {"rows": rows, "worst": worst_case(rows, _FROZEN_WORST_KEYS, nu0=nu0)}


def ramp_response(schedule: ScheduledController, U_start: float, U_end: float, duration: float,
                  model: AeroelasticModel | None = None, alpha0: float = math.radians(0.1),
                  dU_grid: float = 0.05) -> dict:
    """Linear loop while the airspeed ramps from ``U_start`` to ``U_end`` [m/s] in ``duration`` [s].

    Parameters
    ----------
    schedule : ScheduledController
        The schedule (scheduled on the true airspeed).
    U_start, U_end : float
        Ramp ends [m/s].
    duration : float
        Ramp time [s]; the run lasts ``duration`` plus 2 s at ``U_end``.
    model : AeroelasticModel, optional
        Plant (default: the members' model).
    alpha0 : float
        Initial pitch [rad].
    dU_grid : float
        Speed resolution of the piecewise-constant plant and controller [m/s].

    Returns
    -------
    dict
        ``t`` [s], ``U`` [m/s] and ``alpha`` [rad] at each sample;
        ``peak_alpha_rad``, ``final_alpha_rad`` (largest ``|alpha|`` in the
        last second) and ``decayed`` (final below ``alpha0``).
    """
    U0, U1 = check_positive("U_start", U_start), check_positive("U_end", U_end)
    duration, dU_grid = check_positive("duration", duration), check_positive("dU_grid", dU_grid)
    alpha0 = check_finite("alpha0", alpha0)
    loop = schedule.loop
    Ts = loop.Ts
    n = int(round((duration + 2.0) / Ts)) + 1
    t = np.arange(n) * Ts
    U = U0 + (U1 - U0) * np.clip(t / duration, 0.0, 1.0)
    cache = {}
    x = None
    alpha = np.empty(n)
    for k in range(n):
        key = round(U[k] / dU_grid)
        if key not in cache:
            Uq = max(key * dU_grid, 1e-3)
            ctrl = schedule.at(Uq)
            A = closed_loop_matrix(ctrl, Uq, model)
            cache = {key: A}
        A = cache[key]
        if x is None:
            x = np.zeros(A.shape[0])
            x[1] = alpha0
        alpha[k] = x[1]
        x = A @ x
    last = t >= t[-1] - 1.0
    final = float(np.abs(alpha[last]).max())
    return {"t": t, "U": U, "alpha": alpha, "peak_alpha_rad": float(np.abs(alpha).max()),
            "final_alpha_rad": final, "decayed": bool(final < abs(alpha0))}
