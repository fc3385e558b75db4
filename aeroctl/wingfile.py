"""Wing files: a typical section as flat TOML, one ``key = value`` per field, SI.

Format (written by :meth:`aeroctl.section.TypicalSection.to_file`, read by
:meth:`~aeroctl.section.TypicalSection.from_file`)::

    # any comment lines
    b = 0.127  # semichord [m]
    a = -0.5  # elastic axis from mid-chord [semichords]
    ...
    rho = 1.225  # air density [kg/m^3]
    flap_locked = false  # true: 2-DOF pitch-plunge section [-]

Every key of :data:`SCHEMA` is required, except the flap keys
(``c, x_beta, r_beta, K_beta, zeta_beta``) of a wing with
``flap_locked = true``. Unknown keys, missing keys and values of the wrong
type are refused with a ``ValueError`` naming the key and what is allowed.
Floats are written with ``repr`` so a file reads back bit for bit.
"""

from __future__ import annotations

import os
import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["SCHEMA", "read", "write", "builtin_paths"]

#: key -> (unit, meaning); ``flap_locked`` is a boolean, every other value a real number.
SCHEMA = {
    "b": ("m", "semichord"),
    "a": ("semichords", "elastic axis from mid-chord, aft positive"),
    "c": ("semichords", "flap hinge from mid-chord, aft positive"),
    "m": ("kg/m", "reference mass of wing + flap per span"),
    "m_h": ("kg/m", "plunging mass per span (with supports moving in plunge only)"),
    "x_alpha": ("-", "static unbalance S_alpha/(m b) about the elastic axis"),
    "x_beta": ("-", "flap static unbalance S_beta/(m b) about the hinge"),
    "r_alpha": ("-", "radius of gyration sqrt(I_alpha/(m b^2)) about the elastic axis"),
    "r_beta": ("-", "flap radius of gyration sqrt(I_beta/(m b^2)) about the hinge"),
    "K_h": ("N/m per m", "plunge stiffness"),
    "K_alpha": ("N m/rad per m", "pitch stiffness"),
    "K_beta": ("N m/rad per m", "flap hinge stiffness"),
    "zeta_h": ("-", "damping ratio of the plunge-dominated mode"),
    "zeta_alpha": ("-", "damping ratio of the torsion-dominated mode"),
    "zeta_beta": ("-", "damping ratio of the flap-dominated mode"),
    "rho": ("kg/m^3", "air density"),
    "flap_locked": ("-", "true: flap fixed to the wing, 2-DOF pitch-plunge section"),
}

_DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def builtin_paths() -> dict[str, str]:
    """Paths of the shipped wing files, ``{name: path}`` (see :func:`aeroctl.section.builtin_wings`)."""
    return {name: os.path.join(_DATA, f"{name}.toml") for name in ("paper_wing", "classical_2dof")}


def read(path, fields, optional=()) -> dict:
    """Read and check a wing file; returns ``{key: value}`` for the section constructor.

    Parameters
    ----------
    path : str or path-like
        The TOML file.
    fields : sequence of str
        The keys the caller accepts (must equal the :data:`SCHEMA` keys).
    optional : sequence of str
        Keys that may be missing when ``flap_locked = true``.
    """
    if sorted(fields) != sorted(SCHEMA):
        raise RuntimeError("internal error: wing-file schema and section fields differ")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not a valid TOML file ({err})") from None
    unknown = sorted(set(data) - set(SCHEMA))
    if unknown:
        raise ValueError(f"{path}: unknown key {unknown[0]!r}; allowed keys: {', '.join(SCHEMA)}")
    for key, value in data.items():
        if key == "flap_locked":
            if not isinstance(value, bool):
                raise ValueError(f"{path}: key 'flap_locked' must be true or false, got {value!r}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{path}: key {key!r} must be a number [{SCHEMA[key][0]}], got {value!r}")
    may_miss = set(optional) if data.get("flap_locked", False) else set()
    missing = [k for k in SCHEMA if k not in data and k not in may_miss]
    if missing:
        raise ValueError(f"{path}: missing key {missing[0]!r} ({SCHEMA[missing[0]][1]} "
                         f"[{SCHEMA[missing[0]][0]}]); required: {', '.join(missing)}")
    return {k: (v if isinstance(v, bool) else float(v)) for k, v in data.items()}


def write(path, values: dict, comment: str = "", unused=()) -> str:
    """Write ``values`` as a wing file; returns ``path``.

    Parameters
    ----------
    path : str or path-like
        Output file.
    values : dict
        ``{key: value}`` for keys of :data:`SCHEMA` (missing keys are not written).
    comment : str
        Extra lines written as ``#`` comments at the top.
    unused : sequence of str
        Keys marked "(not used: flap locked)" in their comment.
    """
    extra = sorted(set(values) - set(SCHEMA))
    if extra:
        raise ValueError(f"unknown wing-file key {extra[0]!r}; allowed keys: {', '.join(SCHEMA)}")
    lines = ["# aeroctl wing file: typical section per unit span, SI units (units in brackets)."]
    lines += [f"# {line}".rstrip() for line in comment.splitlines()]
    for key, (unit, meaning) in SCHEMA.items():
        if key not in values:
            continue
        v = values[key]
        text = ("true" if v else "false") if key == "flap_locked" else repr(float(v))
        note = " (not used: flap locked)" if key in unused else ""
        lines.append(f"{key} = {text}  # {meaning} [{unit}]{note}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return str(path)
