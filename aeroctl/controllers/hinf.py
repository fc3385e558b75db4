"""H-infinity flap controller from h, alpha, beta with gust disturbance and sensor noise.

Generalized plant (all signals scaled to "one unit is the design size")::

    w = (gust / g_ref, d_u / d_ref, n_h, n_alpha, n_beta)           exogenous
    z = (h / h_ref, alpha / alpha_ref, beta / beta_ref,
         h_dot / h_dot_ref, alpha_dot / alpha_dot_ref, beta_dot / beta_dot_ref,
         u / u_max)
    y = (h, alpha, beta) + diag(sigma_h, sigma_alpha, sigma_beta) n
    hinge moment on the plant = u + input_noise * d_u

The gust enters the downwash like a plunge velocity (the model's ``gust``
input). ``d_u`` is a disturbance that enters exactly like the control
(hinge-moment noise); together with the rate weights it makes the central
H-infinity controller behave like a loop-transfer-recovered LQG: it keeps
a stable controller with moderate bandwidth instead of one that carries a
model of the unstable plant at the design speed (the earlier design, with
only ``h, alpha, beta, u`` in ``z`` and no ``d_u``, was itself unstable
with a pole at +380 1/s and lost stability below 7.3 m/s).

Conditioning. The Peters state matrix has entries of order 2.5e7. The
plant is first diagonally rescaled (:func:`~aeroctl.norms.balance_states`)
and then put in block-diagonal modal form (``control.modal_form``, slycot
``mb03rd``, bounded transformation condition). On the merely balanced
realization ``sb10ad`` returned controllers whose true closed-loop norm was
above the gamma they were computed for, its gamma_opt estimate was 4 %
off, and ``ab13dd`` (``control.system_norm``) read 0.13 % below a direct
evaluation at the peak frequency; on the modal realization all three
problems disappear (norms agree to 1e-10).

The controller is computed with slycot's ``sb10ad`` (the routine behind
``control.hinfsyn``): first the optimal gamma by bisection on job-4 feasibility, then suboptimal
controllers at ``gamma = factor * gamma_opt`` for increasing factors until
the closed-loop norm from a dense frequency sweep and from
``control.system_norm`` agree with each other and do not exceed that
gamma, and (optionally) the fixed controller keeps the full-model closed
loop stable over a band of airspeeds (coarse pole sweep).
"""

from __future__ import annotations

import math

import control
import numpy as np
from slycot import sb10ad
from slycot.exceptions import SlycotError

from aeroctl._validate import check_positive, merge_options
from aeroctl.feedback import MEASURED, FlapController, spectral_abscissa_sweep
from aeroctl.flutter import flutter_speed
from aeroctl.model import AeroelasticModel
from aeroctl.norms import balance_states, hinf_norm

__all__ = ["HINF_DEFAULTS", "HINF_DESIGN_RATIO", "HINF_STABLE_BAND", "BACKOFF_FACTORS", "generalized_plant",
           "hinf_controller", "optimal_gamma", "design_hinf", "speed_band_abscissa", "backed_off_controllers",
           "check_factors", "resolve_stable_band"]

_DEG = math.pi / 180
#: Default scalings: gust [m/s], Bryson maxima of the structural states [m, rad, m/s, rad/s], hinge
#: moment [N m/m], hinge-moment input disturbance [N m/m], sensor noise [m, rad]. The state maxima are
#: those of the default LQR (``aeroctl.controllers.lqr.LQR_DEFAULTS``). The sensor-noise levels are a
#: design knob (4x the LQG's 0.1 mm / 0.05 deg): they set the observer bandwidth and so the hinge-moment
#: demand; 1x gives 0.13 N m/m after a 1 deg pitch, 6x loses low-speed stability. See designs/control.md.
HINF_DEFAULTS = {"gust": 1.0, "h_ref": 0.00457, "alpha_ref": 0.0168, "beta_ref": 0.00332,
                 "h_dot_ref": 1.99, "alpha_dot_ref": 0.875, "beta_dot_ref": 0.0859, "u_max": 0.1,
                 "input_noise": 0.1, "noise_h": 4e-4, "noise_alpha": 0.2 * _DEG, "noise_beta": 0.2 * _DEG}
