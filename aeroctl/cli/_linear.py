"""Subcommands of the linear analysis: modes, flutter, inflow, export, rootlocus,
convergence, validate, paper."""

from __future__ import annotations

import json
import os

import numpy as np

from aeroctl.aero.peters import finite_state_C
from aeroctl.aero.theodorsen import theodorsen_C
from aeroctl.cli._common import (
    add_model_args,
    add_output_args,
    float_list,
    model_from_args,
    positive_float,
)
from aeroctl.flutter import convergence_study, eigen_sweep, flutter_speed
from aeroctl.lti import to_statespace
from aeroctl.section import TypicalSection
from aeroctl.validation import validation_markdown, validation_record


def _modes(args):
    wing = TypicalSection()
    return {"frequencies_hz": wing.frequencies_hz(), "dominant_dof": wing.mode_labels(),
            "damping_ratios": [{"h": wing.zeta_h, "alpha": wing.zeta_alpha, "beta": wing.zeta_beta}[d]
                               for d in wing.mode_labels()]}


def _flutter(args):
    model = model_from_args(args)
    return flutter_speed(model, U_max=args.U_max).as_dict()


def _inflow(args):
    if args.N < 1:
        raise ValueError(f"--N must be >= 1, got {args.N}")
    k = np.asarray(args.k, dtype=float)
    if k.size == 0 or np.any(k <= 0):
        raise ValueError("--k needs reduced frequencies > 0")
    fs, ex = finite_state_C(k, args.N), theodorsen_C(k)
    return {"N": args.N, "k": k, "finite_state": [[c.real, c.imag] for c in fs],
            "theodorsen": [[c.real, c.imag] for c in ex], "abs_error": np.abs(fs - ex)}


def _export(args):
    model = model_from_args(args)
    sys = to_statespace(model, args.U, gust=args.gust)
    data = {"A": sys.A, "B": sys.B, "C": sys.C, "D": sys.D, "U": args.U,
            "states": np.array(sys.state_labels), "inputs": np.array(sys.input_labels),
            "outputs": np.array(sys.output_labels)}
    path = args.output
    ext = os.path.splitext(path)[1].lower()
    if ext == ".npz":
        np.savez(path, **data)
    elif ext == ".mat":
        import scipy.io
        scipy.io.savemat(path, {k: (list(v) if k in ("states", "inputs", "outputs") else v)
                                for k, v in data.items()})
    else:
        raise ValueError(f"-o must end in .npz or .mat, got {path!r}")
    return {"file": path, "n_states": sys.nstates, "states": sys.state_labels,
            "inputs": sys.input_labels, "outputs": sys.output_labels}


def _rootlocus(args):
    from aeroctl.plotting.linear import plot_eigen_sweep
    model = model_from_args(args)
    if args.feedback:
        return _siso_root_locus(args, model)
    if args.points < 2:
        raise ValueError(f"--points must be >= 2, got {args.points}")
    if args.U_end <= args.U_start:
        raise ValueError(f"--U-end {args.U_end} must exceed --U-start {args.U_start}")
    fl = flutter_speed(model)
    U = np.linspace(args.U_start, args.U_end, args.points)
    sweep = eigen_sweep(model, U, progress=True)
    if args.output:
        plot_eigen_sweep(sweep, fl, args.output,
                         title=f"{model.kind} (N={model.N}, M={model.M}): eigenvalues vs U")
    return {"flutter_speed_m_s": fl.speed_m_s, "flutter_frequency_rad_s": fl.frequency_rad_s,
            "branches": sweep.labels, "figure": args.output}


def _siso_root_locus(args, model):
    """Root locus of a proportional loop ``hinge_moment = -k * signal`` at one speed."""
    if args.U is None:
        raise ValueError("--feedback needs --U (the airspeed of the loop) [m/s]")
    if args.k_max <= 0:
        raise ValueError(f"--k-max must be > 0, got {args.k_max}")
    gains = np.linspace(0.0, args.k_max, 400)
    if args.output:
        from aeroctl.plotting.control import plot_root_locus
        plot_root_locus(model, args.U, args.feedback, gains, args.output)
    G = to_statespace(model, args.U)[args.feedback, "hinge_moment"]
    stable = [bool(np.all(np.linalg.eigvals(G.A - k * G.B @ G.C).real < 0)) for k in gains]
    return {"U_m_s": args.U, "signal": args.feedback, "k_max": args.k_max,
            "stable_fraction_of_gains": float(np.mean(stable)), "figure": args.output}


def _convergence(args):
    from aeroctl.plotting.linear import plot_convergence
    if not 1 <= args.max_order <= 40:
        raise ValueError(f"--max-order must be in [1, 40], got {args.max_order}")
    study = convergence_study(orders=range(1, args.max_order + 1))
    if args.output:
        plot_convergence(study, args.output)
    return study


def _validate(args):
    rec = validation_record()
    if args.update:
        from aeroctl.validation import update_markdown_file
        update_markdown_file(args.update, rec)
        return {"updated": args.update}
    if args.markdown:
        print(validation_markdown(rec), end="")
        return None
    return rec


