"""The flap controller container shared by the LQR, LQG and H-infinity designs.

A controller is a continuous-time ``control.StateSpace`` whose inputs are
named plant signals (the six structural outputs and, for state feedback,
the aerodynamic states) and whose single output is ``hinge_moment``
[N m/m]: ``u = K(s) y`` (the sign is inside ``K``). It remembers the model
and the design speed it was made for, and is saved as a ``.npz`` file.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

import control
import numpy as np

from aeroctl.model import AeroelasticModel
from aeroctl.section import TypicalSection

__all__ = ["FlapController", "CONTROLLER_KINDS", "MEASURED"]

CONTROLLER_KINDS = ("lqr", "lqg", "hinf")
MEASURED = ("h", "alpha", "beta")  # what the rig measures (the aero states are not measurable)


@dataclass(frozen=True)
class FlapController:
    """A linear flap controller ``hinge_moment = K(s) y``.

    Attributes
    ----------
    sys : control.StateSpace
        Continuous-time controller; inputs are plant signal names, output
        ``hinge_moment`` [N m/m].
    kind : {"lqr", "lqg", "hinf"}
        Design method.
    design_speed_m_s : float
        Airspeed the gains were computed at [m/s].
    model : AeroelasticModel
        Design model; state feedback refers to its states.
    info : dict
        Design data (weights, gammas, observer speed ...), JSON-able.
    """

    sys: control.StateSpace
    kind: str
    design_speed_m_s: float
    model: AeroelasticModel
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.sys, control.StateSpace) or not self.sys.isctime():
            raise TypeError("sys must be a continuous-time control.StateSpace")
        if self.sys.output_labels != ["hinge_moment"]:
            raise ValueError(f"controller output must be ['hinge_moment'], got {self.sys.output_labels}")
        if self.kind not in CONTROLLER_KINDS:
            raise ValueError(f"kind must be one of {CONTROLLER_KINDS}, got {self.kind!r}")

    @property
    def inputs(self) -> list:
        """Names of the plant signals the controller reads."""
        return list(self.sys.input_labels)

    @property
    def full_state(self) -> bool:
        """True when the controller reads plant states beyond h, alpha, beta and rates."""
        return any(name not in ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot") for name in self.inputs)

    def save(self, path) -> None:
        """Write the controller to ``path`` (``.npz``: matrices, signal names, model, info)."""
        meta = {"kind": self.kind, "design_speed_m_s": self.design_speed_m_s, "info": self.info,
                "inputs": self.inputs, "model": _model_to_dict(self.model)}
        s = self.sys
        np.savez(path, A=s.A, B=s.B, C=s.C, D=s.D, meta=np.array(json.dumps(meta)))

    @classmethod
    def load(cls, path) -> "FlapController":
        """Read a controller written by :meth:`save`; ValueError if the file is not one."""
        try:
            with np.load(path, allow_pickle=False) as f:
                A, B, C, D, meta = f["A"], f["B"], f["C"], f["D"], json.loads(str(f["meta"]))
        except (KeyError, OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a controller file ({exc})") from None
        sys = control.ss(A, B, C, D, inputs=meta["inputs"], outputs=["hinge_moment"], name=meta["kind"])
        return cls(sys=sys, kind=meta["kind"], design_speed_m_s=float(meta["design_speed_m_s"]),
                   model=_model_from_dict(meta["model"]), info=meta["info"])


def _model_to_dict(model: AeroelasticModel) -> dict:
    d = {f.name: getattr(model, f.name) for f in dataclasses.fields(model) if f.name != "section"}
    d["section"] = dataclasses.asdict(model.section)
    return d


def _model_from_dict(d: dict) -> AeroelasticModel:
    d = dict(d)
    return AeroelasticModel(section=TypicalSection(**d.pop("section")), **d)


def balanced(A: np.ndarray, B: np.ndarray):
    """Diagonal power-of-2 rescaling ``x = t * x_b`` that tames the Peters states' scaling.

    Returns ``(A_b, B_b, t)`` with ``A_b = T^-1 A T``, ``B_b = T^-1 B``.
    """
    import scipy.linalg
    A_b, T = scipy.linalg.matrix_balance(A, permute=False)
    t = np.diag(T).copy()
    return A_b, B / t[:, None], t
