"""Clearance of a fixed flap controller: margin tables over airspeed, damping-floor stable ranges, requirements.

Built on :mod:`aeroctl.margins` (the margins at one airspeed):

* :func:`clearance`: :func:`~aeroctl.margins.loop_margins` at each airspeed,
  stability with the flap spring lost, and the worst values (:func:`worst_case`);
* :func:`stable_ranges`: the speed intervals where every closed-loop damping
  ratio is above a floor (default 0.5 %), not merely ``|z| < 1``;
* :func:`sampled_first_loss`: first loss of stability per effective flap stiffness;
* :func:`requirement_check`: which of :data:`REQUIREMENTS` a table meets
  (MIL-F-9490D style: +-6 dB, 45 deg at the key speeds).
"""

from __future__ import annotations

import math

from aeroctl._ranges import speed_ranges, sweep_limits
from aeroctl._validate import check_finite, check_positive
from aeroctl.flap_controller import FlapController
from aeroctl.loop import DigitalLoop
from aeroctl.margins import loop_margins, min_damping
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import closed_loop_poles, is_stable, resolve_loop

__all__ = ["REQUIREMENTS", "DAMPING_FLOOR", "MARGIN_BAND", "KEY_RATIOS", "WORST_KEYS", "clearance", "worst_case",
           "stable_ranges", "sampled_first_loss", "requirement_check"]

#: Default damping floor of a "stable" speed range [-] (0.5 %).
DAMPING_FLOOR = 0.005
#: Clearance requirements: gain margin [dB] (both directions), phase margin at the key speeds and
#: everywhere [deg], disk gain / phase margins [dB, deg], delay margin [s], damping floor [-].
REQUIREMENTS = {"gain_margin_dB": 6.0, "phase_margin_deg": 45.0, "phase_margin_floor_deg": 35.0,
                "disk_gain_margin_dB": 5.5, "disk_phase_margin_deg": 33.0, "delay_margin_s": 2.5e-3,
                "min_damping_ratio": DAMPING_FLOOR}
#: The speed band [U_f] over which the margin requirements apply.
MARGIN_BAND = (0.1, 1.2)
#: Speeds [U_f] at which the phase margin must reach the full requirement.
KEY_RATIOS = (0.5, 1.0, 1.2)


def stable_ranges(controller: FlapController, model: AeroelasticModel | None = None,
                  loop: DigitalLoop | None = None, U_min: float = 1.0, U_max: float = 60.0, dU: float = 0.05,
                  damping_floor: float = DAMPING_FLOOR) -> list:
    """Speed intervals [m/s] where every closed-loop damping ratio is at least ``damping_floor``.

    A sweep in steps of ``dU`` from ``U_min``; each edge is refined by
    Brent's method to 1e-5 m/s. Windows narrower than ``dU`` can be missed.

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's).
    U_min, U_max, dU : float
        Sweep limits and step [m/s].
    damping_floor : float
        Smallest accepted damping ratio [-] (0: plain stability).

    Returns
    -------
    list of (float, float)
        Intervals ``(lo, hi)``; ``hi = U_max`` if the floor still holds there.
    """
    U_min, U_max, dU = sweep_limits(U_min, U_max, dU)
    floor = check_finite("damping_floor", damping_floor)
    if not 0 <= floor < 1:
        raise ValueError(f"damping_floor must be in [0, 1), got {floor}")

    def excess(u):
        return min_damping(controller, u, model, loop) - floor

    return speed_ranges(excess, lambda g: g >= 0, U_min, U_max, dU, xtol=1e-5)


def sampled_first_loss(controller: FlapController, nu_grid=tuple(i / 10 for i in range(11)), U_min: float = 1.0,
                       U_max: float = 60.0, dU: float = 0.25) -> dict:
    """First loss of stability [m/s] from ``U_min`` in the sampled loop, for each effective flap stiffness.

    Parameters
    ----------
    controller : FlapController
        Fixed controller (analysed in its loop).
    nu_grid : sequence of float
        Flap-stiffness factors ``nu`` [-] (0: spring lost, inside the freeplay gap).
    U_min, U_max, dU : float
        Sweep limits and step [m/s] (edges refined by Brent's method).

    Returns
    -------
    dict
        ``per_nu`` ({nu: speed}; ``U_min`` if unstable there, ``inf`` if
        stable up to ``U_max``, as :func:`aeroctl.feedback.first_loss_speed`
        for the continuous loop) and ``worst_m_s`` (the minimum).
    """
    per = {}
    for nu in nu_grid:
        r = stable_ranges(controller, controller.model.with_(flap_stiffness=float(nu)), U_min=U_min, U_max=U_max,
                          dU=dU, damping_floor=0.0)
        per[float(nu)] = (float(U_min) if not r or r[0][0] > U_min else
                          math.inf if r[0][1] >= U_max else float(r[0][1]))
    return {"per_nu": per, "worst_m_s": min(per.values())}