#: Recommended design speed as a multiple of the open-loop flutter speed [-] (see designs/control.md).
HINF_DESIGN_RATIO = 1.3
#: Default airspeed band the accepted controller must stabilize: (U_min [m/s], multiple of U_f [-]).
HINF_STABLE_BAND = (1.0, 1.2)
#: Multiples of the optimal gamma tried in turn.
BACKOFF_FACTORS = (1.01, 1.02, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0, 5.0)
W_NAMES = ["gust_n", "hinge_noise_n", "n_h", "n_alpha", "n_beta"]
Z_NAMES = ["z_h", "z_alpha", "z_beta", "z_h_dot", "z_alpha_dot", "z_beta_dot", "z_u"]
_REFS = ("h_ref", "alpha_ref", "beta_ref", "h_dot_ref", "alpha_dot_ref", "beta_dot_ref")
#: Largest condition number accepted for the modal transformation (else the balanced realization is used).
_MODAL_COND_MAX = 1e8


def _weights(given):
    return merge_options("H-infinity weight", given, HINF_DEFAULTS)


def generalized_plant(model: AeroelasticModel, U: float, weights: dict | None = None,
                      modal: bool = True) -> control.StateSpace:
    """Generalized plant ``P`` at ``U`` [m/s] for ``control.hinfsyn`` (last 3 outputs y, last input u).

    Parameters
    ----------
    model : AeroelasticModel
        Design model.
    U : float
        Design airspeed [m/s].
    weights : dict, optional
        Overrides of :data:`HINF_DEFAULTS`.
    modal : bool
        Put the (balanced) plant in block-diagonal modal form
        (``control.modal_form``); False keeps the diagonally balanced
        realization. The transfer function is the same.

    Returns
    -------
    control.StateSpace
        Inputs ``gust_n, hinge_noise_n, n_h, n_alpha, n_beta, hinge_moment``;
        outputs ``z_h, z_alpha, z_beta, z_h_dot, z_alpha_dot, z_beta_dot,
        z_u, h, alpha, beta``.
    """
    if not isinstance(model, AeroelasticModel):
        raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
    w = _weights(weights)
    A, B = model.state_matrices(check_positive("U", U))
    A_b, B_b, _, t = balance_states(A, B)
    n = A.shape[0]
    S = np.zeros((6, n))
    S[:, :6] = np.eye(6)
    S = S * t[None, :]  # structural states (h, alpha, beta and rates) of the balanced state
    C3 = S[:3]
    Bu = B_b[:, :1]
    Bw = np.hstack([B_b[:, 1:2] * w["gust"], Bu * w["input_noise"], np.zeros((n, 3))])
    Cz = np.vstack([S / np.array([[w[k]] for k in _REFS]), np.zeros((1, n))])
    Dzu = np.vstack([np.zeros((6, 1)), [[1 / w["u_max"]]]])
    Dyw = np.hstack([np.zeros((3, 2)), np.diag([w["noise_h"], w["noise_alpha"], w["noise_beta"]])])
    Bp = np.hstack([Bw, Bu])
    Cp = np.vstack([Cz, C3])
    Dp = np.block([[np.zeros((7, 5)), Dzu], [Dyw, np.zeros((3, 1))]])
    P = control.ss(A_b, Bp, Cp, Dp)
    if modal:
        try:
            Pm, T = control.modal_form(P)
            if np.linalg.cond(T) < _MODAL_COND_MAX:
                P = Pm
        except (SlycotError, np.linalg.LinAlgError):  # keep the balanced realization
            pass
    return control.ss(P.A, P.B, P.C, P.D, inputs=W_NAMES + ["hinge_moment"], outputs=Z_NAMES + list(MEASURED),
                      name="generalized_plant")


def _sb10ad(P, gamma, nmeas, ncon):
    n, m, p = P.nstates, P.ninputs, P.noutputs
    return sb10ad(n, m, p, ncon, nmeas, gamma, P.A, P.B, P.C, P.D, job=4)


def _feasible(P, gamma, nmeas, ncon):
    try:
        _sb10ad(P, gamma, nmeas, ncon)
        return True
    except SlycotError:  # slycot raises for "no stabilizing controller at this gamma"
        return False


def optimal_gamma(P: control.StateSpace, nmeas: int = 3, ncon: int = 1, rtol: float = 1e-4,
                  gamma_max: float = 1e8) -> float:
    """Smallest gamma at which slycot ``sb10ad`` (job 4) finds a stabilizing controller, by bisection.

    The same search as ``sb10ad`` job 3, but in log gamma and with a
    bracket found by doubling from 1, so it takes a few dozen 5 ms solves
    instead of seconds. It is the solver's notion of feasibility: near this
    value the true closed-loop norm can exceed the gamma asked for (see
    :func:`design_hinf`).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, measurements and controls last.
    nmeas, ncon : int
        Number of measurements and controls.
    rtol : float
        Relative width of the final bracket [-].
    gamma_max : float
        Largest gamma tried [-].

    Returns
    -------
    float
        The smallest feasible gamma (upper end of the final bracket).

    Raises
    ------
    ValueError
        If no gamma up to ``gamma_max`` is feasible.
    """
    hi = 1.0
    if _feasible(P, hi, nmeas, ncon):
        lo = hi / 2
        while _feasible(P, lo, nmeas, ncon):
            hi, lo = lo, lo / 2
            if lo < 1e-12:
                return hi
    else:
        lo = hi
        while not _feasible(P, hi, nmeas, ncon):
            lo, hi = hi, hi * 2
            if hi > gamma_max:
                raise ValueError(f"H-infinity synthesis: no stabilizing controller for gamma <= {gamma_max:g}")
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if _feasible(P, mid, nmeas, ncon) else (mid, hi)
    return hi


