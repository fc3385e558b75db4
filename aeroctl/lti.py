"""Export of the aeroelastic models as ``control.StateSpace`` with named signals.

Conventions (also in ``designs/model.md``): ``h`` [m] positive down,
``alpha`` [rad] nose up, ``beta`` [rad] flap trailing edge down (relative to
the wing), rates in [m/s] and [rad/s]. Inputs: ``hinge_moment`` [N m per m
span] acting on the flap (positive drives beta positive), optional ``gust``
[m/s], a uniform upward vertical gust.
"""

from __future__ import annotations

import control
import numpy as np

from aeroctl._validate import check_positive
from aeroctl.model import AeroelasticModel

__all__ = ["to_statespace", "OUTPUTS"]

OUTPUTS = ("h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot")


def to_statespace(model: AeroelasticModel, U: float, gust: bool = False,
                  name: str | None = None) -> control.StateSpace:
    """The model at airspeed ``U`` [m/s] as a ``control.StateSpace`` (Eqs. 6, 15, 20).

    Parameters
    ----------
    model : AeroelasticModel
        Full Peters, eigenmode ROM or ROM + static correction.
    U : float
        Airspeed [m/s], > 0.
    gust : bool
        Add the second input ``gust`` [m/s] (uniform upward gust).
    name : str, optional
        System name (default ``"<kind>_U<U>"`` with ``.`` written ``p``, e.g. ``rom_U23p5``).

    Returns
    -------
    control.StateSpace
        Inputs ``hinge_moment`` [, ``gust``]; outputs ``h, alpha, beta`` and
        their rates (the first six states); states named after the model.
    """
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    U = check_positive("U", U)
    A, B = model.state_matrices(U)
    n_in = 2 if gust else 1
    C = np.zeros((6, A.shape[0]))
    C[:, :6] = np.eye(6)
    D = np.zeros((6, n_in))
    return control.ss(A, B[:, :n_in], C, D, states=model.state_names,
                      inputs=model.input_names[:n_in], outputs=list(OUTPUTS),
                      name=name or f"{model.kind.replace('-', '_')}_U{U:g}".replace(".", "p"))
