"""Subcommands of the linear analysis: modes, flutter, inflow, export, rootlocus,
convergence, validate, paper."""

from __future__ import annotations

import argparse
import os

import numpy as np

from aeroctl.aero.peters import finite_state_C
from aeroctl.aero.theodorsen import theodorsen_C
from aeroctl.cli._common import (
    MAX_VALUES,
    add_model_args,
    add_output_args,
    add_wing_args,
    describe_model,
    model_from_args,
    output_file,
    positive_float,
    positive_float_list,
    positive_int,
    progress,
    save_figure,
    section_from_args,
)
from aeroctl.cli._continuation import write_continuation_outputs
from aeroctl.cli._freeplay import PAPER_STEPS, paper_figures
from aeroctl.cli._report import write_report, write_results
from aeroctl.feedback import siso_root_locus
from aeroctl.flutter import convergence_study, eigen_sweep, flutter_speed, spectral_abscissa
from aeroctl.lti import save_plant, to_statespace
from aeroctl.model import AeroelasticModel
from aeroctl.plotting import plot_convergence, plot_eigen_sweep, plot_lift_deficiency, plot_root_locus
from aeroctl.validation import update_markdown_file, validation_markdown, validation_record

#: Largest Peters order / ROM order the convergence study accepts.
MAX_ORDER = 12  # the Peters matrices are refused beyond (too ill-conditioned: designs/model.md)


def _order(text: str) -> int:
    value = positive_int(text)
    if value > MAX_ORDER:
        raise argparse.ArgumentTypeError(f"must be in [1, {MAX_ORDER}], got {text!r}")
    return value


def _modes(args):
    wing = section_from_args(args)
    damping = {"h": wing.zeta_h, "alpha": wing.zeta_alpha, "beta": wing.zeta_beta}
    return {"frequencies_hz": wing.frequencies_hz(), "dominant_dof": wing.mode_labels(),
            "damping_ratios": [damping[d] for d in wing.mode_labels()]}


def _flutter(args):
    model = model_from_args(args)
    fl = flutter_speed(model, U_max=args.U_max)
    return {**fl.as_dict(), "instability": "divergence" if fl.is_divergence(model.section.b) else "flutter",
            "model": describe_model(model)}


def _inflow(args):
    k = np.asarray(args.k, dtype=float)
    fs, ex = finite_state_C(k, args.N), theodorsen_C(k)
    return {"N": args.N, "k": k, "finite_state": [[c.real, c.imag] for c in fs],
            "theodorsen": [[c.real, c.imag] for c in ex], "abs_error": np.abs(fs - ex)}


def _export(args):
    model = model_from_args(args)
    sys = to_statespace(model, args.U, gust=args.gust, aero_outputs=args.aero_outputs)
    path = save_plant(args.output, sys, model, args.U)
    return {"file": path, "n_states": sys.nstates, "states": sys.state_labels,
            "inputs": sys.input_labels, "outputs": sys.output_labels, "model": describe_model(model)}


def _rootlocus(args):
    model = model_from_args(args)
    if args.feedback:
        return _siso_root_locus(args, model)
    if not 2 <= args.points <= MAX_VALUES:
        raise ValueError(f"--points must be in [2, {MAX_VALUES}], got {args.points}")
    if args.U_end <= args.U_start:
        raise ValueError(f"--U-end {args.U_end} must exceed --U-start {args.U_start}")
    U = np.linspace(args.U_start, args.U_end, args.points)
    sweep = eigen_sweep(model, U)
    fl = _flutter_in_range(model, args.U_start, args.U_end)
    out = {"flutter_speed_m_s": fl and fl.speed_m_s, "flutter_frequency_rad_s": fl and fl.frequency_rad_s,
           "model": describe_model(model), "branches": sweep.labels,
           "eigenvalues": {"U_m_s": sweep.U, "real_1_s": sweep.eigenvalues.real,
                           "imag_rad_s": sweep.eigenvalues.imag,
                           "layout": "[speed][branch], branches in the order of 'branches'"},
           "figure": None}
    if args.output:
        out["figure"] = save_figure(plot_eigen_sweep(sweep, fl, model=describe_model(model)), args.output)
    return out


def _flutter_in_range(model, U_start, U_end):
    """The flutter point if the model flutters between the two speeds [m/s], else None."""
    if spectral_abscissa(model, U_start) >= 0 or spectral_abscissa(model, U_end) < 0:
        return None
    return flutter_speed(model, U_min=U_start, U_max=U_end)


