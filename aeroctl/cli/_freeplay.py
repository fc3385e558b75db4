"""Subcommands ``simulate`` and ``bifurcation``: the freeplay plant (paper Figs. 5-10)."""

from __future__ import annotations

import math
import os

import numpy as np

from aeroctl.cli._common import add_model_args, add_output_args, float_list, float_range, model_from_args


def _check_gaps(gaps):
    if not gaps:
        raise ValueError("--gap-deg needs at least one value")
    for g in gaps:
        if not g > 0:
            raise ValueError(f"--gap-deg must be > 0, got {g}")
    return gaps


def _simulate(args):
    """One run from the flap resting at the upper edge of the gap; regime and steady-state metrics."""
    from aeroctl.flutter import flutter_speed
    from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
    from aeroctl.lco import analyze
    (gap,) = _check_gaps([args.gap_deg])
    if not args.U_ratio > 0:
        raise ValueError(f"--U-ratio must be > 0, got {args.U_ratio}")
    if not args.t_end > 0:
        raise ValueError(f"--t-end must be > 0, got {args.t_end}")
    model = model_from_args(args)
    U_f = flutter_speed(model).speed_m_s
    hinge = FreeplayHinge.from_deg(gap)
    plant = FreeplayPlant(model, args.U_ratio * U_f, hinge)
    res = plant.simulate(edge_initial_state(model, hinge), args.t_end, args.dt,
                         beta_bound=100 * hinge.half_width)
    met = analyze(res, hinge.half_width, 0.5 * args.t_end, plant=plant if args.floquet else None)
    if args.output:
        from aeroctl.plotting.freeplay import plot_time_histories
        plot_time_histories({f"{model.kind} U/U_f={args.U_ratio:g}": res}, gap, path=args.output,
                            title=f"gap +/-{gap:g} deg, U = {args.U_ratio:g} U_f ({met.regime})")
    out = {"regime": met.regime, "period_k": met.period_k, "frequency_hz": met.frequency_hz,
           "rms_deg": {"alpha": math.degrees(met.rms["alpha"]), "beta": math.degrees(met.rms["beta"])},
           "rms_h_m": met.rms["h"], "U_m_s": plant.U, "U_f_m_s": U_f, "gap_deg": gap,
           "n_switches": res.n_switches,
           "rms_normalised": met.normalised(hinge.half_width, model.section.b)}
    if args.floquet:
        out["floquet_abs"] = [abs(m) for m in met.floquet]
    return out