#: The keys of a :func:`~aeroctl.margins.loop_margins` row that :func:`worst_case` summarises by their minimum.
WORST_KEYS = ("gain_margin_dB", "gain_margin_up_dB", "gain_margin_down_dB", "phase_margin_deg", "delay_margin_s",
              "disk_gain_margin_dB", "disk_phase_margin_deg", "min_damping_ratio")


def worst_case(rows, keys=WORST_KEYS, nu0: bool = True) -> dict:
    """The worst values over clearance rows: the minimum of each of ``keys``, and whether every row is stable.

    Parameters
    ----------
    rows : sequence of dict
        :func:`~aeroctl.margins.loop_margins` rows (with ``nu0_stable`` if ``nu0``), at least one.
    keys : sequence of str
        The margins [dB, deg, s] and damping ratio [-] to take the minimum of.
    nu0 : bool
        Also report ``nu0_all_stable`` (every row's ``nu0_stable``).

    Returns
    -------
    dict
        ``{key: min over rows (float)}`` for each of ``keys``, then
        ``all_stable`` [and ``nu0_all_stable``].
    """
    rows = list(rows)
    if not rows:
        raise ValueError("rows must hold at least one clearance row")
    worst = {key: float(min(r[key] for r in rows)) for key in keys}
    worst["all_stable"] = all(r["stable"] for r in rows)
    if nu0:
        worst["nu0_all_stable"] = all(r["nu0_stable"] for r in rows)
    return worst


def clearance(controller: FlapController, speeds, model: AeroelasticModel | None = None,
              loop: DigitalLoop | None = None, nu0: bool = True) -> dict:
    """:func:`loop_margins` at each airspeed, the flap-spring-lost check, and the worst values.

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    speeds : sequence of float
        Airspeeds [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's).
    nu0 : bool
        Also check stability with ``flap_stiffness = 0`` at each speed
        (key ``nu0_stable`` per row).

    Returns
    -------
    dict
        ``rows`` (one :func:`loop_margins` dict per speed, plus
        ``nu0_stable``) and ``worst`` (the minimum of each margin and of the
        damping ratio over the rows, ``all_stable``, ``nu0_all_stable``).
    """
    model = controller.model if model is None else model
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    speeds = [check_positive("speed", u) for u in speeds]
    if not speeds:
        raise ValueError("speeds must hold at least one airspeed")
    loop = resolve_loop(controller, loop)
    model0 = model.with_(flap_stiffness=0.0)
    rows = []
    for U in speeds:
        row = loop_margins(controller, U, model, loop)
        if nu0:
            row["nu0_stable"] = is_stable(closed_loop_poles(controller, U, model0, loop), loop.Ts)
        rows.append(row)
    return {"rows": rows, "worst": worst_case(rows, nu0=nu0)}


def requirement_check(rows, ratios) -> dict:
    """Which clearance requirements the rows meet (band 0.1-1.2 U_f; full phase margin at 0.5, 1.0, 1.2 U_f).

    Parameters
    ----------
    rows : list of dict
        :func:`aeroctl.margins.loop_margins` rows.
    ratios : sequence of float
        The speed of each row as a fraction of ``U_f`` [-].

    Returns
    -------
    dict
        ``{requirement: bool}``; a requirement with no row in its band is None.
    """
    band = [row for r, row in zip(ratios, rows) if MARGIN_BAND[0] - 1e-9 <= r <= MARGIN_BAND[1] + 1e-9]
    key = [row for r, row in zip(ratios, rows) if any(abs(r - k) < 1e-6 for k in KEY_RATIOS)]
    req = REQUIREMENTS

    def all_(rs, fn):
        return None if not rs else bool(all(fn(row) for row in rs))

    return {"stable": all_(band, lambda x: x["stable"]),
            "gain_margin": all_(band, lambda x: x["gain_margin_dB"] >= req["gain_margin_dB"]),
            "phase_margin_key_speeds": all_(key, lambda x: x["phase_margin_deg"] >= req["phase_margin_deg"]),
            "phase_margin_floor": all_(band, lambda x: x["phase_margin_deg"] >= req["phase_margin_floor_deg"]),
            "disk_margin": all_(band, lambda x: x["disk_gain_margin_dB"] >= req["disk_gain_margin_dB"]
                                and x["disk_phase_margin_deg"] >= req["disk_phase_margin_deg"]),
            "delay_margin": all_(band, lambda x: x["delay_margin_s"] >= req["delay_margin_s"]),
            "damping_floor": all_(band, lambda x: x["min_damping_ratio"] >= req["min_damping_ratio"])}
