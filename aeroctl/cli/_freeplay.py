"""Subcommands ``simulate`` and ``bifurcation``: the freeplay plant (paper Figs. 5-10),
and the nonlinear part of ``aeroctl paper``."""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from aeroctl.cli._common import (
    add_model_args,
    add_output_args,
    add_reference_args,
    check_run_length,
    describe_model,
    float_range,
    gap_deg,
    gap_deg_list,
    model_from_args,
    positive_float,
    reference_speed,
    save_figure,
)
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import PAPER_GAPS_DEG, FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import analyze, bifurcation, regime_boundaries_ratio
from aeroctl.model import AeroelasticModel
from aeroctl.plotting import plot_bifurcation, plot_frequency, plot_time_histories
from aeroctl.section import TypicalSection

#: Output interval of the freeplay runs [s].
DT_OUT = 5e-3
#: The half-gap of the paper's Figs. 5-8 [deg] (the largest of the three of Figs. 9, 10).
PAPER_GAP_DEG = max(PAPER_GAPS_DEG)
#: Progress steps of :func:`paper_figures` (shown by ``aeroctl paper``).
PAPER_STEPS = 5


def _directions(text: str) -> list[str]:
    values = [t.strip() for t in text.split(",") if t.strip()]
    if not values or any(v not in ("up", "down") for v in values):
        raise argparse.ArgumentTypeError(f"expected up, down or up,down; got {text!r}")
    return values


def _flapped_model(args):
    """The model of the model options; its wing must have a flap (freeplay acts on the flap hinge)."""
    model = model_from_args(args)
    if model.section.flap_locked:
        raise ValueError(f"--wing {args.wing}: the freeplay commands need a wing with a flap (this one has "
                         "flap_locked = true)")
    return model


def _simulate(args):
    """One run from the flap resting at the upper edge of the gap; regime and steady-state metrics."""
    model = _flapped_model(args)
    check_run_length(args.t_end, args.dt, len(model.state_names))
    if args.t_end < 100 * args.dt:
        raise ValueError(f"--t-end {args.t_end:g} s must hold at least 100 output steps of --dt {args.dt:g} s "
                         "(the regime is measured on the samples)")
    U_f, U_f_model = reference_speed(args, model)
    hinge = FreeplayHinge.from_deg(args.gap_deg)
    plant = FreeplayPlant(model, args.U_ratio * U_f, hinge)
    res = plant.simulate(edge_initial_state(model, hinge), args.t_end, args.dt, beta_bound=100 * hinge.half_width)
    met = analyze(res, hinge.half_width, plant=plant if args.floquet else None)
    out = {"regime": met.regime, "period_k": met.period_k, "frequency_hz": met.frequency_hz,
           "rms_deg": {"alpha": math.degrees(met.rms["alpha"]), "beta": math.degrees(met.rms["beta"])},
           "rms_h_m": met.rms["h"], "U_m_s": plant.U, "U_f_m_s": U_f, "U_f_model": U_f_model,
           "model": describe_model(model), "gap_deg": args.gap_deg, "n_switches": res.n_switches,
           "rms_normalised": met.normalised(hinge.half_width, model.section.b), "figure": None}
    out["analysed_from_s"] = met.t_start
    if args.floquet:
        out["floquet_abs"] = [abs(m) for m in met.floquet]
        out["floquet_note"] = met.floquet_note
    if args.output:
        fig = plot_time_histories({f"{describe_model(model)}, U = {args.U_ratio:g} U_f": res}, args.gap_deg,
                                  title=f"gap $\\pm${args.gap_deg:g} deg, U = {args.U_ratio:g} U_f "
                                        f"= {plant.U:.2f} m/s: {met.regime}")
        out["figure"] = save_figure(fig, args.output)
    return out


def _coincidence_note(summaries) -> str | None:
    """Say how many speeds the normalised amplitudes of different gaps coincide at (they scale with the gap)."""
    by_dir = {}
    for br in summaries:
        by_dir.setdefault(br["direction"], []).append(br)
    same = total = 0
    for group in by_dir.values():
        amps = [np.array([g["rms_normalised"][k] for k in ("alpha", "beta", "h")], dtype=float) for g in group]
        for other in amps[1:]:
            equal = np.all(np.isclose(other, amps[0], rtol=1e-3, atol=1e-9, equal_nan=True), axis=0)
            same, total = same + int(equal.sum()), total + equal.size
    if total and same >= 0.5 * total:
        return (f"the gaps' normalised amplitudes coincide to 0.1 % at {same} of {total} points\n"
                "(the response scales with the gap); marker sizes keep every gap visible")
    return None


