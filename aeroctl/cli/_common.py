"""What every subcommand shares: argument types, the wing and model options,
the flutter-speed convention, run-length guard, progress, output and figures.

Conventions of the command line (the library itself is SI throughout):

* ``--wing FILE`` (TOML, see :meth:`aeroctl.TypicalSection.from_file`, or
  the name of a built-in wing) and ``--rho`` [kg/m^3] describe the wing and
  the air on every command that builds a model; without ``--wing`` the
  paper's wing is used, without ``--rho`` the wing file's density.
* ``--U-ratio`` is a fraction of ``U_f``, the open-loop flutter speed of the
  *reference* model: the full Peters model of the same wing and air (same
  ``--N``, ``--n``, ``--flap-loads``), unless the user names another with
  ``--U-f`` [m/s] or ``--U-f-model this``. Every command that uses it prints
  ``U_f_m_s`` and ``U_f_model``.
* Ratios and degrees are converted to SI here, once; argparse types check
  each flag where it is read, so a message always names the user's flag.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np
from tqdm import tqdm

from aeroctl.flutter import flutter_speed
from aeroctl.model import MODEL_KINDS, AeroelasticModel
from aeroctl.plotting import save_figure as _save_figure
from aeroctl.section import TypicalSection, builtin_wings

__all__ = [
    "HelpFormatter", "finite_float", "positive_float", "nonnegative_float", "positive_int", "float_list",
    "positive_float_list", "float_range", "int_range", "add_wing_args", "add_model_args", "add_reference_args",
    "add_output_args", "section_from_args", "model_from_args", "describe_model", "reference_speed",
    "check_run_length", "progress", "save_figure", "to_jsonable", "format_human", "MAX_SAMPLES", "MAX_VALUES",
    "output_file", "FIGURE_SUFFIXES", "nonnegative_int", "gap_deg", "gap_deg_list", "GAP_DEG_RANGE",
]

#: Largest number of stored output samples a command accepts (about 1 GB at 60 states).
MAX_SAMPLES = 2_000_000
#: Most values a range flag (``start:stop:step``, ``lo:hi``) may expand to.
MAX_VALUES = 10_000


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` shows every default (flags off by default and unset options show none)."""

    def _get_help_string(self, action):
        if action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