def _bifurcation(args):
    """Path-following sweeps up and down in U for each gap (Figs. 9, 10)."""
    from aeroctl.flutter import flutter_speed
    from aeroctl.lco import bifurcation, regime_boundaries
    gaps = _check_gaps(args.gap_deg)
    ratios = args.ratios
    if not ratios or min(ratios) <= 0:
        raise ValueError("--ratios must be > 0")
    for name in ("t_transient", "t_record"):
        if not getattr(args, name) > 0:
            raise ValueError(f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")
    model = model_from_args(args)
    U_f = flutter_speed(model).speed_m_s
    branches = bifurcation(model, gaps, ratios, directions=args.directions.split(","), progress=True,
                           U_f=U_f, t_transient=args.t_transient, t_record=args.t_record)
    _figures(branches, model.section.b, args.output)
    return {"U_f_m_s": U_f, "gaps_deg": gaps, "ratios": [float(r) for r in sorted(ratios)],
            "branches": [br.as_dict(model.section.b) for br in branches],
            "boundaries": [{"gap_deg": br.gap_deg, "direction": br.direction, **regime_boundaries(br)}
                           for br in branches]}


def _figures(branches, b, output):
    if not output:
        return
    from aeroctl.plotting.freeplay import plot_bifurcation, plot_frequency
    plot_bifurcation(branches, b, path=output, title="LCO amplitudes (paper Fig. 9)")
    root, ext = os.path.splitext(output)
    plot_frequency(branches, path=f"{root}_frequency{ext or '.png'}", title="LCO frequency (paper Fig. 10)")


def paper_figures(out_dir: str, quick: bool = False) -> dict:
    """Paper Figs. 5-10 into ``out_dir`` (called by ``aeroctl paper``); returns the numbers."""
    from aeroctl.flutter import flutter_speed
    from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
    from aeroctl.lco import analyze, bifurcation, regime_boundaries
    from aeroctl.model import AeroelasticModel
    from aeroctl.plotting.freeplay import plot_time_histories
    hinge = FreeplayHinge.from_deg(2.12)
    models = {"ROM M=2": AeroelasticModel(kind="rom", M=2), "ROM M=4": AeroelasticModel(kind="rom", M=4),
              "Peters N=10": AeroelasticModel(kind="peters")}
    t_end = 20.0 if quick else 40.0
    fig5 = {}
    for label, model in models.items():
        plant = FreeplayPlant(model, 0.49 * flutter_speed(model).speed_m_s, hinge)
        fig5[label] = plant.simulate(edge_initial_state(model, hinge), t_end)
    plot_time_histories(fig5, 2.12, (t_end - 2, t_end), os.path.join(out_dir, "fig5_models.png"),
                        "U = 0.49 U_f, gap +/-2.12 deg (paper Fig. 5)")
    rom4 = models["ROM M=4"]
    U_f = flutter_speed(rom4).speed_m_s
    summary = {"fig5": {k: analyze(r, hinge.half_width).as_dict() for k, r in fig5.items()}}
    for fig, ratio in (("fig6", 0.27), ("fig7", 0.49), ("fig8", 0.73)):
        plant = FreeplayPlant(rom4, ratio * U_f, hinge)
        res = plant.simulate(edge_initial_state(rom4, hinge), t_end)
        plot_time_histories({"ROM M=4": res}, 2.12, (t_end - 2, t_end), os.path.join(out_dir, f"{fig}.png"),
                            f"U = {ratio} U_f, gap +/-2.12 deg (paper {fig})")
        summary[fig] = analyze(res, hinge.half_width).as_dict()
    ratios = np.arange(0.1, 1.06, 0.05 if quick else 0.02)
    branches = bifurcation(rom4, (1.15, 1.83, 2.12), ratios, U_f=U_f,
                           t_transient=10.0 if quick else 20.0, t_record=10.0 if quick else 20.0)
    _figures(branches, rom4.section.b, os.path.join(out_dir, "fig9_amplitudes.png"))
    summary["fig9_boundaries"] = [{"gap_deg": br.gap_deg, "direction": br.direction, **regime_boundaries(br)}
                                  for br in branches]
    return summary


def register(sub):
    """Register ``simulate`` and ``bifurcation``."""
    p = sub.add_parser("simulate", help="freeplay time response from the flap at the gap edge (Figs. 5-8)")
    add_model_args(p, default_kind="rom", default_M=4)
    p.add_argument("--U-ratio", type=float, required=True, help="airspeed as a fraction of U_f")
    p.add_argument("--gap-deg", type=float, default=2.12, help="freeplay half-gap delta [deg]")
    p.add_argument("--t-end", type=float, default=30.0, help="simulated time [s]; the second half is analysed")
    p.add_argument("--dt", type=float, default=5e-3, help="output interval [s]")
    p.add_argument("--floquet", action="store_true", help="also compute the LCO's Floquet multipliers")
    add_output_args(p)
    p.set_defaults(func=_simulate)
    p = sub.add_parser("bifurcation", help="LCO amplitude and frequency vs U/U_f, up and down (Figs. 9, 10)")
    add_model_args(p, default_kind="rom", default_M=4)
    p.add_argument("--gap-deg", type=float_list, default=[1.15, 1.83, 2.12],
                   help="comma-separated half-gaps [deg]")
    p.add_argument("--ratios", type=float_range, default=float_range("0.1:1.0:0.02"),
                   help="U/U_f as start:stop:step or a comma list")
    p.add_argument("--directions", default="up,down", help="sweep directions: up, down or up,down")
    p.add_argument("--t-transient", type=float, default=20.0, help="discarded time per speed [s]")
    p.add_argument("--t-record", type=float, default=20.0, help="analysed time per speed [s]")
    add_output_args(p)
    p.set_defaults(func=_bifurcation)
