"""Subcommand ``nmpc``: CasADi nonlinear MPC in a digital loop on the exact freeplay plant.

The prediction model is given by the model options (default ROM + static
correction, M = 2); the plant (``--plant``) is by default the full Peters
model of the same wing with the exact freeplay switching, the loop's servo
and delay. The mismatch between the two is deliberate and reported
(``mismatch``: the open-loop flutter speeds of both).
"""

from __future__ import annotations

import math

from aeroctl.cli._common import (
    GAP_DEG_RANGE,
    add_model_args,
    add_output_args,
    add_reference_args,
    describe_model,
    model_from_args,
    nonnegative_float,
    positive_float,
    reference_speed,
)
from aeroctl.cli._control import degrees_metrics
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge
from aeroctl.loop import DigitalLoop, Servo
from aeroctl.plotting.control import plot_loop_response
from aeroctl.simulate import lco_run

#: Plants ``aeroctl nmpc`` can run against: the full Peters model or the prediction model itself.
PLANTS = ("peters", "prediction")
#: The JSON keys taken from :meth:`FreeplayNMPC.statistics`.
STATISTICS_KEYS = ("solver", "codegen", "solve_ms_median", "solve_ms_p95", "solve_ms_max", "solve_cpu_ms_median",
                   "solve_cpu_ms_p95", "solve_cpu_ms_max", "command_ms_max", "n_solves", "n_failed", "n_overrun",
                   "n_fallback", "n_linear_fallback", "real_time", "real_time_cpu", "iterations_median", "statuses")


def _nmpc(args):
    from aeroctl.controllers.nmpc import OBSERVE_S, FreeplayNMPC  # CasADi loads only for this command
    from aeroctl.controllers.nmpc_solver import SOLVERS

    if args.solver not in SOLVERS:
        raise ValueError(f"--solver must be one of {', '.join(SOLVERS)}; got {args.solver!r}")
    if args.horizon < 1:
        raise ValueError(f"--horizon must be >= 1, got {args.horizon}")
    if not 0 <= args.delay_samples <= args.horizon:
        raise ValueError(f"--delay-samples must be in [0, --horizon = {args.horizon}], got {args.delay_samples}")
    if not 0 <= args.gap_deg <= GAP_DEG_RANGE[1]:  # (a finite float: argparse's float also takes nan)
        raise ValueError(f"--gap-deg must be in [0, {GAP_DEG_RANGE[1]:g}] deg (0: no freeplay), got {args.gap_deg}")
    if args.t_on >= args.t_end:
        raise ValueError(f"--t-on {args.t_on} must be before --t-end {args.t_end}")
    if args.dt >= args.t_end - args.t_on:
        raise ValueError(f"--dt {args.dt} s must be shorter than the controlled run (--t-end - --t-on = "
                         f"{args.t_end - args.t_on:g} s)")
    model = model_from_args(args)
    plant_model = model if args.plant == "prediction" else model.with_(kind="peters", M=None)
    if args.estimator == "none" and plant_model.kind != model.kind:
        raise ValueError("--estimator none reads the plant's full state, which only the prediction model's own "
                         "states provide: use --plant prediction (or an estimator)")
    U_f, U_f_model = reference_speed(args, model)
    U = args.U_ratio * U_f
    hinge = FreeplayHinge.from_deg(args.gap_deg)
    servo = Servo.ideal() if args.servo_tau == 0 else Servo.first_order(args.servo_tau)
    loop = DigitalLoop(Ts=args.dt, delay_samples=args.delay_samples, servo=servo, hinge_limit=args.hinge_limit)
    budget = None if args.time_budget_ms == 0 else (args.time_budget_ms * 1e-3 if args.time_budget_ms else "period")
    observe = args.observe if args.observe is not None else (OBSERVE_S if args.estimator != "none" else 0.0)
    ctl = FreeplayNMPC(model, U, hinge, horizon=args.horizon, loop=loop, estimator=args.estimator,
                       solver=args.solver, time_budget=budget, codegen=args.codegen, observe=observe)
    run = lco_run(ctl, plant_model, U, hinge, loop, t_settle=0.0, t_on=args.t_on, t_end=args.t_end,
                  threshold=math.radians(args.threshold_deg))
    if args.output:
        plot_loop_response(run, args.output, title=f"NMPC, U = {args.U_ratio:g} U_f, gap +/-{args.gap_deg:g} deg")
    out = {"U_m_s": U, "U_f_m_s": U_f, "U_f_model": U_f_model}
    out.update(degrees_metrics(run.metrics))
    if args.t_on == 0:
        out["rms_beta_deg_before"] = None
    stats = ctl.statistics()
    out.update({key: stats[key] for key in STATISTICS_KEYS})
    U_f_pred = flutter_speed(model).speed_m_s
    U_f_plant = flutter_speed(plant_model).speed_m_s
    out.update({"prediction_model": describe_model(model), "plant": describe_model(plant_model),
                "estimator": args.estimator, "horizon": args.horizon, "dt_s": args.dt,
                "delay_samples": args.delay_samples, "servo_tau_s": args.servo_tau, "observe_s": observe,
                "mismatch": {"U_f_prediction_m_s": U_f_pred, "U_f_plant_m_s": U_f_plant,
                             "flutter_speed_error_percent": 100 * (U_f_pred - U_f_plant) / U_f_plant,
                             "innovation_rms": stats["innovation_rms"]}})
    out["figure"] = args.output
    return out