def _siso_root_locus(args, model):
    """Root locus of a proportional loop ``hinge_moment = -k * signal`` at one speed."""
    if args.U is None:
        raise ValueError("--feedback needs --U (the airspeed of the loop) [m/s]")
    rl = siso_root_locus(model, args.U, args.feedback, np.linspace(0.0, args.k_max, 400))
    out = {"U_m_s": args.U, "signal": args.feedback, "k_max": args.k_max, "model": describe_model(model),
           "stable_fraction_of_gains": float(np.mean(rl["stable"])), "figure": None}
    if args.output:
        fig = plot_root_locus(rl["loci"], rl["poles"], rl["zeros"], args.feedback, args.U, rl["gains"])
        out["figure"] = save_figure(fig, args.output)
    return out


def _reference_model(args) -> AeroelasticModel:
    return AeroelasticModel(section=section_from_args(args))


def _convergence(args):
    study = convergence_study(_reference_model(args), orders=range(1, args.max_order + 1))
    if args.output:
        study["figure"] = save_figure(plot_convergence(study), args.output)
    return study


def _validate(args):
    chosen = [flag for flag, on in (("--markdown", args.markdown), ("--update", args.update), ("--json", args.json))
              if on]
    if len(chosen) > 1:
        raise ValueError(f"{' and '.join(chosen)} choose different outputs: give one (--markdown prints the table, "
                         "--update rewrites a file, --json prints the numbers)")
    rec = validation_record(section_from_args(args))
    if args.update:
        update_markdown_file(args.update, rec)
        return {"updated": args.update}
    if args.markdown:
        print(validation_markdown(rec), end="")
        return None
    return rec


def _paper(args):
    """Reproduce the paper's tables and figures (linear and nonlinear) into a folder, with a report."""
    if args.model != "peters" or args.M != 4:  # (the argparse defaults)
        raise ValueError("--model and --M do not apply to paper: it reproduces the paper's own models (full "
                         "Peters and the eigenmode ROM M = 4); --wing, --rho, --N, --n and --flap-loads do")
    out = args.output
    os.makedirs(out, exist_ok=True)
    figures = {}
    with progress(total=5 + PAPER_STEPS, desc="paper", unit="step") as bar:
        bar.set_postfix_str("validation record")
        rec = validation_record(section_from_args(args))
        with open(os.path.join(out, "validation.md"), "w") as fh:
            fh.write(validation_markdown(rec))
        bar.update()
        bar.set_postfix_str("Fig. 3")
        study = convergence_study(_reference_model(args))
        figures["fig3"] = save_figure(plot_convergence(study), os.path.join(out, "fig3_convergence.png"))
        bar.update()
        bar.set_postfix_str("Fig. 4")
        rom4 = model_from_args(args, kind="rom", M=4)
        fl = flutter_speed(rom4)
        sweep = eigen_sweep(rom4, np.linspace(1, 40, 400))
        figures["fig4"] = save_figure(plot_eigen_sweep(sweep, fl, model=describe_model(rom4)),
                                      os.path.join(out, "fig4_rom_M4.png"))
        bar.update()
        bar.set_postfix_str("C(k)")
        k = np.logspace(-2, 1, 200)
        figures["lift_deficiency"] = save_figure(
            plot_lift_deficiency(k, {N: finite_state_C(k, N) for N in (2, 4, 10)}, theodorsen_C(k)),
            os.path.join(out, "lift_deficiency.png"))
        bar.update()
        nonlinear, nonlinear_figures = paper_figures(out, quick=args.quick, bar=bar,
                                                               section=section_from_args(args))
        figures.update(nonlinear_figures)
        bar.set_postfix_str("continuation")
        continuation = write_continuation_outputs(out, model_from_args(args, kind="rom", M=4), args.quick)
        figures["continuation"] = continuation["files"][0]
        bar.set_postfix_str("report")
        summary = {"table1_frequencies_hz": rec["frequencies_hz"], "flutter": rec["flutter_peters_N10"],
                   "flutter_exact_flap": rec["flutter_peters_N10_exact_flap"], "fig3": study,
                   "output_dir": out, "nonlinear": nonlinear, "continuation": continuation}
        report = write_report(out, rec, nonlinear, figures)
        write_results(out, summary)
        bar.update()
    if args.json:
        return {**summary, "report": report, "figures": figures}
    return {"output_dir": out, "report": report, "files": sorted(os.listdir(out)),
            "table1_frequencies_hz": [round(v, 3) for v in rec["frequencies_hz"].values()],
            "flutter_speed_m_s": round(rec["flutter_peters_N10"]["speed_m_s"], 3),
            "flutter_frequency_rad_s": round(rec["flutter_peters_N10"]["frequency_rad_s"], 2),
            "ratio_N2_over_N10": round(rec["ratio_peters_N2"], 4),
            "freeplay_boundaries_U_over_U_f": nonlinear["fig9_boundaries"]}


