"""The flap-controller container: a linear control law with its model, design speed and loop.

A controller is a ``control.StateSpace`` ``hinge_moment = K y`` whose inputs
are named plant signals (the structural outputs ``h, alpha, beta`` and
rates, and for state feedback the aerodynamic states; an input named
``hinge_moment_applied`` is fed the limited command the loop applies, so an
estimator does not wind up) and whose single output is ``hinge_moment``
[N m/m]; the sign is inside ``K``. It remembers the model and the design
speed it was made for, and the digital loop
(:class:`aeroctl.loop.DigitalLoop`) it is meant to run in, and is saved with
all of them (:meth:`FlapController.save`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import zipfile
from dataclasses import dataclass, field

import control
import numpy as np

from aeroctl.loop import DigitalLoop
from aeroctl.model import STRUCTURAL_STATES, AeroelasticModel
from aeroctl.section import TypicalSection

__all__ = ["FlapController", "CONTROLLER_KINDS", "MEASURED", "APPLIED"]

#: Design methods a :class:`FlapController` can come from.
CONTROLLER_KINDS = ("lqr", "lqg", "hinf", "custom")
#: What the rig measures (the aerodynamic states are not measurable).
MEASURED = ("h", "alpha", "beta")
#: Controller input fed the applied (limited, held) command [N m/m].
APPLIED = "hinge_moment_applied"


@dataclass(frozen=True)
class FlapController:
    """A linear flap controller ``hinge_moment = K(s) y``.

    Attributes
    ----------
    sys : control.StateSpace
        Controller; inputs are plant signal names, output ``hinge_moment``
        [N m/m]. Continuous-time, or discrete with ``dt`` equal to the
        loop's sample time.
    kind : {"lqr", "lqg", "hinf", "custom"}
        Design method.
    design_speed_m_s : float
        Airspeed the gains were computed at [m/s].
    model : AeroelasticModel
        Design model; state feedback refers to its states.
    info : dict
        Design data (weights, gammas, observer speed ...), JSON-able.
    loop : DigitalLoop or None
        The loop the controller was designed for (None: not stated; a
        continuous controller is then sampled by the simulation's loop).
    """

    sys: control.StateSpace
    kind: str
    design_speed_m_s: float
    model: AeroelasticModel
    info: dict = field(default_factory=dict)
    loop: DigitalLoop | None = None

    def __post_init__(self):
        if not isinstance(self.sys, control.StateSpace):
            raise TypeError(f"sys must be a control.StateSpace, got {type(self.sys).__name__}")
        if self.sys.output_labels != ["hinge_moment"]:
            raise ValueError(f"controller output must be ['hinge_moment'], got {self.sys.output_labels}")
        if self.kind not in CONTROLLER_KINDS:
            raise ValueError(f"kind must be one of {CONTROLLER_KINDS}, got {self.kind!r}")
        if not isinstance(self.model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(self.model).__name__}")
        if "hinge_moment" not in self.model.input_names:
            raise ValueError("the model's flap is locked (2-DOF): it has no hinge-moment input to control")
        if self.loop is not None and not isinstance(self.loop, DigitalLoop):
            raise TypeError(f"loop must be a DigitalLoop or None, got {type(self.loop).__name__}")
        if self.sys.isdtime(strict=True):
            if self.loop is None or not math.isclose(self.sys.dt, self.loop.Ts):
                raise ValueError(f"a discrete controller (dt={self.sys.dt}) needs the loop it was designed for, "
                                 f"with Ts equal to its dt")

    @property
    def inputs(self) -> list:
        """Names of the signals the controller reads."""
        return list(self.sys.input_labels)

    @property
    def is_discrete(self) -> bool:
        """True for a discrete-time controller."""
        return bool(self.sys.isdtime(strict=True))

    @property
    def full_state(self) -> bool:
        """True when the controller reads plant states beyond h, alpha, beta and rates."""
        return any(name not in STRUCTURAL_STATES and name != APPLIED for name in self.inputs)

    def with_(self, **changes) -> "FlapController":
        """A copy with some attributes changed (validated again).

        Parameters
        ----------
        **changes
            Attribute names and new values; unknown names raise ``TypeError``.
        """
        return dataclasses.replace(self, **changes)

    def save(self, path) -> str:
        """Write the controller to ``path`` (``.npz``: matrices, signal names, model, loop, info).

        Parameters
        ----------
        path : str or path-like
            File name; ``.npz`` is appended when missing.

        Returns
        -------
        str
            The file written (``.npz`` appended by NumPy when missing).
        """
        meta = {"kind": self.kind, "design_speed_m_s": self.design_speed_m_s, "info": self.info,
                "inputs": self.inputs, "model": _model_to_dict(self.model),
                "dt": None if not self.is_discrete else float(self.sys.dt),
                "loop": None if self.loop is None else self.loop.as_dict()}
        s = self.sys
        path = str(path)
        path = path if path.endswith(".npz") else path + ".npz"
        np.savez(path, A=s.A, B=s.B, C=s.C, D=s.D, meta=np.array(json.dumps(meta)))
        return path

    @classmethod
    def load(cls, path) -> "FlapController":
        """Read a controller written by :meth:`save`; ValueError if the file is not one.

        Parameters
        ----------
        path : str or path-like
            The ``.npz`` file.
        """
        try:
            with np.load(path, allow_pickle=False) as f:
                A, B, C, D, meta = f["A"], f["B"], f["C"], f["D"], json.loads(str(f["meta"]))
            if not all(np.isfinite(np.asarray(X, dtype=float)).all() for X in (A, B, C, D)):
                raise ValueError("its matrices hold NaN or infinite entries")
            dt = meta.get("dt")
            sys = control.ss(A, B, C, D, *(() if dt is None else (dt,)), inputs=meta["inputs"],
                             outputs=["hinge_moment"], name=meta["kind"])
            loop = None if meta.get("loop") is None else DigitalLoop.from_dict(meta["loop"])
            return cls(sys=sys, kind=meta["kind"], design_speed_m_s=float(meta["design_speed_m_s"]),
                       model=_model_from_dict(meta["model"]), info=meta["info"], loop=loop)
        except (zipfile.BadZipFile, EOFError) as exc:
            raise ValueError(f"{path}: not a controller file (not an .npz archive: {exc})") from None
        except (KeyError, OSError, ValueError, TypeError) as exc:
            if "pickled" in str(exc):  # NumPy's reading of a file that is no .npz archive at all
                exc = "not an .npz archive written by FlapController.save"
            raise ValueError(f"{path}: not a controller file ({exc})") from None


def _model_to_dict(model: AeroelasticModel) -> dict:
    d = {f.name: getattr(model, f.name) for f in dataclasses.fields(model) if f.name != "section"}
    d["section"] = dataclasses.asdict(model.section)
    return d


def _model_from_dict(d: dict) -> AeroelasticModel:
    d = dict(d)
    return AeroelasticModel(section=TypicalSection(**d.pop("section")), **d)
