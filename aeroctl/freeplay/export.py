"""Export of the freeplay plant to python-control."""

from __future__ import annotations

import control
import numpy as np

from aeroctl.lti import OUTPUTS

__all__ = ["to_nlsys", "gust_feedthrough"]


def to_nlsys(plant, gust: bool = False, name: str | None = None) -> control.NonlinearIOSystem:
    """The plant as a ``control.nlsys`` with the named signals of :func:`aeroctl.lti.to_statespace`.

    Parameters
    ----------
    plant : FreeplayPlant
        The plant (its :meth:`~FreeplayPlant.rhs` is the vector field).
    gust : bool
        Add the second input ``gust`` [m/s].
    name : str, optional
        System name (default from the model kind and ``U``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``hinge_moment`` [N m/m] (the command) and optionally
        ``gust``; outputs ``h, alpha, beta`` and rates (with the gust
        feedthrough of :func:`gust_feedthrough`, as the linear export); states
        :attr:`FreeplayPlant.state_names`.

    Notes
    -----
    python-control integrates this with ``solve_ivp`` and no event
    location: the kink of ``M_fp`` at the gap edges is stepped over, so
    its accuracy near switches is that of the adaptive step control
    (first-order error at each crossing, reduced by tight ``rtol`` /
    ``atol`` or a small ``max_step``). Use :meth:`FreeplayPlant.simulate` or
    :meth:`FreeplayPlant.step` when the switching instants matter.
    """
    n_in = 2 if gust else 1

    def updfcn(t, x, u, params):
        return plant.rhs(x, u[0], u[1] if n_in == 2 else 0.0)

    feed = gust_feedthrough(plant, OUTPUTS) if gust else np.zeros(len(OUTPUTS))

    def outfcn(t, x, u, params):
        return np.asarray(x)[:6] + (feed * u[1] if n_in == 2 else 0.0)

    return control.nlsys(updfcn, outfcn, states=plant.state_names,
                         inputs=plant.model.input_names[:n_in], outputs=list(OUTPUTS),
                         name=name or f"freeplay_{plant.model.kind.replace('-', '_')}_U{plant.U:g}".replace(".", "p"))


def gust_feedthrough(plant, signals) -> np.ndarray:
    """Gust feedthrough of each named reading [signal unit per m/s]: the rates of the ROM + static
    correction are its velocity states plus ``s w_g`` (:meth:`aeroctl.model.AeroelasticModel.output_matrices`);
    zero for every other model and for displacements.

    Parameters
    ----------
    plant : FreeplayPlant
        The plant.
    signals : sequence of str
        Output names (:data:`aeroctl.lti.OUTPUTS`).
    """
    model = plant.model
    if "gust" not in model.input_names:
        return np.zeros(len(signals))
    _, D = model.output_matrices(plant.U, aero_outputs=True)
    feed = dict(zip(model.output_names(True), D[:, model.input_names.index("gust")]))
    return np.array([feed.get(s, 0.0) for s in signals])
