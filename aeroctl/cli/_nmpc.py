"""Subcommand ``nmpc``: CasADi nonlinear MPC on the exact freeplay plant."""

from __future__ import annotations

import numpy as np

from aeroctl.cli._common import add_model_args, add_output_args, model_from_args, positive_float
from aeroctl.flutter import flutter_speed


def _nmpc(args):
    from aeroctl.controllers.nmpc import FreeplayNMPC, simulate_nmpc
    from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
    if args.gap_deg < 0:
        raise ValueError(f"--gap-deg must be >= 0, got {args.gap_deg}")
    if args.t_on >= args.t_end:
        raise ValueError(f"--t-on {args.t_on} must be before --t-end {args.t_end}")
    model = model_from_args(args)
    U = args.U_ratio * flutter_speed(model).speed_m_s
    hinge = FreeplayHinge.from_deg(args.gap_deg)
    ctl = FreeplayNMPC(model, U, hinge, dt=args.dt, horizon=args.horizon, hinge_limit=args.hinge_limit)
    run = simulate_nmpc(ctl, FreeplayPlant(model, U, hinge), edge_initial_state(model, hinge),
                        t_end=args.t_end, t_on=args.t_on)
    after = run.t >= run.t_on
    loud = run.t[after][np.degrees(np.abs(run.x[after, 2])) > args.threshold_deg]
    t_sup = float(loud[-1] - run.t_on + ctl.dt) if len(loud) else 0.0
    if args.output:
        from aeroctl.plotting.nmpc import plot_nmpc_run
        plot_nmpc_run(run, hinge, args.output, title=f"NMPC, U = {args.U_ratio:g} U_f, gap +/-{args.gap_deg:g} deg")
    t_before = max(0.0, args.t_on - 2.0)
    return {"U_m_s": U, "rms_beta_deg_before": run.rms_beta_deg(t_before, args.t_on) if args.t_on > 0 else None,
            "rms_beta_deg_after": run.rms_beta_deg(max(args.t_on, args.t_end - 1.0), args.t_end),
            "time_to_suppress_s": t_sup if t_sup < args.t_end - args.t_on else None,
            "peak_hinge_moment_Nm_per_m": float(np.abs(run.u).max()), "figure": args.output}


def register(sub):
    """Register ``nmpc``."""
    p = sub.add_parser("nmpc", help="nonlinear MPC (CasADi) on the freeplay plant")
    add_model_args(p, default_kind="rom-sc", default_M=2)
    p.add_argument("--U-ratio", type=positive_float, default=0.49, help="airspeed over U_f")
    p.add_argument("--gap-deg", type=float, default=2.12, help="freeplay half-gap [deg]")
    p.add_argument("--hinge-limit", type=positive_float, default=0.1, help="|hinge moment| bound [N m/m]")
    p.add_argument("--dt", type=positive_float, default=0.01, help="controller period [s]")
    p.add_argument("--horizon", type=int, default=25, help="prediction horizon [periods]")
    p.add_argument("--t-on", type=float, default=4.0, help="controller switch-on time [s]")
    p.add_argument("--t-end", type=positive_float, default=7.0, help="simulated time [s]")
    p.add_argument("--threshold-deg", type=positive_float, default=0.1, help="'suppressed' below this |beta|")
    add_output_args(p)
    p.set_defaults(func=_nmpc)