def _paper(args):
    """Reproduce the paper's linear results (Table 1, Figs. 3, 4, flutter point)."""
    from aeroctl.plotting.linear import plot_convergence, plot_eigen_sweep, plot_lift_deficiency
    out = args.output
    os.makedirs(out, exist_ok=True)
    rec = validation_record()
    with open(os.path.join(out, "validation.md"), "w") as fh:
        fh.write(validation_markdown(rec))
    study = convergence_study()
    plot_convergence(study, os.path.join(out, "fig3_convergence.png"))
    rom4 = model_from_args(args, kind="rom", M=4)
    fl = flutter_speed(rom4)
    plot_eigen_sweep(eigen_sweep(rom4, np.linspace(1, 40, 400), progress=True), fl,
                     os.path.join(out, "fig4_rom_M4.png"))
    k = np.logspace(-2, 1, 200)
    plot_lift_deficiency(k, {N: finite_state_C(k, N) for N in (2, 4, 10)}, theodorsen_C(k),
                         os.path.join(out, "lift_deficiency.png"))
    summary = {"table1_frequencies_hz": rec["frequencies_hz"], "flutter": rec["flutter_peters_N10"],
               "flutter_exact_flap": rec["flutter_peters_N10_exact_flap"],
               "fig3": study, "output_dir": out}
    extra = _paper_nonlinear(args, out)
    if extra:
        summary["nonlinear"] = extra
    from aeroctl.cli import _to_jsonable
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(_to_jsonable(summary), fh, indent=2)
    if args.json:
        return summary
    short = {"output_dir": out, "files": sorted(os.listdir(out)),
             "table1_frequencies_hz": [round(v, 3) for v in rec["frequencies_hz"].values()],
             "flutter_speed_m_s": round(rec["flutter_peters_N10"]["speed_m_s"], 3),
             "flutter_frequency_rad_s": round(rec["flutter_peters_N10"]["frequency_rad_s"], 2),
             "ratio_N2_over_N10": round(rec["ratio_peters_N2"], 4)}
    if extra and "fig9_boundaries" in extra:
        short["freeplay_boundaries_U_over_U_f"] = [
            {k: (round(v, 3) if isinstance(v, float) else v) for k, v in b.items()} for b in extra["fig9_boundaries"]]
    return short


def _paper_nonlinear(args, out):
    """Hook for the freeplay reproductions (Figs. 5-10) when that module is present."""
    try:
        from aeroctl.cli._freeplay import paper_figures
    except ImportError:
        return None
    return paper_figures(out, quick=args.quick)


def register(sub):
    """Register the linear-analysis subcommands."""
    p = sub.add_parser("modes", help="coupled in-vacuo frequencies (paper Table 1)")
    add_output_args(p, figure=False)
    p.set_defaults(func=_modes)

    p = sub.add_parser("flutter", help="linear flutter speed and frequency")
    add_model_args(p)
    p.add_argument("--U-max", type=positive_float, default=100.0, help="search limit [m/s]")
    add_output_args(p, figure=False)
    p.set_defaults(func=_flutter)

    p = sub.add_parser("inflow", help="finite-state vs exact Theodorsen C(k)")
    p.add_argument("--N", type=int, default=10)
    p.add_argument("--k", type=float_list, default=[0.05, 0.2, 0.5], help="comma list of k")
    add_output_args(p, figure=False)
    p.set_defaults(func=_inflow)

    p = sub.add_parser("export", help="state-space model at U to .npz or .mat")
    add_model_args(p)
    p.add_argument("--U", type=positive_float, required=True, help="airspeed [m/s]")
    p.add_argument("--gust", action="store_true", help="add the gust input")
    p.add_argument("-o", "--output", required=True, help="file .npz or .mat")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_export)

    p = sub.add_parser("rootlocus", help="eigenvalues vs airspeed (paper Fig. 4)")
    add_model_args(p, default_kind="rom")
    p.add_argument("--U-start", type=positive_float, default=1.0)
    p.add_argument("--U-end", type=positive_float, default=40.0)
    p.add_argument("--points", type=int, default=400)
    p.add_argument("--feedback", choices=("h", "alpha", "beta"), default=None,
                   help="instead: SISO root locus of hinge_moment = -k * SIGNAL at --U")
    p.add_argument("--U", type=positive_float, default=None, help="airspeed of the SISO loop [m/s]")
    p.add_argument("--k-max", type=float, default=50.0, help="largest gain of the SISO locus")
    add_output_args(p)
    p.set_defaults(func=_rootlocus)

    p = sub.add_parser("convergence", help="U_f(M)/U_f(N=10) (paper Fig. 3)")
    p.add_argument("--max-order", type=int, default=10)
    add_output_args(p)
    p.set_defaults(func=_convergence)

    p = sub.add_parser("validate", help="validation record (paper / ours / exact)")
    p.add_argument("--markdown", action="store_true", help="print the Markdown table")
    p.add_argument("--update", metavar="FILE", help="rewrite the table between the validation markers of FILE")
    add_output_args(p, figure=False)
    p.set_defaults(func=_validate)

    p = sub.add_parser("paper", help="reproduce the paper's tables and figures into a folder")
    add_model_args(p)
    p.add_argument("-o", "--output", default="out", help="output folder (default: out)")
    p.add_argument("--quick", action="store_true", help="coarser nonlinear sweeps")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_paper)