def register(sub):
    """Register the linear-analysis subcommands on the ``aeroctl`` subparsers."""
    p = sub.add_parser("modes", help="coupled in-vacuo frequencies (paper Table 1)",
                       description="Coupled in-vacuo natural frequencies, dominant DOF and damping ratio of "
                                   "each mode (paper Table 1).")
    add_wing_args(p, rho=False)
    add_output_args(p, figure=False)
    p.set_defaults(func=_modes)

    p = sub.add_parser("flutter", help="linear flutter speed and frequency",
                       description="Linear flutter speed and frequency of the model "
                                   "(the paper's Peters N=10: 23.81 m/s).")
    add_model_args(p)
    p.add_argument("--U-max", type=positive_float, default=None, metavar="M_S",
                   help="search limit [m/s]; default: 100, or 10 b omega_max for a stiff wing")
    add_output_args(p, figure=False)
    p.set_defaults(func=_flutter)

    p = sub.add_parser("inflow", help="finite-state vs exact Theodorsen C(k)",
                       description="Peters' finite-state lift deficiency against Theodorsen's C(k).")
    p.add_argument("--N", type=_order, default=10, metavar="INFLOW_STATES", help="number of Peters inflow states")
    p.add_argument("--k", type=positive_float_list, default="0.05,0.2,0.5", metavar="K_LIST",
                   help="comma list of reduced frequencies k = omega b / U [-]")
    add_output_args(p, figure=False)
    p.set_defaults(func=_inflow)

    p = sub.add_parser("export", help="state-space model at U to .npz or .mat",
                       description="The model at one airspeed as A, B, C, D with signal names (.npz or .mat).")
    add_model_args(p)
    p.add_argument("--U", type=positive_float, required=True, metavar="M_S", help="airspeed [m/s]")
    p.add_argument("--gust", action="store_true", help="add the gust input w_g [m/s]")
    p.add_argument("--aero-outputs", action="store_true", help="also output the aerodynamic states [m/s]")
    p.add_argument("-o", "--output", required=True, metavar="FILE", type=output_file((".npz", ".mat")),
                   help="file .npz or .mat")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_export)

    p = sub.add_parser("rootlocus", help="eigenvalues vs airspeed (paper Fig. 4)",
                       description="Eigenvalues against airspeed with branch tracking (paper Fig. 4); with "
                                   "--feedback, a SISO root locus at one airspeed instead.")
    add_model_args(p, default_kind="rom")
    p.add_argument("--U-start", type=positive_float, default=1.0, metavar="M_S", help="first airspeed [m/s]")
    p.add_argument("--U-end", type=positive_float, default=40.0, metavar="M_S", help="last airspeed [m/s]")
    p.add_argument("--points", type=positive_int, default=400, help="number of airspeeds")
    p.add_argument("--feedback", choices=("h", "alpha", "beta"), default=None,
                   help="instead: SISO root locus of hinge_moment = -k * SIGNAL at --U")
    p.add_argument("--U", type=positive_float, default=None, metavar="M_S", help="airspeed of the SISO loop [m/s]")
    p.add_argument("--k-max", type=positive_float, default=50.0,
                   help="largest gain of the SISO locus [N m/m per unit of the signal]")
    add_output_args(p)
    p.set_defaults(func=_rootlocus)

    p = sub.add_parser("convergence", help="U_f(M)/U_f(N=10) (paper Fig. 3)",
                       description="Flutter-speed convergence with the model order (paper Fig. 3).")
    add_wing_args(p)
    p.add_argument("--max-order", type=_order, default=10, help="largest M (and N) studied")
    add_output_args(p)
    p.set_defaults(func=_convergence)

    p = sub.add_parser("validate", help="validation record (paper / ours / exact)",
                       description="The validation record: paper value, ours, and the exact-theory values.")
    add_wing_args(p)
    p.add_argument("--markdown", action="store_true", help="print the Markdown table")
    p.add_argument("--update", metavar="FILE", default=None,
                   help="rewrite the table between the validation markers of FILE")
    add_output_args(p, figure=False)
    p.set_defaults(func=_validate)

    p = sub.add_parser("paper", help="reproduce the paper's tables and figures into a folder",
                       description="Reproduce Table 1, the flutter point and Figs. 3-10 into a folder, with "
                                   "report.md (paper / ours / difference / why) and results.json.")
    add_model_args(p)
    p.add_argument("-o", "--output", default="out", metavar="DIR", help="output folder")
    p.add_argument("--quick", action="store_true", help="coarser nonlinear sweeps")
    p.add_argument("--json", action="store_true", help="print all numbers as JSON")
    p.set_defaults(func=_paper)
