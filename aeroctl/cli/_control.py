"""Subcommands of the flutter-suppression toolkit: reduce, design, closed-loop.

``design`` and ``closed-loop`` use the digital loop of :class:`aeroctl.loop.DigitalLoop`
(1 kHz, one sample of delay, 5 ms first-order servo, 0.1 N m/m) unless told
otherwise; ``--Ts 0`` keeps the ideal continuous design and analysis.
"""

from __future__ import annotations

import math
import warnings

from slycot.exceptions import SlycotResultWarning

from aeroctl.clearance import DAMPING_FLOOR, REQUIREMENTS, clearance, sampled_first_loss, stable_ranges
from aeroctl.cli._common import (
    add_model_args,
    add_output_args,
    add_reference_args,
    check_run_length,
    float_range,
    gap_deg,
    int_range,
    model_from_args,
    nonnegative_float,
    output_file,
    positive_float,
    reference_speed,
)
from aeroctl.controllers import design_freeplay_robust, design_hinf, design_lqg, design_lqr, robust_first_loss
from aeroctl.controllers.digital import DLQG_VARIANTS, design_digital_lqg
from aeroctl.controllers.hinf import HINF_DESIGN_RATIO
from aeroctl.controllers.hinf_loop import design_hinf_digital
from aeroctl.controllers.lqr import LQR_DESIGN_RATIO
from aeroctl.feedback import FlapController, peak_hinge_moment
from aeroctl.feedback import stable_ranges as continuous_ranges
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge
from aeroctl.loop import HINGE_LIMIT_NM_PER_M, DigitalLoop, Servo
from aeroctl.plotting.control import plot_loop_response, plot_reduction
from aeroctl.reduction import compare_reductions, flutter_speed_errors, reduction_responses
from aeroctl.sampled import pitch_command
from aeroctl.simulate import LinearPolicy, lco_run

__all__ = ["register", "add_loop_args", "loop_from_args", "degrees_metrics"]

PEAK_RATIOS = (0.27, 0.49, 0.73, 1.0, 1.2, 1.35)
#: Default speeds of the ``margins`` table of ``design`` [U_f].
DESIGN_MARGIN_RATIOS = "0.1:1.2:0.05"
#: Band of the flap-spring-lost check [U_f]: its lower end and the margin speeds up to its upper end.
NU0_RATIOS = (0.05, 1.0)
#: Loop of ``closed-loop`` for a controller saved without one: the default digital loop.
CLOSED_LOOP_DEFAULT = DigitalLoop()


def degrees_metrics(metrics: dict) -> dict:
    """The suppression metrics of :func:`aeroctl.simulate.suppression_metrics` with angles in degrees."""
    out = {}
    for key, value in metrics.items():
        if key.endswith("_rad"):
            key, value = key.replace("_beta_", "_beta_deg_").removesuffix("_rad"), math.degrees(value)
        out[key] = value
    return out


#: Most computation delay the loop options accept [samples] (each is a state of the sampled loop).
MAX_DELAY_SAMPLES = 100
#: Slowest first-order flap servo the loop options accept [s].
MAX_SERVO_TAU_S = 1.0


def add_loop_args(parser):
    """Add the digital-loop options (sample time, delay, servo, limits) to a subcommand."""
    parser.add_argument("--Ts", type=nonnegative_float, default=1e-3, metavar="S",
                        help="sample time [s]; 0: the ideal continuous loop (no delay, no servo)")
    parser.add_argument("--delay-samples", type=int, default=1, metavar="SAMPLES",
                        help="computation delay in samples")
    parser.add_argument("--servo-tau", type=nonnegative_float, default=5e-3, metavar="S",
                        help="time constant of the first-order flap servo [s]; 0: ideal servo")
    parser.add_argument("--servo-omega", type=positive_float, default=None, metavar="RAD_S",
                        help="second-order servo instead: natural frequency [rad/s] (with --servo-zeta)")
    parser.add_argument("--servo-zeta", type=positive_float, default=0.7, metavar="ZETA",
                        help="damping ratio of the second-order servo")
    parser.add_argument("--hinge-limit", type=positive_float, default=HINGE_LIMIT_NM_PER_M, metavar="NM_PER_M",
                        help="hinge-moment limit [N m/m]")
    parser.add_argument("--rate-limit", type=positive_float, default=None, metavar="NM_PER_M_S",
                        help="hinge-moment rate limit [N m/m/s]; default none")


