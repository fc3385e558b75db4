"""The ``aeroctl`` command line: a thin layer over the public API.

Every subcommand family lives in a small module with a ``register(subparsers)``
function, registered explicitly below. A handler returns a JSON-able dict,
printed with ``--json`` or as rounded ``key: value`` lines. Bad input exits
with status 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
import zipfile

import matplotlib
from slycot.exceptions import SlycotError

from aeroctl.cli import _clearance, _continuation, _control, _freeplay, _linear, _nmpc
from aeroctl.cli._common import HelpFormatter, format_human, to_jsonable

__all__ = ["main", "build_parser"]

#: The subcommand modules, in the order their commands appear in ``--help``.
SUBCOMMAND_MODULES = (_linear, _freeplay, _continuation, _control, _clearance, _nmpc)


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit status 2, and whose help shows defaults."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (used by :func:`main` and the docs).

    Returns
    -------
    argparse.ArgumentParser
        With one subparser per command of every module in ``SUBCOMMAND_MODULES``.
    """
    parser = _Parser(prog="aeroctl", description="Aeroelastic modelling and flutter suppression of a typical "
                                                 "section with a flap (Tang, Conner & Dowell 1998). "
                                                 "'aeroctl COMMAND --help' shows each command's options.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for module in SUBCOMMAND_MODULES:
        module.register(sub)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``aeroctl`` console script.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 2 on bad input (one line on stderr).
    """
    matplotlib.use("Agg")  # the command line only writes files; a library never picks the backend
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a one-line usage error (2)
        return exc.code
    with warnings.catch_warnings(record=True) as caught:  # a refused run prints its one line, not its warnings
        try:
            result = args.func(args)
        except (ValueError, TypeError, OSError, zipfile.BadZipFile) as exc:
            return _refuse(args.command, exc)
        except SlycotError as exc:  # (some are also ArithmeticErrors)
            return _refuse(args.command, exc, "the linear-algebra routine refused the problem: ")
        except ArithmeticError as exc:  # overflow, division by zero: out-of-range input
            return _refuse(args.command, exc, "the input is out of the range the numbers can hold: ")
        except MemoryError as exc:
            return _refuse(args.command, exc, "not enough memory (a grid, list or run too large): ")
    for w in caught:  # a successful run keeps its warnings
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    result = to_jsonable(result or {})
    if getattr(args, "json", False):
        print(json.dumps(result, indent=2))
    elif result:
        print(format_human(result))
    return 0


def _refuse(command: str, exc: BaseException, prefix: str = "") -> int:
    """Print ``aeroctl COMMAND: error: ...`` (the first line of the exception) on stderr; return 2."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    msg = lines[0] if lines else type(exc).__name__
    print(f"aeroctl {command}: error: {prefix}{msg}", file=sys.stderr)
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