def hinf_controller(P: control.StateSpace, gamma: float | None = None, nmeas: int = 3, ncon: int = 1):
    """H-infinity controller of ``P`` (``u = K y``, positive feedback as in ``control.hinfsyn``).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, measurements and controls last.
    gamma : float, optional
        Suboptimal level; None: the optimal gamma by bisection
        (:func:`optimal_gamma`).
    nmeas, ncon : int
        Number of measurements and controls.

    Returns
    -------
    (control.StateSpace, float)
        Controller and the gamma the solver reports.
    """
    g0 = optimal_gamma(P, nmeas, ncon) if gamma is None else check_positive("gamma", gamma)
    try:
        out = _sb10ad(P, g0, nmeas, ncon)
    except SlycotError as exc:
        msg = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ValueError(f"H-infinity synthesis failed at gamma={g0:g}: {msg}") from None
    gam, Ak, Bk, Ck, Dk = out[:5]
    return control.ss(Ak, Bk, Ck, Dk), float(gam)


def backed_off_controllers(P: control.StateSpace, factors, tried: list):
    """Suboptimal controllers of ``P`` at ``factor * gamma_opt``, for each of ``factors`` in turn.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (measurements ``h, alpha, beta`` and the hinge moment last).
    factors : sequence of float
        Multiples (> 1) of the optimal gamma (:func:`optimal_gamma`).
    tried : list
        Collects ``[factor, error message]`` of the factors the solver refused.

    Yields
    ------
    (float, control.StateSpace, float, float)
        The factor, the controller, the gamma the solver reports and the optimal gamma.
    """
    _, gamma_opt = hinf_controller(P)
    for f in factors:
        try:
            K, gam = hinf_controller(P, f * gamma_opt)
        except ValueError as exc:
            tried.append([f, str(exc)])
            continue
        yield f, K, gam, gamma_opt


def _closed_loop_norm(P, K, nmeas=3, ncon=1):
    CL = P.lft(K, nu=ncon, ny=nmeas)
    stable = bool(np.max(np.linalg.eigvals(CL.A).real) < 0)
    return CL, stable, hinf_norm(CL)


def speed_band_abscissa(model: AeroelasticModel, K: control.StateSpace, U_lo: float, U_hi: float,
                        dU: float = 0.1) -> tuple[float, float]:
    """Worst closed-loop spectral abscissa [1/s] of ``u = K (h, alpha, beta)`` on ``model`` over a speed grid.

    Parameters
    ----------
    model : AeroelasticModel
        Plant.
    K : control.StateSpace
        Controller from ``h, alpha, beta`` [m, rad] to the hinge moment [N m/m].
    U_lo, U_hi, dU : float
        Speed grid ``U_lo, U_lo + dU, ..., U_hi`` [m/s].

    Returns
    -------
    (float, float)
        The largest real part of the closed-loop poles over the grid and the
        speed where it occurs [m/s].
    """
    sys = control.ss(K.A, K.B, K.C, K.D, inputs=list(MEASURED), outputs=["hinge_moment"])
    ctrl = FlapController(sys=sys, kind="hinf", design_speed_m_s=float(U_lo), model=model)
    speeds = np.linspace(U_lo, U_hi, int(math.ceil((U_hi - U_lo) / dU)) + 1)
    a = spectral_abscissa_sweep(ctrl, speeds)
    return float(a.max()), float(speeds[int(np.argmax(a))])


def check_factors(factors) -> tuple:
    """The gamma back-off factors, each checked > 1 [-].

    Parameters
    ----------
    factors : sequence of float
        Factors over the optimal gamma.
    """
    factors = tuple(float(f) for f in factors)
    if not factors or not all(f > 1 for f in factors):
        raise ValueError(f"back-off factors must be a non-empty sequence of numbers > 1, got {factors}")
    return factors


