"""H-infinity flap controller from h, alpha, beta with gust disturbance and sensor noise.

Generalized plant (all signals scaled to "one unit is the design size")::

    w = (gust / g_ref, n_h, n_alpha, n_beta)        exogenous
    z = (h / h_ref, alpha / alpha_ref, beta / beta_ref, u / u_max)
    y = (h, alpha, beta) + diag(sigma_h, sigma_alpha, sigma_beta) n

The gust enters the downwash like a plunge velocity (the model's ``gust``
input). The controller is computed with slycot's ``sb10ad`` (the routine
behind ``control.hinfsyn``): first the optimal gamma by bisection, then
suboptimal controllers at ``gamma = factor * gamma_opt`` for increasing
factors until the closed-loop norm from a dense frequency sweep and from
``control.system_norm`` agree with each other and do not exceed that
gamma. Near the optimum the gamma the solver reports can be far below the
true closed-loop norm, which is why both numbers are reported.
"""

from __future__ import annotations

import math

import control
import numpy as np
from slycot import sb10ad

from aeroctl._validate import check_positive
from aeroctl.controllers._base import MEASURED, FlapController, balanced
from aeroctl.model import AeroelasticModel
from aeroctl.reduction import hinf_norm

__all__ = ["HINF_DEFAULTS", "BACKOFF_FACTORS", "generalized_plant", "hinf_controller", "design_hinf"]

_DEG = math.pi / 180
#: Default scalings: gust [m/s], outputs [m, rad], hinge moment [N m/m], sensor noise [m, rad].
HINF_DEFAULTS = {"gust": 1.0, "h_ref": 0.01, "alpha_ref": 1 * _DEG, "beta_ref": 2 * _DEG, "u_max": 0.1,
                 "noise_h": 1e-4, "noise_alpha": 0.05 * _DEG, "noise_beta": 0.05 * _DEG}
#: Multiples of the optimal gamma tried in turn.
BACKOFF_FACTORS = (1.01, 1.02, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0, 5.0)
W_NAMES = ["gust_n", "n_h", "n_alpha", "n_beta"]
Z_NAMES = ["z_h", "z_alpha", "z_beta", "z_u"]


def _weights(given):
    w = dict(HINF_DEFAULTS)
    for key, value in (given or {}).items():
        if key not in w:
            raise ValueError(f"unknown H-infinity weight {key!r}; known: {', '.join(w)}")
        w[key] = check_positive(f"weights[{key!r}]", value)
    return w


def generalized_plant(model: AeroelasticModel, U: float, weights: dict | None = None) -> control.StateSpace:
    """Generalized plant ``P`` at ``U`` [m/s] for ``control.hinfsyn`` (last 3 outputs y, last input u).

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    U : float
        Design airspeed [m/s].
    weights : dict, optional
        Overrides of :data:`HINF_DEFAULTS`.

    Returns
    -------
    control.StateSpace
        Inputs ``gust_n, n_h, n_alpha, n_beta, hinge_moment``; outputs
        ``z_h, z_alpha, z_beta, z_u, h, alpha, beta``. States are the
        model's, diagonally rescaled (:func:`~aeroctl.controllers._base.balanced`).
    """
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    w = _weights(weights)
    A, B = model.state_matrices(check_positive("U", U))
    A_b, B_b, t = balanced(A, B)
    n = A.shape[0]
    C3 = np.zeros((3, n))
    C3[:, :3] = np.eye(3)
    C3 = C3 * t[None, :]
    Bw = np.hstack([B_b[:, 1:2] * w["gust"], np.zeros((n, 3))])
    Bu = B_b[:, :1]
    Cz = np.vstack([C3 / np.array([[w["h_ref"]], [w["alpha_ref"]], [w["beta_ref"]]]), np.zeros((1, n))])
    Dzu = np.array([[0.0], [0.0], [0.0], [1 / w["u_max"]]])
    Dyw = np.hstack([np.zeros((3, 1)), np.diag([w["noise_h"], w["noise_alpha"], w["noise_beta"]])])
    Bp = np.hstack([Bw, Bu])
    Cp = np.vstack([Cz, C3])
    Dp = np.block([[np.zeros((4, 4)), Dzu], [Dyw, np.zeros((3, 1))]])
    return control.ss(A_b, Bp, Cp, Dp, inputs=W_NAMES + ["hinge_moment"], outputs=Z_NAMES + list(MEASURED),
                      name="generalized_plant")


