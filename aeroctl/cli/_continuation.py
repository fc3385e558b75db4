"""Subcommand ``continuation``: limit-cycle branches by exact shooting, their stability and
bifurcations, the describing-function prediction, and the hook ``aeroctl paper`` calls.

Airspeeds are ratios to ``U_f`` and gaps degrees here only; the library
works in m/s and rad. A symmetric gap without preload is computed once:
the normalised branch is the same for every gap.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import math
import os

import numpy as np

from aeroctl.cli._common import (
    MAX_VALUES,
    add_model_args,
    add_output_args,
    add_reference_args,
    describe_model,
    finite_float,
    gap_deg,
    model_from_args,
    nonnegative_float,
    nonnegative_int,
    positive_float_list,
    positive_int,
    reference_speed,
    save_figure,
    to_jsonable,
)
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge
from aeroctl.lco import sweep
from aeroctl.lco.branches import coexistence_intervals, hysteresis_interval, trace_branches
from aeroctl.lco.describing import compare_with_branch, describing_curve
from aeroctl.model import AeroelasticModel
from aeroctl.plotting.continuation import plot_continuation

__all__ = ["register", "continuation_result", "write_continuation_outputs"]

#: Default seed airspeeds [U/U_f]: runs from the gap edge there settle on the cycles that are continued.
DEFAULT_SEEDS = (0.3, 0.4, 0.5, 0.73, 0.95)


def _interval(text: str) -> tuple[float, float]:
    """argparse type: ``lo:hi`` with ``0 < lo < hi``."""
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected lo:hi, got {text!r}")
    lo, hi = (finite_float(p) for p in parts)
    if not 0 < lo < hi:
        raise argparse.ArgumentTypeError(f"needs 0 < lo < hi, got {text!r}")
    return lo, hi


def _branch_json(branch, U_f, delta, b):
    return {"U_ratio": branch.U / U_f, "U_m_s": branch.U, "frequency_hz": branch.frequency_hz,
            "rms_beta_over_delta": branch.rms("beta") / delta, "rms_alpha_over_delta": branch.rms("alpha") / delta,
            "rms_h_over_b_delta": branch.rms("h") / (b * delta), "stable": branch.stable,
            "floquet_abs_max": [o.spectral_radius for o in branch.orbits],
            "newton_iterations": branch.iterations[branch.iterations > 0], "end_reasons": list(branch.end_reasons)}


def _bifurcation_json(k, bif, U_f, delta):
    return {"type": bif.type, "branch": k, "U_ratio": bif.U / U_f, "U_m_s": bif.U,
            "frequency_hz": bif.orbit.frequency_hz, "rms_beta_over_delta": bif.orbit.rms["beta"] / delta,
            "multiplier": bif.multiplier, "located": bif.located}


def _sweep_points(branch, U_f, delta):
    ok = [m.regime == "lco" for m in branch.metrics]
    return {"label": branch.direction, "U_ratio": branch.U_ratio,
            "rms_beta_over_delta": np.array([m.rms["beta"] / delta if k else math.nan
                                             for m, k in zip(branch.metrics, ok)]),
            "frequency_hz": np.array([m.frequency_hz if k else math.nan for m, k in zip(branch.metrics, ok)])}


def well_conditioned(model: AeroelasticModel) -> AeroelasticModel:
    """The model the orbits are computed on: the full Peters model in its aerodynamic eigen-coordinates.

    The eigenmode ROM with all ``M = N`` modes is the same model (the same
    poles, to rounding) in coordinates whose flow is well conditioned; the
    ``lambda_n`` realization of ``N = 10`` carries rounding near 1e-8 of the
    peaks through a flight, above the shooting tolerance (designs/lco.md,
    *Models*). Any other model is returned as it is.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model asked for.
    """
    return model.with_(kind="rom", M=model.N) if model.kind == "peters" else model


def continuation_result(model: AeroelasticModel, U_f: float, gap_deg: float, ratios=(0.1, 1.05),
                        seeds=DEFAULT_SEEDS, preload: float = 0.0, describing: bool = False,
                        sweep_step: float = 0.0, workers: int = 1, max_points: int = 400, switch: int = 0):
    """Branches, bifurcations and hysteresis as a JSON-able dict, and the figure's inputs.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U_f : float
        The flutter speed the ratios refer to [m/s].
    gap_deg : float
        Half-gap [deg], > 0.
    ratios : (float, float)
        Continuation range [U/U_f].
    seeds : sequence of float
        Seed airspeeds [U/U_f].
    preload : float
        Hinge preload [N m/m] (0: the paper's symmetric gap).
    describing : bool
        Add the describing-function prediction and its errors along the branches.
    sweep_step : float
        Step [U/U_f] of the time-simulation up/down sweep drawn over the branches (0: none).
    workers : int
        Processes for the seeds (1: in this process).
    max_points : int
        Most points per branch direction.
    switch : int
        Levels of branch switching at symmetry-breaking and period-doubling points (0: none).

    Returns
    -------
    (dict, dict)
        The JSON summary and the keyword arguments of :func:`plot_continuation`.
    """
    if not gap_deg > 0:
        raise ValueError(f"--gap-deg must be > 0, got {gap_deg}")
    lo, hi = ratios
    if not 0 < lo < hi:
        raise ValueError(f"--ratios must satisfy 0 < lo < hi, got {lo}:{hi}")
    bad = [s for s in seeds if not lo < s < hi]
    if bad:
        raise ValueError(f"--seeds {bad} lie outside --ratios {lo}:{hi}")
    if sweep_step > 0 and (hi - lo) / sweep_step > MAX_VALUES:
        raise ValueError(f"--sweep-step {sweep_step:g} gives {(hi - lo) / sweep_step:.3g} speeds on --ratios "
                         f"{lo}:{hi}; at most {MAX_VALUES}")
    if describing and preload != 0:
        raise ValueError("--describing-function needs a symmetric gap (no --preload)")
    delta = math.radians(gap_deg)
    K = model.section.K_beta
    hinge = FreeplayHinge.symmetric(delta) if preload == 0 else FreeplayHinge.preloaded(delta, preload, K)
    unit = hinge if preload != 0 else FreeplayHinge.symmetric(1.0)  # one branch serves every symmetric gap
    executor = concurrent.futures.ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    orbit_model = well_conditioned(model)
    try:
        found = trace_branches(orbit_model, unit, [s * U_f for s in seeds], lo * U_f, hi * U_f, executor=executor,
                               max_points=max_points, switch=switch)
    finally:
        if executor is not None:
            executor.shutdown()
    if not found.branches:
        raise ValueError("no seed settled on a limit cycle (--seeds): " + found.seeds[0]["status"])
    scale = 1.0 if preload != 0 else delta
    branches = [b.scaled(scale) if scale != 1.0 else b for b in found.branches]
    U_free = flutter_speed(model.with_(flap_stiffness=0.0)).speed_m_s
    hyst = hysteresis_interval(branches, U_free)
    b = model.section.b
    out = {"branches": [_branch_json(br, U_f, delta, b) for br in branches],
           "bifurcations": [_bifurcation_json(k, bif, U_f, delta) for k, br in enumerate(branches)
                            for bif in br.bifurcations],
           "hysteresis_U_ratio": None if hyst is None else [hyst[0] / U_f, hyst[1] / U_f],
           "free_flap_flutter_U_ratio": U_free / U_f,
           "coexisting_cycles_U_ratio": [[a / U_f, c / U_f] for a, c in coexistence_intervals(branches)],
           "seeds": [{"U_ratio": s["U"] / U_f, "status": s["status"], "branch": s["branch"]} for s in found.seeds],
           "switched": [{"from_branch": w["from"], "type": w["type"], "U_ratio": w["U"] / U_f, "status": w["status"],
                         "branch": w["branch"]} for w in found.switched],
           "U_f_m_s": U_f, "model": describe_model(model), "orbit_model": describe_model(orbit_model),
           "gap_deg": gap_deg, "preload_N_m_per_m": preload,
           "gap_scaling": "computed once for a unit gap and scaled (exact for a symmetric gap without preload)"
           if preload == 0 else "preloaded hinge: its own branch (no gap scaling)",
           "newton_iterations_per_point": float(np.mean(np.concatenate(
               [br.iterations[br.iterations > 0] for br in branches]))) if branches else None}
    plot = {"branches": out["branches"], "bifurcations": out["bifurcations"], "sweeps": [], "describing": None}
    if describing:
        grid = np.linspace(lo, hi, 96) * U_f
        sols = describing_curve(model, hinge, grid)
        dfj = {"U_ratio": [s.U / U_f for s in sols], "rms_beta_over_delta": [s.rms_beta_over_delta for s in sols],
               "frequency_hz": [s.frequency_hz for s in sols], "stable": [s.stable for s in sols]}
        errs = [compare_with_branch(model, br) for br in branches]
        dfj["branch_errors"] = [{"U_ratio": e["U"] / U_f, "rms_error": e["rms_error"],
                                 "frequency_error": e["frequency_error"], "stability_agrees": e["stability_agrees"]}
                                for e in errs]
        out["describing_function"] = dfj
        plot["describing"] = dfj
    if sweep_step > 0:
        grid = np.round(np.arange(lo, hi + 1e-9, sweep_step), 10)
        # the symmetric gap of --gap-deg (as before, also with --preload), airspeeds in m/s
        sweeps = [sweep(model, FreeplayHinge.from_deg(gap_deg), grid * U_f, direction=d, U_f=U_f)
                  for d in ("up", "down")]
        plot["sweeps"] = [_sweep_points(s, U_f, delta) for s in sweeps]
        out["sweeps"] = plot["sweeps"]
    return out, plot


def _continuation(args):
    """Limit-cycle branches in airspeed: stable/unstable cycles, bifurcations, hysteresis (Figs. 9-10)."""
    model = model_from_args(args)
    U_f, U_f_model = reference_speed(args, model)
    out, plot = continuation_result(model, U_f, args.gap_deg, args.ratios, args.seeds, args.preload,
                                    args.describing_function, args.sweep_step, args.workers, args.max_points,
                                    args.switch)
    out["U_f_model"] = U_f_model
    out["figure"] = None
    if args.output:
        fig = plot_continuation(**plot, title=f"{describe_model(model)}, gap $\\pm${args.gap_deg:g} deg"
                                + (f", preload {args.preload:g} N m/m" if args.preload else ""))
        out["figure"] = save_figure(fig, args.output)
    return out


def write_continuation_outputs(outdir: str, model: AeroelasticModel, quick: bool = False) -> dict:
    """The continuation part of ``aeroctl paper``: ``continuation.png`` and ``continuation.json`` in ``outdir``.

    Branches (with the describing-function prediction) for the paper's gap
    of ±2.12 deg; the time-simulation sweeps are the paper's Figs. 9-10.

    Parameters
    ----------
    outdir : str
        Existing output directory.
    model : AeroelasticModel
        The model of the paper's freeplay figures (ROM M = 4).
    quick : bool
        Fewer points per branch direction (150 instead of 400).

    Returns
    -------
    dict
        Short summary: files written, hysteresis interval and bifurcations [U/U_f].
    """
    reference = model.with_(kind="peters", M=None)  # the ratios of every paper figure refer to it
    U_f = flutter_speed(reference).speed_m_s
    out, plot = continuation_result(model, U_f, 2.12, describing=True, max_points=150 if quick else 400)
    out["U_f_model"] = describe_model(reference)
    fig = plot_continuation(**plot, title=f"{describe_model(model)}, gap $\\pm$2.12 deg: continued limit cycles")
    png = save_figure(fig, os.path.join(outdir, "continuation.png"))
    path = os.path.join(outdir, "continuation.json")
    with open(path, "w") as fh:
        json.dump(to_jsonable(out, digits=8), fh, indent=1)
    return {"files": [png, path], "hysteresis_U_ratio": out["hysteresis_U_ratio"],
            "bifurcations": [(b["type"], round(b["U_ratio"], 4)) for b in out["bifurcations"]]}


def register(sub):
    """Add the ``continuation`` subcommand."""
    p = sub.add_parser("continuation", help="limit-cycle branches by exact shooting: stability, bifurcations",
                       description=_continuation.__doc__)
    add_model_args(p, default_kind="rom")
    add_reference_args(p)
    p.add_argument("--gap-deg", type=gap_deg, default=2.12, metavar="DEG", help="half-gap [deg]")
    p.add_argument("--preload", type=finite_float, default=0.0, metavar="N_M_PER_M",
                   help="hinge preload [N m/m]: the gap is offset so the spring carries it at beta = 0")
    p.add_argument("--ratios", type=_interval, default=(0.1, 1.05), metavar="LO:HI",
                   help="continuation range [U/U_f]")
    p.add_argument("--seeds", type=positive_float_list, default=list(DEFAULT_SEEDS), metavar="R1,R2,...",
                   help="seed airspeeds [U/U_f]: runs from the gap edge there seed the branches")
    p.add_argument("--describing-function", action="store_true",
                   help="add the describing-function (harmonic balance) prediction and its errors")
    p.add_argument("--sweep-step", type=nonnegative_float, default=0.0, metavar="RATIO",
                   help="also run the up/down time-simulation sweep at this step [U/U_f] (0: none)")
    p.add_argument("--workers", type=positive_int, default=1, help="processes for the seeds")
    p.add_argument("--max-points", type=positive_int, default=400, help="most points per branch direction")
    p.add_argument("--switch", type=nonnegative_int, default=0, metavar="N",
                   help="levels of branch switching at symmetry-breaking and period-doubling points (0: none)")
    add_output_args(p)
    p.set_defaults(func=_continuation)