def resolve_stable_band(model: AeroelasticModel, stable_band):
    """``(U_lo, U_hi)`` [m/s] of a requested stable band, or None.

    Parameters
    ----------
    model : AeroelasticModel
        The model (its flutter speed scales the default band).
    stable_band : (float, float), "default" or None
        Airspeeds [m/s]; "default" is ``HINF_STABLE_BAND`` times the flutter speed.
    """
    if stable_band is None:
        return None
    if isinstance(stable_band, str):
        if stable_band != "default":
            raise ValueError(f"stable_band must be (U_lo, U_hi), 'default' or None, got {stable_band!r}")
        return HINF_STABLE_BAND[0], HINF_STABLE_BAND[1] * flutter_speed(model).speed_m_s
    band = tuple(check_positive("stable_band", float(v)) for v in stable_band)
    if len(band) != 2 or band[1] <= band[0]:
        raise ValueError(f"stable_band must be (U_lo, U_hi) with U_hi > U_lo, got {stable_band}")
    return band


def design_hinf(model: AeroelasticModel, U: float, weights: dict | None = None,
                factors=BACKOFF_FACTORS, rtol: float = 1e-3, stable_band="default",
                band_step: float = 0.1) -> FlapController:
    """H-infinity flap controller at ``U`` [m/s] with gamma backed off until the norms agree.

    Parameters
    ----------
    model : AeroelasticModel
        Design model (also the plant of the speed-band check).
    U : float
        Design airspeed [m/s].
    weights : dict, optional
        Overrides of :data:`HINF_DEFAULTS`.
    factors : sequence of float
        Multiples of the optimal gamma tried in order (each > 1).
    rtol : float
        Relative tolerance of the agreement test [-].
    stable_band : (float, float), "default" or None
        Airspeeds ``(U_lo, U_hi)`` [m/s] over which a candidate must also keep
        the closed loop stable (poles on a ``band_step`` grid); "default":
        1 m/s to 1.2 U_f of ``model`` (:data:`HINF_STABLE_BAND`); None: no
        check. If no verified candidate passes, the first verified one is
        returned with ``info["meets_stable_band"] = False``.
    band_step : float
        Step of the speed-band check [m/s] (a screening grid; the claimed
        range is established afterwards with
        :func:`aeroctl.feedback.stable_ranges`).

    Returns
    -------
    FlapController
        ``kind="hinf"``; ``info`` holds ``gamma_opt`` (the solver's optimum,
        :func:`optimal_gamma`), ``gamma_reported`` (the level the accepted controller
        was computed for), ``gamma_achieved`` (dense-sweep closed-loop
        norm), ``gamma_system_norm`` (``control.system_norm``),
        ``backoff``, ``omega_peak_rad_s``, ``stable_band_m_s``,
        ``band_abscissa_1_s`` (worst pole real part on the band),
        ``meets_stable_band`` and ``tried`` (factor, achieved norm or error).

    Raises
    ------
    ValueError
        If no factor gives a stabilizing controller whose norms agree.
    """
    U = check_positive("U", U)
    check_factors(factors)
    band = resolve_stable_band(model, stable_band)
    band_step = check_positive("band_step", band_step)
    P = generalized_plant(model, U, weights)
    tried, first = [], None
    for f, K, gam, gamma_opt in backed_off_controllers(P, factors, tried):
        _, stable, norm = _closed_loop_norm(P, K)
        tried.append([f, norm.sweep])
        ok = stable and norm.sweep <= gam * (1 + rtol) and abs(norm.system_norm - norm.sweep) <= rtol * norm.sweep
        if not ok:
            continue
        info = {"weights": _weights(weights), "gamma_opt": gamma_opt, "gamma_reported": gam,
                "gamma_achieved": norm.sweep, "gamma_system_norm": norm.system_norm, "backoff": f,
                "omega_peak_rad_s": norm.omega_peak_rad_s, "stable_band_m_s": list(band) if band else None,
                "band_abscissa_1_s": None, "meets_stable_band": None}
        cand = (K, info)
        if band is None:
            first = cand
            break
        worst, at = speed_band_abscissa(model, K, band[0], band[1], band_step)
        info.update(band_abscissa_1_s=worst, band_worst_speed_m_s=at, meets_stable_band=bool(worst < 0))
        first = first or cand
        if worst < 0:
            first = cand
            break
    if first is None:
        raise ValueError(f"no H-infinity controller with verified norm at U={U}: tried {tried}")
    K, info = first
    info["tried"] = tried
    sys = control.ss(K.A, K.B, K.C, K.D, inputs=list(MEASURED), outputs=["hinge_moment"], name="hinf")
    return FlapController(sys=sys, kind="hinf", design_speed_m_s=U, model=model, info=info)
