"""The ``aeroctl`` command line: a thin layer over the public API.

Every subcommand lives in a small module that registers itself here
(``register(subparsers)``); its handler returns a JSON-able dict, printed
with ``--json`` or as ``key: value`` lines. Bad input exits with status 2 and
one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from aeroctl.cli import _linear

_MODULES = [_linear]
for _name in ("_freeplay", "_control", "_nmpc"):
    try:  # subcommand families added by later modules
        _MODULES.append(__import__(f"aeroctl.cli.{_name}", fromlist=["register"]))
    except ImportError:
        pass


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (used by :func:`main` and the docs)."""
    parser = _Parser(prog="aeroctl", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in _MODULES:
        module.register(sub)
    return parser


def _to_jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _to_jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def main(argv=None) -> int:
    """Entry point of the ``aeroctl`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = args.func(args)
    except (ValueError, TypeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"aeroctl {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"aeroctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    result = _to_jsonable(result or {})
    if getattr(args, "json", False):
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
