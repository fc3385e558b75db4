"""The discrete prediction model shared by the NMPC and its estimators (CasADi).

The prediction model is the chosen aeroelastic model (typically a ROM) with
the flap spring released, the loop's servo in series at its hinge-moment
input (the matrices of :class:`aeroctl.freeplay.FreeplayPlant`, so the
servo enters exactly as in the simulated plant) and the freeplay restoring
moment of paper Eq. (2) held over each controller period::

    x_{k+1} = A_d x_k + b_d u_k - h_d M_fp(beta_k),

with ``[A_d, b_d, h_d]`` the zero-order-hold discretisation (matrix
exponential of the augmented matrix) of ``x' = A_free x + b_u u - b_h M_fp``.
``M_fp`` is :func:`aeroctl.freeplay.freeplay_moment` itself, in its smooth
variant (softplus of width ``eps``), evaluated on CasADi symbols; the
simulator uses the law's affine pieces (``FreeplayHinge.pieces``). Both are
tested against Eq. (2) written out independently, the smooth one to its
stated softplus error.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import scipy.linalg

from aeroctl._validate import check_positive
from aeroctl.freeplay import IB, FreeplayHinge, FreeplayPlant
from aeroctl.freeplay.hinge import ABOVE
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel

__all__ = ["PredictionModel", "DEFAULT_SMOOTHING"]

#: Default softplus width of the smooth hinge law as a fraction of the gap width [-].
DEFAULT_SMOOTHING = 0.02
#: Softplus width used for a zero gap (the smooth law is then exactly the linear spring) [rad].
_EPS_ZERO_GAP = 1e-4 * math.radians(1.0)


class PredictionModel:
    """Discrete freeplay model at one airspeed and controller period, for prediction and estimation.

    Parameters
    ----------
    model : AeroelasticModel
        Aerodynamic model used for prediction (any kind; a small ROM keeps
        the optimal-control problem small). Its flap spring is released.
    U : float
        Airspeed [m/s].
    hinge : FreeplayHinge
        The freeplay law [rad].
    loop : DigitalLoop
        Gives the period ``Ts`` [s] (> 0) and the servo appended to the state.
    smoothing : float
        Softplus width ``eps`` of the smooth hinge law as a fraction of the
        gap width [-] (for a zero gap a fixed tiny width; the law is then
        exactly linear).

    Attributes
    ----------
    n : int
        Number of states (model states then servo states).
    state_names : list of str
        The plant's state names (:attr:`aeroctl.freeplay.FreeplayPlant.state_names`).
    Ad, bd, hd : ndarray
        Discrete state matrix, command column and freeplay-moment column.
    eps : float
        Softplus width [rad].
    """

    def __init__(self, model: AeroelasticModel, U: float, hinge: FreeplayHinge, loop: DigitalLoop,
                 smoothing: float = DEFAULT_SMOOTHING):
        if not isinstance(model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
        if not isinstance(hinge, FreeplayHinge):
            raise TypeError(f"hinge must be a FreeplayHinge, got {type(hinge).__name__}")
        if not isinstance(loop, DigitalLoop):
            raise TypeError(f"loop must be a DigitalLoop, got {type(loop).__name__}")
        if loop.is_continuous:
            raise ValueError("the NMPC runs in a sampled loop: give a DigitalLoop with Ts > 0")
        smoothing = check_positive("smoothing", smoothing)
        self.U, self.hinge, self.loop = check_positive("U", U), hinge, loop
        plant = FreeplayPlant(model, self.U, hinge, actuator=loop.actuator())
        self.model, self.K_beta = plant.model, plant.K_beta
        self.n, self.state_names = plant.n, plant.state_names
        n, dt = plant.n, loop.Ts
        cols = np.column_stack([plant.b_u, plant.b_h])
        E = scipy.linalg.expm(np.block([[plant.A_free, cols], [np.zeros((2, n + 2))]]) * dt)
        self.Ad, self.bd, self.hd = E[:n, :n], E[:n, n], E[:n, n + 1]
        self.b_gust = plant.b_w  # continuous gust column [1/s per m/s]; the estimators' disturbance direction
        # the engaged (linear) plant, for terminal weights and linear fallbacks
        A_eng = plant.state_matrix(ABOVE)
        E1 = scipy.linalg.expm(np.block([[A_eng, plant.b_u[:, None]], [np.zeros((1, n + 1))]]) * dt)
        self.Ad_engaged, self.bd_engaged = E1[:n, :n], E1[:n, n:]
        self.eps = smoothing * hinge.width if hinge.width > 0 else _EPS_ZERO_GAP
        x, u = ca.SX.sym("x", n), ca.SX.sym("u")
        x_next = self.symbolic_step(x, u)
        #: ``F(x, u) -> x_next``.
        self.F = ca.Function("F", [x, u], [x_next], ["x", "u"], ["x_next"])
        #: ``F_jac(x, u) -> (x_next, dF/dx)``.
        self.F_jac = ca.Function("F_jac", [x, u], [x_next, ca.jacobian(x_next, x)], ["x", "u"], ["x_next", "A"])

    def symbolic_step(self, x, u):
        """``x_{k+1}`` with the smooth hinge law, for CasADi expressions.

        Parameters
        ----------
        x : casadi.SX, MX or DM (n,)
            State ``x_k`` [SI].
        u : casadi expression or float
            Command held over the period [N m/m].
        """
        m_fp = self.hinge.moment(x[IB], self.K_beta, smoothing=self.eps)
        return ca.mtimes(ca.DM(self.Ad), x) + ca.DM(self.bd) * u - ca.DM(self.hd) * m_fp

    def step(self, x, u: float) -> np.ndarray:
        """Numerical ``x_{k+1}`` [SI].

        Parameters
        ----------
        x : array_like (n,)
            State ``x_k`` [SI].
        u : float
            Command held over the period [N m/m].
        """
        return np.asarray(self.F(x, u)).ravel()

    def index(self, name: str) -> int:
        """Position of a state in the state vector.

        Parameters
        ----------
        name : str
            One of :attr:`state_names`.
        """
        if name not in self.state_names:
            raise ValueError(f"the prediction model has no state {name!r}; states: {', '.join(self.state_names)}")
        return self.state_names.index(name)

    def output_matrix(self, signals) -> np.ndarray:
        """Rows of the identity selecting some states [-].

        Parameters
        ----------
        signals : sequence of str
            State names (e.g. the loop's sensors).
        """
        C = np.zeros((len(signals), self.n))
        for i, s in enumerate(signals):
            C[i, self.index(s)] = 1.0
        return C