def loop_from_args(args, flutter_rad_s: float | None = None) -> DigitalLoop:
    """The :class:`DigitalLoop` of the ``add_loop_args`` options (ValueError on a bad combination)."""
    if args.Ts == 0:
        return DigitalLoop.continuous(hinge_limit=args.hinge_limit)
    if not 0 <= args.delay_samples <= MAX_DELAY_SAMPLES:
        raise ValueError(f"--delay-samples must be in [0, {MAX_DELAY_SAMPLES}], got {args.delay_samples}")
    if args.servo_tau > MAX_SERVO_TAU_S:
        raise ValueError(f"--servo-tau must be <= {MAX_SERVO_TAU_S:g} s (a flap servo, not a slow drift), "
                         f"got {args.servo_tau:g}")
    if args.servo_omega is not None:
        servo = Servo.second_order(args.servo_omega, args.servo_zeta)
    else:
        servo = Servo.first_order(args.servo_tau) if args.servo_tau > 0 else Servo.ideal()
    loop = DigitalLoop(Ts=args.Ts, delay_samples=args.delay_samples, servo=servo, hinge_limit=args.hinge_limit,
                       rate_limit=args.rate_limit)
    if flutter_rad_s is not None:
        try:
            loop.check_sampling(flutter_rad_s)
        except ValueError as exc:
            raise ValueError(f"--Ts: {exc} (the flutter frequency)") from None
    return loop


