"""Argument helpers shared by the subcommand modules."""

from __future__ import annotations

import argparse
import math

from aeroctl.model import MODEL_KINDS, AeroelasticModel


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


def float_list(text: str) -> list[float]:
    """argparse type: comma-separated finite numbers."""
    return [finite_float(t) for t in text.split(",") if t.strip()]


def float_range(text: str) -> list[float]:
    """argparse type: ``start:stop:step`` (inclusive stop) or comma list."""
    if ":" not in text:
        return float_list(text)
    parts = [finite_float(t) for t in text.split(":")]
    if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
        raise argparse.ArgumentTypeError(f"range must be start:stop:step with step > 0, got {text!r}")
    start, stop, step = parts
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    return [start + i * step for i in range(count)]


def int_range(text: str) -> list[int]:
    """argparse type: ``lo:hi`` (inclusive) or comma-separated integers."""
    try:
        if ":" in text:
            lo, hi = (int(t) for t in text.split(":"))
            if hi < lo:
                raise ValueError
            return list(range(lo, hi + 1))
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected lo:hi or a comma list of integers, got {text!r}") from None


def add_model_args(parser: argparse.ArgumentParser, default_kind: str = "peters", default_M: int = 4):
    """Add ``--model --N --M --n --flap-loads`` to a subcommand."""
    parser.add_argument("--model", choices=MODEL_KINDS, default=default_kind,
                        help="aerodynamic model (default: %(default)s)")
    parser.add_argument("--N", type=int, default=10, help="Peters inflow states (default 10)")
    parser.add_argument("--M", type=int, default=default_M, help="ROM order (default %(default)s)")
    parser.add_argument("--n", type=int, default=10, help="Chebyshev expansion index (default 10)")
    parser.add_argument("--flap-loads", choices=("chebyshev", "exact"), default="chebyshev",
                        help="flap loads: the paper's truncated series or Theodorsen's closed forms")


def model_from_args(args, **changes) -> AeroelasticModel:
    """Build the :class:`AeroelasticModel` described by ``add_model_args`` options."""
    M = None if args.model == "peters" else args.M
    if M is not None and M > args.N:
        raise ValueError(f"--M {M} exceeds --N {args.N}")
    if args.N < 1:
        raise ValueError(f"--N must be >= 1, got {args.N}")
    opts = dict(kind=args.model, N=args.N, M=M, n=args.n, flap_loads=args.flap_loads)
    opts.update(changes)
    return AeroelasticModel(**opts)


def add_output_args(parser: argparse.ArgumentParser, figure: bool = True):
    """Add ``--json`` (and ``-o FILE`` for a figure)."""
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    if figure:
        parser.add_argument("-o", "--output", default=None, help="save the figure to this file")