def _figures(summaries, fig9_path: str, fig10_path: str | None = None) -> list[str]:
    """Fig. 9 to ``fig9_path`` and Fig. 10 (default beside it, ``<root>_frequency<ext>``); the files written."""
    note = _coincidence_note(summaries)
    if fig10_path is None:
        root, ext = os.path.splitext(fig9_path)
        fig10_path = f"{root}_frequency{ext or '.png'}"
    return [save_figure(plot_bifurcation(summaries, title="Paper Fig. 9: LCO RMS amplitudes vs airspeed",
                                         note=note), fig9_path),
            save_figure(plot_frequency(summaries, title="Paper Fig. 10: LCO frequency vs airspeed", note=note),
                        fig10_path)]


def _bifurcation(args):
    """Path-following sweeps up and down in U for each gap (Figs. 9, 10)."""
    model = _flapped_model(args)
    check_run_length(args.t_transient + args.t_record, DT_OUT, len(model.state_names),
                     t_flag="--t-transient + --t-record", dt_flag="output interval")
    U_f, U_f_model = reference_speed(args, model)
    hinges = [FreeplayHinge.from_deg(g) for g in args.gap_deg]  # degrees and U/U_f stop here: SI below
    branches = bifurcation(model, hinges, [r * U_f for r in args.ratios], directions=args.directions,
                           progress=True, U_f=U_f, t_transient=args.t_transient, t_record=args.t_record)
    summaries = [br.as_dict(model.section.b) for br in branches]
    return {"U_f_m_s": U_f, "U_f_model": U_f_model, "model": describe_model(model), "gaps_deg": args.gap_deg,
            "ratios": sorted(args.ratios), "branches": summaries,
            "boundaries": [{"gap_deg": br.gap_deg, "direction": br.direction, **regime_boundaries_ratio(br)}
                           for br in branches],
            "figures": _figures(summaries, args.output) if args.output else []}


def paper_figures(out_dir: str, quick: bool = False, bar=None, section=None):
    """Paper Figs. 5-10 into ``out_dir`` (called by ``aeroctl paper``).

    All ratios refer to ``U_f`` of the reference full Peters model (N = 10)
    of the wing, so the three models of Fig. 5 run at the same airspeed.

    Parameters
    ----------
    out_dir : str
        Folder the figures are written to.
    quick : bool
        Shorter runs and a coarser sweep (0.05 instead of 0.02 U_f).
    bar : tqdm.tqdm, optional
        Progress bar advanced by one per step (:data:`PAPER_STEPS` steps).
    section : TypicalSection, optional
        The wing (default: the paper's), with its air density.

    Returns
    -------
    summary : dict
        The numbers (``U_f_m_s``, ``fig5`` ... ``fig8`` metrics,
        ``fig9_boundaries``, ``fig9_branches``).
    figures : dict
        ``{"fig5": path, ..., "fig10": path}``.
    """
    def step(text):
        if bar is not None:
            bar.set_postfix_str(text)

    def done():
        if bar is not None:
            bar.update()

    hinge = FreeplayHinge.from_deg(PAPER_GAP_DEG)
    base = AeroelasticModel(section=section or TypicalSection())
    U_f = flutter_speed(base).speed_m_s
    models = {"ROM M=2": base.with_(kind="rom", M=2), "ROM M=4": base.with_(kind="rom", M=4),
              "Peters N=10": base}
    t_end = 20.0 if quick else 40.0
    window = (t_end - 2, t_end)
    figures, summary = {}, {"U_f_m_s": U_f, "U_f_model": describe_model(base), "gap_deg": PAPER_GAP_DEG}
    step("Fig. 5")
    fig5 = {label: FreeplayPlant(m, 0.49 * U_f, hinge).simulate(edge_initial_state(m, hinge), t_end, DT_OUT)
            for label, m in models.items()}
    figures["fig5"] = save_figure(
        plot_time_histories(fig5, PAPER_GAP_DEG, window,
                            title=f"Paper Fig. 5: three models at U = 0.49 $U_f$, gap $\\pm${PAPER_GAP_DEG} deg"),
        os.path.join(out_dir, "fig5_models.png"))
    summary["fig5"] = {k: analyze(r, hinge.half_width).as_dict() for k, r in fig5.items()}
    done()
    rom4 = models["ROM M=4"]
    for fig, ratio in (("fig6", 0.27), ("fig7", 0.49), ("fig8", 0.73)):
        step(f"Fig. {fig[-1]}")
        res = FreeplayPlant(rom4, ratio * U_f, hinge).simulate(edge_initial_state(rom4, hinge), t_end, DT_OUT)
        met = analyze(res, hinge.half_width)
        figures[fig] = save_figure(
            plot_time_histories({"ROM M=4": res}, PAPER_GAP_DEG, window,
                                title=f"Paper Fig. {fig[-1]}: ROM M=4 at U = {ratio} $U_f$, "
                                      f"gap $\\pm${PAPER_GAP_DEG} deg ({met.regime})"),
            os.path.join(out_dir, f"{fig}.png"))
        summary[fig] = met.as_dict()
        done()
    step("Figs. 9, 10 (sweeps)")
    ratios = np.round(np.arange(0.1, 1.06, 0.05 if quick else 0.02), 10)
    branches = bifurcation(rom4, [FreeplayHinge.from_deg(g) for g in PAPER_GAPS_DEG], ratios * U_f, U_f=U_f,
                           t_transient=10.0 if quick else 20.0, t_record=10.0 if quick else 20.0)
    summaries = [br.as_dict(rom4.section.b) for br in branches]
    figures["fig9"], figures["fig10"] = _figures(summaries, os.path.join(out_dir, "fig9_amplitudes.png"),
                                                 os.path.join(out_dir, "fig10_frequency.png"))
    summary["fig9_boundaries"] = [{"gap_deg": br.gap_deg, "direction": br.direction, **regime_boundaries_ratio(br)}
                                  for br in branches]
    summary["fig9_branches"] = summaries
    done()
    return summary, figures