def register(sub):
    """Register ``nmpc``."""
    p = sub.add_parser("nmpc", help="nonlinear MPC (CasADi) in a digital loop on the freeplay plant")
    add_model_args(p, default_kind="rom-sc", default_M=2)
    add_reference_args(p)
    p.add_argument("--U-ratio", type=positive_float, default=0.49, help="airspeed over U_f")
    p.add_argument("--gap-deg", type=float, default=2.12, help="freeplay half-gap [deg]")
    p.add_argument("--hinge-limit", type=positive_float, default=0.1, help="|hinge moment| bound [N m/m]")
    p.add_argument("--dt", type=positive_float, default=0.005, help="controller period = loop sample time [s]")
    p.add_argument("--horizon", type=int, default=40, help="prediction horizon [periods]")
    p.add_argument("--solver", default="fatrop", help="fatrop, ipopt, sqp-qrqp or sqp-osqp")
    p.add_argument("--estimator", choices=("ekf", "mhe", "none"), default="ekf",
                   help="state estimator from h, alpha, beta; none: full state (needs --plant prediction)")
    p.add_argument("--plant", choices=PLANTS, default="peters",
                   help="simulated plant: the full Peters model (same N) or the prediction model itself")
    p.add_argument("--codegen", action="store_true", help="JIT-compile the solver's functions (needs a C compiler)")
    p.add_argument("--delay-samples", type=int, default=1, help="computation delay [samples]")
    p.add_argument("--servo-tau", type=nonnegative_float, default=0.005,
                   help="first-order flap servo time constant [s] (0: ideal servo)")
    p.add_argument("--time-budget-ms", type=nonnegative_float, default=None,
                   help="longest accepted solve [ms] (default: the period; 0: no budget)")
    p.add_argument("--observe", type=nonnegative_float, default=None, metavar="S",
                   help="estimator-only time after switch-on before the first solve [s] (default: 0.05 with an "
                        "estimator, 0 without)")
    p.add_argument("--t-on", type=float, default=4.0, help="controller switch-on time [s]")
    p.add_argument("--t-end", type=positive_float, default=7.0, help="simulated time [s]")
    p.add_argument("--threshold-deg", type=positive_float, default=0.1,
                   help="'suppressed' once the 0.5 s trailing RMS of beta stays below this [deg]")
    add_output_args(p)
    p.set_defaults(func=_nmpc)