# -- argparse types: each flag is checked once, where it is read ------------
def finite_float(text: str) -> float:
    """argparse type: a finite real number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _int_at_least(text, 0)


def _int_at_least(text: str, lowest: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < lowest:
        raise argparse.ArgumentTypeError(f"must be >= {lowest}, got {text!r}")
    return value


def output_file(suffixes=None):
    """argparse type factory: a file name, not a directory, ending in one of ``suffixes`` (lower case) if
    given, so the file written is the one named (matplotlib and NumPy would otherwise add an extension)."""

    def parse(text: str) -> str:
        if not text or os.path.isdir(text):
            raise argparse.ArgumentTypeError(f"needs a file name, got {text!r}" + (" (a directory)" if text else ""))
        suffix = os.path.splitext(text)[1]
        if suffixes is not None and suffix not in suffixes:
            raise argparse.ArgumentTypeError(f"the file name must end in {', '.join(suffixes)}, got {text!r}")
        return text

    return parse


#: File types a figure may be written as (``-o``).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


#: Half-gaps the freeplay commands accept [deg]: the analysis thresholds scale with the gap, so a
#: vanishing gap reads every run as divergent, and beyond 45 deg the flap is not a small-angle flap.
GAP_DEG_RANGE = (1e-4, 45.0)


def gap_deg(text: str) -> float:
    """argparse type: a half-gap [deg] within :data:`GAP_DEG_RANGE`."""
    value = finite_float(text)
    lo, hi = GAP_DEG_RANGE
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"must be in [{lo:g}, {hi:g}] deg, got {text!r}")
    return value


def gap_deg_list(text: str) -> list[float]:
    """argparse type: a non-empty comma list of half-gaps [deg] (:func:`gap_deg`)."""
    values = [gap_deg(t) for t in text.split(",") if t.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"needs at least one value, got {text!r}")
    return values


def float_list(text: str) -> list[float]:
    """argparse type: comma-separated finite numbers."""
    return [finite_float(t) for t in text.split(",") if t.strip()]


def positive_float_list(text: str) -> list[float]:
    """argparse type: a non-empty comma list of numbers > 0."""
    values = [positive_float(t) for t in text.split(",") if t.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"needs at least one value, got {text!r}")
    return values


def float_range(text: str) -> list[float]:
    """argparse type: ``start:stop:step`` (inclusive stop) or a comma list, all > 0.

    The values are rounded to 10 decimals, so ``0.1:1:0.02`` gives ``0.47``,
    not ``0.4700000000000001``.
    """
    if ":" not in text:
        return positive_float_list(text)
    parts = [finite_float(t) for t in text.split(":")]
    if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0] or parts[0] <= 0:
        raise argparse.ArgumentTypeError(f"range must be start:stop:step with 0 < start <= stop and step > 0, "
                                         f"got {text!r}")
    start, stop, step = parts
    count = math.floor((stop - start) / step + 1e-9) + 1
    if not count <= MAX_VALUES:
        raise argparse.ArgumentTypeError(f"range {text!r} has {count:.3g} values; at most {MAX_VALUES} "
                                         "(a larger step)")
    return [round(start + i * step, 10) for i in range(int(count))]


def int_range(text: str) -> list[int]:
    """argparse type: ``lo:hi`` (inclusive) or comma-separated integers."""
    try:
        if ":" in text:
            lo, hi = (int(t) for t in text.split(":"))
            if hi < lo:
                raise ValueError
            if hi - lo + 1 > MAX_VALUES:
                raise argparse.ArgumentTypeError(f"range {text!r} has {hi - lo + 1} values; at most {MAX_VALUES}")
            return list(range(lo, hi + 1))
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected lo:hi or a comma list of integers, got {text!r}") from None


# -- wing, model and the flutter-speed convention ----------------------------
def add_wing_args(parser: argparse.ArgumentParser, rho: bool = True):
    """Add ``--wing FILE`` (and ``--rho``) to a subcommand."""
    parser.add_argument("--wing", metavar="FILE", default=None,
                        help="wing file (TOML, as written by TypicalSection.to_file) or a built-in wing: "
                             f"{', '.join(builtin_wings())}; default: the paper's wing")
    if rho:
        parser.add_argument("--rho", type=positive_float, default=None, metavar="KG_M3",
                            help="air density [kg/m^3]; default: the wing file's rho (1.225 for the paper's wing)")


def add_model_args(parser: argparse.ArgumentParser, default_kind: str = "peters", default_M: int = 4):
    """Add ``--wing --rho --model --N --M --n --flap-loads`` to a subcommand."""
    add_wing_args(parser)
    parser.add_argument("--model", choices=MODEL_KINDS, default=default_kind,
                        help="aerodynamic model: full Peters, eigenmode ROM, ROM + static correction")
    parser.add_argument("--N", type=positive_int, default=10, metavar="INFLOW_STATES",
                        help="number of Peters inflow states")
    parser.add_argument("--M", type=int, default=default_M, metavar="ROM_ORDER",
                        help="ROM order: retained aerodynamic eigenmodes (ignored for --model peters)")
    parser.add_argument("--n", type=int, default=10, metavar="CHEBYSHEV_INDEX",
                        help="Chebyshev expansion index of the deformable airfoil")
    parser.add_argument("--flap-loads", choices=("chebyshev", "exact"), default="chebyshev",
                        help="flap loads: the paper's truncated series or Theodorsen's closed forms")


def add_reference_args(parser: argparse.ArgumentParser):
    """Add ``--U-f`` and ``--U-f-model``: what ``U_f`` in ``--U-ratio`` means."""
    parser.add_argument("--U-f", type=positive_float, default=None, metavar="M_S",
                        help="flutter speed that the speed ratios refer to [m/s]; default: computed, "
                             "see --U-f-model")
    parser.add_argument("--U-f-model", choices=("reference", "this"), default="reference",
                        help="U_f of the reference full Peters model of this wing, or of the --model used")
    parser.add_argument("--U-f-max", type=positive_float, default=None, metavar="M_S",
                        help="upper end of the search for U_f [m/s]; default: 100, or 10 b omega_max for a stiff wing")


def section_from_args(args) -> TypicalSection:
    """The wing named by ``--wing`` (the paper's wing without it), in the air of ``--rho`` if given."""
    path = getattr(args, "wing", None)
    if path is None:
        wing = TypicalSection()
    else:
        path = builtin_wings().get(path, path)
        if not os.path.isfile(path):
            raise ValueError(f"--wing: no such file {path!r} (built-in wings: {', '.join(builtin_wings())})")
        wing = TypicalSection.from_file(path)
    rho = getattr(args, "rho", None)
    return wing if rho is None else wing.replace(rho=rho)


def model_from_args(args, **changes) -> AeroelasticModel:
    """The :class:`AeroelasticModel` described by the ``add_model_args`` options."""
    opts = dict(section=section_from_args(args), kind=args.model, N=args.N,
                M=None if args.model == "peters" else args.M, n=args.n, flap_loads=args.flap_loads)
    opts.update(changes)
    if opts["kind"] == "peters":
        opts["M"] = None
    return AeroelasticModel(**opts)


def describe_model(model: AeroelasticModel) -> str:
    """Short description, e.g. ``"peters N=10"``, ``"rom M=4 (N=10)"``, ``"... exact flap loads"``."""
    text = f"{model.kind} N={model.N}" if model.kind == "peters" else f"{model.kind} M={model.M} (N={model.N})"
    if model.flap_loads != "chebyshev":
        text += f", {model.flap_loads} flap loads"
    if model.rho != TypicalSection().rho:
        text += f", rho={model.rho:g} kg/m^3"
    return text


def reference_speed(args, model: AeroelasticModel) -> tuple[float, str]:
    """``(U_f [m/s], which model)`` that ``--U-ratio`` refers to (see the module docstring)."""
    if getattr(args, "U_f", None) is not None:
        return args.U_f, "given by --U-f"
    ref = model if getattr(args, "U_f_model", "reference") == "this" else model.with_(kind="peters", M=None)
    return flutter_speed(ref, U_max=args.U_f_max).speed_m_s, describe_model(ref)


def check_run_length(t_end: float, dt: float, n_states: int, t_flag: str = "--t-end", dt_flag: str = "--dt"):
    """Refuse a run whose stored output would exceed :data:`MAX_SAMPLES`, before allocating anything."""
    samples = t_end / dt
    if samples > MAX_SAMPLES:
        gigabytes = samples * n_states * 8 / 1e9
        raise ValueError(f"{t_flag} {t_end:g} s at {dt_flag} {dt:g} s would store {samples:.3g} samples of "
                         f"{n_states} states ({gigabytes:.3g} GB); the limit is {MAX_SAMPLES:.0e} samples: "
                         f"use {t_flag} <= {MAX_SAMPLES * dt:g} or a larger {dt_flag}")


def progress(iterable=None, **options):
    """A tqdm progress bar on stderr (the command line's only; the library stays quiet)."""
    return tqdm(iterable, file=sys.stderr, leave=False, dynamic_ncols=True, **options)


# -- output ----------------------------------------------------------------
def add_output_args(parser: argparse.ArgumentParser, figure: bool = True):
    """Add ``--json`` (and ``-o FILE`` for a figure)."""
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON (full precision)")
    if figure:
        parser.add_argument("-o", "--output", default=None, metavar="FILE", type=output_file(FIGURE_SUFFIXES),
                            help="save the figure to this file (.png, .pdf, .svg)")


def save_figure(fig, path: str) -> str:
    """Save ``fig`` to ``path`` and close it; returns the path written."""
    return _save_figure(fig, path)


def to_jsonable(obj, digits: int | None = None):
    """Plain JSON types from nested dicts, lists, arrays and numpy scalars.

    Complex numbers become ``[real, imag]`` and non-finite floats None; with ``digits`` floats are rounded to that
    many significant digits (no float noise in files meant to be read).
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist(), digits)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.complexfloating, complex)):
        return [to_jsonable(obj.real, digits), to_jsonable(obj.imag, digits)]
    if isinstance(obj, (np.floating, float)):
        if not np.isfinite(obj):
            return None
        return float(obj) if digits is None else float(f"{float(obj):.{digits}g}")
    return obj


def _human(value) -> str:
    if value is None or value == "":
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.5g}"
    if isinstance(value, list):
        if value and isinstance(value[0], list):
            return f"[{len(value)} x {len(value[0])} values; --json prints them]"
        if len(value) > 12:
            return f"[{len(value)} values: {_human(value[0])} ... {_human(value[-1])}]"
        return "[" + ", ".join(_human(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_human(v)}" for k, v in value.items()) + "}"
    return str(value)


def format_human(result: dict, indent: str = "") -> str:
    """``key: value`` lines with rounded numbers (5 significant digits); long lists abbreviated."""
    lines = []
    for key, value in result.items():
        if isinstance(value, dict) and value and len(_human(value)) > 100:
            lines.append(f"{indent}{key}:")
            lines.append(format_human(value, indent + "  "))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value) \
                and len(_human(value)) > 100:
            lines.append(f"{indent}{key}:")
            lines += [f"{indent}  - {_human(v)[1:-1]}" for v in value]
        else:
            lines.append(f"{indent}{key}: {_human(value)}")
    return "\n".join(lines)