def register(sub):
    """Register ``simulate`` and ``bifurcation`` on the ``aeroctl`` subparsers."""
    p = sub.add_parser("simulate", help="freeplay time response from the flap at the gap edge (Figs. 5-8)",
                       description="One run of the freeplay plant from the flap resting at the upper edge of "
                                   "the gap: regime, cycle frequency and RMS (paper Figs. 5-8).")
    add_model_args(p, default_kind="rom", default_M=4)
    add_reference_args(p)
    p.add_argument("--U-ratio", type=positive_float, required=True, help="airspeed as a fraction of U_f [-]")
    p.add_argument("--gap-deg", type=gap_deg, default=PAPER_GAP_DEG, help="freeplay half-gap delta [deg]")
    p.add_argument("--t-end", type=positive_float, default=30.0,
                   help="simulated time [s]; the steady part is analysed")
    p.add_argument("--dt", type=positive_float, default=DT_OUT, help="output interval [s]")
    p.add_argument("--floquet", action="store_true", help="also compute the LCO's Floquet multipliers")
    add_output_args(p)
    p.set_defaults(func=_simulate)

    p = sub.add_parser("bifurcation", help="LCO amplitude and frequency vs U/U_f, up and down (Figs. 9, 10)",
                       description="Path-following airspeed sweeps for each gap, up and down (paper Figs. 9, "
                                   "10). With -o FILE also writes <FILE root>_frequency<ext> (Fig. 10).")
    add_model_args(p, default_kind="rom", default_M=4)
    add_reference_args(p)
    p.add_argument("--gap-deg", type=gap_deg_list, default=",".join(map(str, PAPER_GAPS_DEG)), metavar="GAPS",
                   help="comma-separated half-gaps [deg]")
    p.add_argument("--ratios", type=float_range, default="0.1:1.0:0.02", metavar="RATIOS",
                   help="U/U_f [-] as start:stop:step or a comma list")
    p.add_argument("--directions", type=_directions, default="up,down", metavar="DIRS",
                   help="sweep directions: up, down or up,down")
    p.add_argument("--t-transient", type=positive_float, default=20.0, help="discarded time per speed [s]")
    p.add_argument("--t-record", type=positive_float, default=20.0, help="analysed time per speed [s]")
    add_output_args(p)
    p.set_defaults(func=_bifurcation)