def hinf_controller(P: control.StateSpace, gamma: float | None = None, nmeas: int = 3, ncon: int = 1):
    """H-infinity controller of ``P`` (``u = K y``, positive feedback as in ``control.hinfsyn``).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, measurements and controls last.
    gamma : float, optional
        Suboptimal level; None: the optimal gamma by slycot's bisection
        (what ``control.hinfsyn`` does).
    nmeas, ncon : int
        Number of measurements and controls.

    Returns
    -------
    (control.StateSpace, float)
        Controller and the gamma the solver reports.
    """
    n, m, p = P.nstates, P.ninputs, P.noutputs
    job, g0 = (3, 1e6) if gamma is None else (4, check_positive("gamma", gamma))
    try:
        out = sb10ad(n, m, p, ncon, nmeas, g0, P.A, P.B, P.C, P.D, job=job)
    except Exception as exc:
        raise ValueError(f"H-infinity synthesis failed at gamma={g0:g}: {exc}".splitlines()[0]) from None
    gam, Ak, Bk, Ck, Dk = out[:5]
    return control.ss(Ak, Bk, Ck, Dk), float(gam)


def _closed_loop_norm(P, K, nmeas=3, ncon=1):
    CL = P.lft(K, nu=ncon, ny=nmeas)
    stable = bool(np.max(np.linalg.eigvals(CL.A).real) < 0)
    return CL, stable, hinf_norm(CL)


def design_hinf(model: AeroelasticModel, U: float, weights: dict | None = None,
                factors=BACKOFF_FACTORS, rtol: float = 1e-3) -> FlapController:
    """H-infinity flap controller at ``U`` [m/s] with gamma backed off until the norms agree.

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    U : float
        Design airspeed [m/s].
    weights : dict, optional
        Overrides of :data:`HINF_DEFAULTS`.
    factors : sequence of float
        Multiples of the optimal gamma tried in order (each > 1).
    rtol : float
        Relative tolerance of the agreement test [-].

    Returns
    -------
    FlapController
        ``kind="hinf"``; ``info`` holds ``gamma_opt`` (slycot's estimate of
        the optimum), ``gamma_reported`` (the level the accepted controller
        was computed for), ``gamma_achieved`` (dense-sweep closed-loop
        norm), ``gamma_system_norm`` (``control.system_norm``) and ``backoff``.

    Raises
    ------
    ValueError
        If no factor gives a stabilizing controller whose norms agree.
    """
    U = check_positive("U", U)
    P = generalized_plant(model, U, weights)
    _, gamma_opt = hinf_controller(P)
    tried = []
    for f in factors:
        if f <= 1:
            raise ValueError(f"back-off factors must be > 1, got {f}")
        try:
            K, gam = hinf_controller(P, f * gamma_opt)
        except ValueError as exc:
            tried.append((f, str(exc)))
            continue
        _, stable, norm = _closed_loop_norm(P, K)
        tried.append((f, norm.sweep))
        ok = stable and norm.sweep <= gam * (1 + rtol) and abs(norm.system_norm - norm.sweep) <= rtol * norm.sweep
        if ok:
            sys = control.ss(K.A, K.B, K.C, K.D, inputs=list(MEASURED), outputs=["hinge_moment"], name="hinf")
            info = {"weights": _weights(weights), "gamma_opt": gamma_opt, "gamma_reported": gam,
                    "gamma_achieved": norm.sweep, "gamma_system_norm": norm.system_norm, "backoff": f,
                    "omega_peak_rad_s": norm.omega_peak_rad_s}
            return FlapController(sys=sys, kind="hinf", design_speed_m_s=U, model=model, info=info)
    raise ValueError(f"no H-infinity controller with verified norm at U={U}: tried {tried}")