def _reduce(args):
    model = model_from_args(args, kind="peters", M=None)
    if any(r < 1 for r in args.orders):
        raise ValueError(f"--orders must be >= 1, got {args.orders}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SlycotResultWarning)  # ill-conditioned Gramian steps, reported by norms
        out = compare_reductions(model, args.U, args.orders)
        out["flutter_error_percent"] = flutter_speed_errors(model, args.orders, U_tol=1e-3)["rows"]
        if args.output:
            r = [row["order"] for row in out["rows"]]
            r_mid = next((o for o in (8, 10) if o in r), r[len(r) // 2])
            plot_reduction(out, reduction_responses(model, args.U, r_mid), path=args.output)
    return out


def _controller(args, model, U_f, loop):
    """The designed controller and its design speed [m/s]."""
    if args.U_observer is not None and args.method != "lqg":
        raise ValueError(f"--U-observer sets the LQG's Kalman filter; {args.method} has none")
    weights = {"u_max": args.u_max} if args.u_max is not None else None
    if args.method == "lqg" and not loop.is_continuous:
        v = DLQG_VARIANTS["clearance"]  # freeplay-robust already: --freeplay-robust changes nothing here
        U = args.U if args.U is not None else v["design"]["U_ratio"] * U_f
        U_obs = args.U_observer if args.U_observer is not None else v["design"]["U_observer_ratio"] * U_f
        w = dict(v["weights"], **(weights or {}))
        ctrl = design_digital_lqg(model, U, loop, weights=w, U_observer=U_obs, noise=v["noise"],
                                  flap_stiffness=v["design"]["flap_stiffness"])
        return ctrl, U
    U = args.U if args.U is not None else (HINF_DESIGN_RATIO if args.method == "hinf" else LQR_DESIGN_RATIO) * U_f
    if args.method == "hinf" and not loop.is_continuous:
        return design_hinf_digital(model, U, loop, weights=weights), U
    kwargs = {} if weights is None else {"weights": weights}
    if args.method == "lqg":
        kwargs["U_observer"] = args.U_observer if args.U_observer is not None else U_f
    design = {"lqr": design_lqr, "lqg": design_lqg, "hinf": design_hinf}[args.method]
    ctrl = design_freeplay_robust(design, model, U, **kwargs) if args.freeplay_robust else design(model, U, **kwargs)
    return ctrl.with_(loop=loop), U


def _design(args):
    model = model_from_args(args)
    U_f, U_f_model = reference_speed(args, model)
    loop = loop_from_args(args, flutter_speed(model).frequency_rad_s)
    ctrl, U = _controller(args, model, U_f, loop)
    if loop.is_continuous:
        ranges = [tuple(r) for r in continuous_ranges(ctrl, U_max=args.U_max, dU=args.dU)]
    else:
        ranges = stable_ranges(ctrl, U_max=args.U_max, dU=args.dU, damping_floor=args.damping_floor)
    from_one = bool(ranges) and ranges[0][0] <= 1.0 + 1e-9
    first = ranges[0] if ranges else (float("nan"), float("nan"))  # the first stable interval, wherever it starts
    speeds = [r * U_f for r in PEAK_RATIOS if first[0] < r * U_f < first[1]]
    if loop.is_continuous:
        peak = peak_hinge_moment(ctrl, speeds)
    else:
        per = {float(u): pitch_command(ctrl, u)["peak_Nm_per_m"] for u in speeds}
        peak = {"peak_Nm_per_m": max(per.values()) if per else float("nan"), "per_speed": per}
    out = {"method": args.method, "design_speed_m_s": U, "open_loop_flutter_m_s": U_f, "U_f_model": U_f_model,
           "closed_loop_flutter_m_s": first[1] if from_one else 1.0, "stable_range_m_s": list(first),
           "stable_from_1_m_s": from_one, "stable_ranges_m_s": ranges,
           "damping_floor": 0.0 if loop.is_continuous else args.damping_floor,
           "peak_hinge_moment_Nm_per_m": peak["peak_Nm_per_m"], "peak_hinge_moment_per_speed": peak["per_speed"],
           "hinge_limit_Nm_per_m": loop.hinge_limit, "controller_states": ctrl.sys.nstates,
           "Ts_s": loop.Ts, "delay_samples": loop.delay_samples, "servo": loop.servo.as_dict(),
           "loop": loop.as_dict()}
    out["within_hinge_limit"] = bool(peak["peak_Nm_per_m"] <= loop.hinge_limit) if speeds else None
    if loop.is_continuous:
        rob = robust_first_loss(ctrl, U_max=args.U_max, dU=max(args.dU, 0.05))
    else:
        rob = sampled_first_loss(ctrl, U_max=args.U_max, dU=max(args.dU, 0.25))
    out["freeplay_first_loss_m_s"] = rob["per_nu"]
    out["freeplay_robust_first_loss_m_s"] = rob["worst_m_s"]
    cl = clearance(ctrl, [r * U_f for r in args.margin_ratios], nu0=False)
    nu0_ratios = [NU0_RATIOS[0]] + [r for r in args.margin_ratios if r <= NU0_RATIOS[-1]]
    nu0 = clearance(ctrl, [r * U_f for r in nu0_ratios], model=ctrl.model.with_(flap_stiffness=0.0), nu0=False)
    out["margins"] = [dict(row, U_ratio=r) for r, row in zip(args.margin_ratios, cl["rows"])]
    out["worst_margins"] = cl["worst"]
    out["min_damping_ratio"] = cl["worst"]["min_damping_ratio"]
    out["nu0_stable"] = nu0["worst"]["all_stable"]
    out["requirements"] = dict(REQUIREMENTS)
    if args.method == "hinf":
        out.update({k: ctrl.info[k] for k in ("gamma_opt", "gamma_reported", "gamma_achieved", "gamma_system_norm",
                                              "backoff") if k in ctrl.info})
    out["warnings"] = _design_warnings(out)
    if args.save:
        out["saved"] = ctrl.save(args.save)
    return out


def _design_warnings(out) -> list:
    """One sentence per result that violates the user's limits or the loop's stability."""
    w = []
    if not out["stable_from_1_m_s"]:
        lo = out["stable_range_m_s"][0]
        w.append("the closed loop is not stable from 1 m/s" + ("" if math.isnan(lo) else f" (first stable range "
                                                               f"starts at {lo:.4g} m/s)"))
    if out["within_hinge_limit"] is None:
        w.append("the hinge-moment demand is not measured: no speed of the pitch-release check lies in a stable "
                 "range")
    elif not out["within_hinge_limit"]:
        w.append(f"peak hinge-moment demand {out['peak_hinge_moment_Nm_per_m']:.3g} N m/m exceeds the limit "
                 f"{out['hinge_limit_Nm_per_m']:g} N m/m")
    if not out["worst_margins"]["all_stable"]:
        w.append("the loop is unstable at some of the margin speeds (see margins)")
    if not out["nu0_stable"]:
        w.append("unstable with the flap spring lost (nu = 0) at some speed of 0.05-1.0 U_f")
    return w


def _closed_loop(args):
    ctrl = FlapController.load(args.controller)
    check_run_length(args.t_settle, CLOSED_LOOP_DEFAULT.Ts, len(ctrl.model.state_names), "--t-settle", "sample time")
    U_f = flutter_speed(ctrl.model.with_(kind="peters", M=None)).speed_m_s
    U = args.U_ratio * U_f
    loop = (ctrl.loop if ctrl.loop is not None and not ctrl.loop.is_continuous else CLOSED_LOOP_DEFAULT)
    loop = loop.replace(hinge_limit=args.hinge_limit)
    run = lco_run(LinearPolicy(ctrl, loop), ctrl.model, U, FreeplayHinge.from_deg(args.gap_deg), loop,
                  t_settle=args.t_settle, t_on=args.t_on, t_end=args.t_end)
    if args.output:
        plot_loop_response(run, path=args.output, title=f"{ctrl.kind}, U = {args.U_ratio:g} U_f")
    out = degrees_metrics(run.metrics)
    out.update({"U_m_s": U, "U_ratio": args.U_ratio, "U_f_m_s": U_f, "gap_deg": args.gap_deg,
                "hinge_limit_Nm_per_m": args.hinge_limit, "controller": ctrl.kind,
                "suppressed": out["time_to_suppress_s"] is not None, "loop": loop.as_dict()})
    out["diverged"] = bool(run.diverged)
    out["figure"] = args.output or None  # (the -o type makes the name the file written)
    out["status"] = "diverged" if run.diverged else ("suppressed" if out["suppressed"] else "not suppressed")
    out["warnings"] = ([f"the closed loop diverged: |beta| passed 1 rad at t = {run.t[-1]:.3g} s; the RMS values "
                        f"describe the run until then"] if run.diverged else [])
    if out["peak_command_Nm_per_m"] > args.hinge_limit:
        out["warnings"].append(f"the command reached {out['peak_command_Nm_per_m']:.3g} N m/m and was clipped to "
                               f"{args.hinge_limit:g} N m/m")
    return out


def register(subparsers):
    """Add ``reduce``, ``design`` and ``closed-loop`` to the ``aeroctl`` parser."""
    p = subparsers.add_parser("reduce", help="balanced truncation vs eigenmode ROM at one airspeed")
    p.add_argument("--U", type=positive_float, default=20.0, metavar="M_S", help="airspeed [m/s]")
    p.add_argument("--orders", type=int_range, default=list(range(4, 17)), help="state counts, lo:hi or list")
    add_model_args(p)
    add_output_args(p)
    p.set_defaults(func=_reduce)

    p = subparsers.add_parser("design", help="design an LQR, LQG or H-infinity flap controller for a digital loop")
    p.add_argument("method", choices=("lqr", "lqg", "hinf"), help="design method")
    p.add_argument("--U", type=positive_float, default=None, metavar="M_S",
                   help="design airspeed [m/s] (default: the method's design ratio times U_f)")
    p.add_argument("--U-observer", type=positive_float, default=None, metavar="M_S",
                   help="LQG observer airspeed [m/s] (default: the method's observer ratio times U_f)")
    p.add_argument("--u-scale", "--u-max", dest="u_max", type=positive_float, default=None, metavar="NM_PER_M",
                   help="hinge-moment weight scale of the design [N m/m] (--u-max is the old name); the hinge-moment "
                        "limit of the loop is --hinge-limit")
    p.add_argument("--freeplay-robust", action="store_true",
                   help="continuous designs (--Ts 0): pick the one stable for every effective flap stiffness in "
                        "[0, 1]; the digital lqg is freeplay-robust by its tuning")
    p.add_argument("--U-max", type=positive_float, default=60.0, metavar="M_S",
                   help="end of the airspeed sweep of the stability check [m/s] (not a hinge moment)")
    p.add_argument("--dU", type=positive_float, default=0.02, metavar="M_S", help="step of that sweep [m/s]")
    p.add_argument("--damping-floor", type=nonnegative_float, default=DAMPING_FLOOR, metavar="ZETA",
                   help="smallest closed-loop damping ratio of a 'stable' speed range [-]")
    p.add_argument("--margin-ratios", type=float_range, default=DESIGN_MARGIN_RATIOS, metavar="RATIOS",
                   help="speeds [U_f] of the margins table and the nu = 0 check: start:stop:step or a comma list")
    p.add_argument("--save", default=None, metavar="FILE", type=output_file(),
                   help="write the controller (with its loop) to FILE.npz")
    add_loop_args(p)
    add_model_args(p)
    add_reference_args(p)
    add_output_args(p, figure=False)
    p.set_defaults(func=_design)

    p = subparsers.add_parser("closed-loop", help="LCO suppression on the freeplay plant (sampled, saturated)")
    p.add_argument("--controller", required=True, metavar="FILE", help="controller .npz from 'aeroctl design --save'")
    p.add_argument("--U-ratio", type=positive_float, required=True, help="airspeed as a fraction of U_f")
    p.add_argument("--gap-deg", type=gap_deg, default=2.12, help="freeplay half-gap [deg]")
    p.add_argument("--hinge-limit", type=positive_float, default=HINGE_LIMIT_NM_PER_M,
                   help="hinge-moment limit [N m/m]")
    p.add_argument("--t-on", type=positive_float, default=2.0, help="controller switch-on [s]")
    p.add_argument("--t-end", type=positive_float, default=6.0, help="end of the recorded window [s]")
    p.add_argument("--t-settle", type=nonnegative_float, default=20.0, help="open-loop LCO settling [s]")
    add_output_args(p)
    p.set_defaults(func=_closed_loop)

