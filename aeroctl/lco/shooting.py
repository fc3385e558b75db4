"""Periodic orbits of the freeplay plant by Newton shooting on the exact flow.

A limit cycle is a zero of the periodicity residual on a Poincare section,
an edge of the gap crossed into the stop (``beta = delta_hi`` upward, or
``beta = delta_lo`` downward), ``F(x_0, T) = phi_T(x_0) - x_0 = 0`` with
``beta(x_0)`` on the edge and the period ``T`` the unknown in place of
``beta``. Its Jacobian is exact: ``d phi_T / d x_0`` is the monodromy matrix
of :meth:`FreeplayPlant.transition` (the product of the regions' matrix
exponentials; the saltation matrices are the identity because the hinge
law, and so the vector field, is continuous), and ``d phi_T / d T =
f(phi_T)``: Newton converges quadratically.

For a symmetric gap without preload the vector field is odd,
``f(-x) = -f(x)``; a symmetric cycle satisfies ``phi_{T/2}(x_0) = -x_0`` and is
found on the *half-period map* (half the work, and its multipliers tell a
fold (+1) from a symmetry-breaking pitchfork (-1)). Asymmetric and preloaded hinges use the full period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aeroctl._validate import check_choice, check_int, check_positive
from aeroctl.freeplay import IB, IBD, FreeplayPlant
from aeroctl.lco.signals import poincare_crossings, sampled_signals

__all__ = ["PeriodicOrbit", "ShootingError", "shoot", "residual", "map_matrix", "orbit_signals", "orbit_from_parts",
           "orbit_from_run", "section_returns", "section_edge", "is_odd_symmetric", "SECTIONS"]

SECTIONS = ("upper", "lower")
_SAME_ORBIT = 0.05  # a shot orbit this close to the run's last section state (scaled) is the run's cycle
_N_SAMPLES = 400  # samples per period for the orbit's RMS and turning points


class ShootingError(ValueError):
    """Newton shooting did not converge (bad guess, grazing or a non-hyperbolic orbit)."""


def is_odd_symmetric(plant: FreeplayPlant) -> bool:
    """True when the plant's vector field is odd, ``f(-x) = -f(x)`` (symmetric gap, no preload).

    Parameters
    ----------
    plant : FreeplayPlant
        The plant.
    """
    return plant.hinge.delta_lo == -plant.hinge.delta_hi and plant.hinge.delta_hi > 0


def section_edge(plant: FreeplayPlant, section: str) -> tuple[float, float]:
    """``(edge, sign)`` of a section: ``beta = edge`` crossed with ``sign * beta_dot > 0``.

    Parameters
    ----------
    plant : FreeplayPlant
        Gives the gap edges [rad].
    section : {"upper", "lower"}
        ``beta = delta_hi`` crossed upward or ``beta = delta_lo`` crossed downward.
    """
    check_choice("section", section, SECTIONS)
    return (plant.hinge.delta_hi, 1.0) if section == "upper" else (plant.hinge.delta_lo, -1.0)


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit of the freeplay plant and its stability.

    Attributes
    ----------
    U : float  Airspeed [m/s].
    x0 : ndarray (n,)  State on the section [SI].
    period_s : float  Full period [s].
    half_period_map : bool  Found on the half-period map ``x -> -phi_{T/2}(x)`` (a symmetric orbit).
    section : str  "upper" or "lower".
    multipliers : ndarray  The n-1 nontrivial Floquet multipliers of the full period, largest modulus first.
    map_multipliers : ndarray  Multipliers of the map that was solved (half-period map if used) [-].
    monodromy : ndarray (n, n)  ``d phi_T / d x0`` over the full period (its eigenvalue 1 is the flow direction).
    iterations : int  Newton iterations used.
    residual : float  Final scaled periodicity residual [-].
    rms : dict  RMS of h [m], alpha, beta [rad] over one period.
    mean : dict  Mean of h [m], alpha, beta [rad] over one period.
    edge_margins : ndarray  For every turning point of beta: its signed distance to the nearer gap edge [rad],
        > 0 when the motion crosses that edge around it (a maximum above the edge, a minimum below it). A margin
        through zero is a grazing: the switching sequence changes there.
    n_switches : int  Crossings of the gap edges per period (region changes).
    """

    U: float
    x0: np.ndarray
    period_s: float
    half_period_map: bool
    section: str
    multipliers: np.ndarray
    map_multipliers: np.ndarray
    monodromy: np.ndarray
    iterations: int
    residual: float
    rms: dict
    mean: dict
    edge_margins: np.ndarray
    n_switches: int = 0

    @property
    def frequency_hz(self) -> float:
        """Cycle frequency ``1 / period`` [Hz]."""
        return 1.0 / self.period_s

    @property
    def spectral_radius(self) -> float:
        """Largest modulus of the nontrivial Floquet multipliers [-]."""
        return float(np.abs(self.multipliers).max()) if self.multipliers.size else 0.0

    @property
    def stable(self) -> bool:
        """All nontrivial multipliers inside the unit circle."""
        return self.spectral_radius < 1.0

    @property
    def n_contacts(self) -> int:
        """Contacts with a stop per period: entries into a stop region (half the switches)."""
        return self.n_switches // 2

    def as_dict(self) -> dict:
        """JSON-friendly summary (SI units)."""
        return {"U_m_s": self.U, "period_s": self.period_s, "frequency_hz": self.frequency_hz,
                "rms": dict(self.rms), "mean": dict(self.mean), "stable": self.stable,
                "floquet_abs": np.abs(self.multipliers).tolist(), "half_period_map": self.half_period_map,
                "iterations": self.iterations, "n_contacts": self.n_contacts}


def map_matrix(f, Phi, flip: bool) -> np.ndarray:
    """Jacobian ``DP = s (I - f e_beta^T / f_beta) Phi`` of the Poincare map on the section ``beta = const``
    through the end point (``s = -1``: the half-period map); eigenvalues: the multipliers and a trivial 0.

    Parameters
    ----------
    f : ndarray (n,)
        Vector field at the end of the flight [SI/s] (``beta`` rate nonzero).
    Phi : ndarray (n, n)
        State-transition matrix of the flight [-].
    flip : bool
        The half-period map ``x -> -phi_{T/2}(x)``.
    """
    P = np.eye(len(f)) - np.outer(f, np.eye(len(f))[IB]) / f[IB]
    return (-1.0 if flip else 1.0) * P @ Phi


def _map_jacobian(f, Phi, flip):
    """Multipliers of :func:`map_matrix`, the trivial zero eigenvalue (flow direction) removed."""
    mu = np.linalg.eigvals(map_matrix(f, Phi, flip))
    mu = np.delete(mu, np.argmin(np.abs(mu)))
    return mu[np.argsort(-np.abs(mu))]


def residual(plant: FreeplayPlant, x0, tau: float, half: bool):
    """Periodicity residual and its exact Jacobian (see the module docstring).

    Parameters
    ----------
    plant : FreeplayPlant
        The flow.
    x0 : ndarray (n,)
        State on the section [SI].
    tau : float
        Time of flight [s]: the period, or half of it for the half-period map.
    half : bool
        Use the half-period map (``F = phi_tau(x0) + x0``).

    Returns
    -------
    (F, J, x_end, Phi)
        ``F`` [SI], ``J`` (column ``IB`` the derivative with respect to ``tau``, the others with respect to
        ``x0``), the end state and the transition matrix.
    """
    x_end, Phi = plant.transition(x0, tau)
    sign = 1.0 if half else -1.0
    F, J = x_end + sign * x0, Phi + sign * np.eye(plant.n)
    J[:, IB] = plant.rhs(x_end)
    return F, J, x_end, Phi


def _orbit_scale(plant, x0, period):
    """Peak |x_i| along a trajectory over one (guessed) period: the residual's scale [SI]."""
    res = plant.simulate(x0, period, period / 64)
    peak = np.abs(res.x).max(axis=1)
    return np.maximum(peak, 1e-9 * peak.max())


def shoot(plant: FreeplayPlant, x0, period_s: float, section: str = "upper", half_period_map: bool | None = None,
          tol: float = 1e-12, max_iter: int = 25, scale=None) -> PeriodicOrbit:
    """Periodic orbit through the section near ``x0`` by Newton's method on the exact flow.

    Parameters
    ----------
    plant : FreeplayPlant
        The freeplay plant at its airspeed.
    x0 : array_like (n,)
        Initial guess [SI]; its ``beta`` is set to the section's edge.
    period_s : float
        Guess of the full period [s].
    section : {"upper", "lower"}
        ``beta = delta_hi`` crossed upward or ``beta = delta_lo`` downward.
    half_period_map : bool, optional
        Solve ``phi_{T/2}(x0) = -x0`` (default: when the vector field is odd).
    tol : float
        Convergence: largest residual component divided by the orbit's peak of that state [-].
    max_iter : int
        Newton iterations allowed.
    scale : array_like (n,), optional
        Residual scale per state [SI] (default: peaks along the guess).

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    ShootingError
        Newton did not converge, or converged to a point that does not cross
        the section in the stated direction.
    """
    period_s = check_positive("period_s", period_s)
    tol = check_positive("tol", tol)
    max_iter = check_int("max_iter", max_iter, 1)
    edge, sgn = section_edge(plant, section)
    half = is_odd_symmetric(plant) if half_period_map is None else bool(half_period_map)
    if half and not is_odd_symmetric(plant):
        raise ValueError("half_period_map needs a symmetric gap without preload")
    x = np.array(x0, dtype=float)
    if x.shape != (plant.n,):
        raise ValueError(f"x0 must have shape ({plant.n},), got {x.shape}")
    x[IB] = edge
    tau = 0.5 * period_s if half else period_s
    scale = _orbit_scale(plant, x, period_s) if scale is None else np.asarray(scale, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):  # (a guess flown long in a divergent flow overflows)
        F, J, x_end, Phi = residual(plant, x, tau, half)
    err, it = float(np.abs(F / scale).max()), 0
    while not err <= tol:  # (a NaN residual is no convergence)
        if it >= max_iter or not np.isfinite(err):
            raise ShootingError(f"shooting did not converge at U={plant.U:.6g} m/s (scaled residual {err:.2e} "
                                f"after {it} iterations{'' if np.isfinite(err) else ': the flight diverges'})")
        d = np.linalg.solve(J, -F)
        for _ in range(30):  # damped Newton: halve the step until the residual falls
            x_new, tau_new = x.copy(), tau + d[IB]
            x_new[np.arange(plant.n) != IB] += d[np.arange(plant.n) != IB]
            if tau_new > 0:
                try:  # (a long trial flight of an unstable region may overflow: no warning, a shorter step)
                    with np.errstate(over="ignore", invalid="ignore"):
                        F_new, J_new, xe_new, Phi_new = residual(plant, x_new, tau_new, half)
                    err_new = float(np.nan_to_num(np.abs(F_new / scale).max(), nan=np.inf))
                except RuntimeError:  # the trial flight chatters on an edge (a tangency): a shorter step
                    err_new = np.inf
                if err_new < err or err_new <= tol:
                    break
            d *= 0.5
        else:
            raise ShootingError(f"shooting stalled at U={plant.U:.6g} m/s (scaled residual {err:.2e})")
        x, tau, F, J, x_end, Phi, err = x_new, tau_new, F_new, J_new, xe_new, Phi_new, err_new
        it += 1
    if sgn * plant.rhs(x)[IB] <= 0:
        raise ShootingError(f"the orbit found at U={plant.U:.6g} m/s does not cross the {section} section "
                            "in its direction")
    return _finish(plant, x, tau, half, section, Phi, x_end, it, err)


def _finish(plant, x, tau, half, section, Phi, x_end, iterations, err):
    """Multipliers, monodromy and one-period signals of a converged orbit."""
    period = 2 * tau if half else tau
    return orbit_from_parts(plant.U, x, tau, half, section, plant.rhs(x_end), Phi, iterations, err,
                            orbit_signals(plant, x, period))


def orbit_from_parts(U, x, tau, half, section, f_end, Phi, iterations, err, signals) -> PeriodicOrbit:
    """A :class:`PeriodicOrbit` from a converged shooting solution.

    Parameters
    ----------
    U : float
        Airspeed [m/s].
    x : ndarray (n,)
        State on the section [SI].
    tau : float
        Time of flight of the solved map [s] (half the period on the half-period map).
    half : bool
        Solved on the half-period map.
    section : str
        "upper" or "lower".
    f_end : ndarray (n,)
        Vector field at the end of the flight [SI/s].
    Phi : ndarray (n, n)
        State-transition matrix of the flight [-].
    iterations : int
        Newton iterations used.
    err : float
        Final scaled residual [-].
    signals : tuple
        ``(rms, mean, margins, n_switches)`` of :func:`orbit_signals`.
    """
    map_mu = _map_jacobian(f_end, Phi, half)
    mu = map_mu**2 if half else map_mu
    mono = Phi @ Phi if half else Phi  # odd field: D phi_{T/2}(-x) = D phi_{T/2}(x)
    period = 2 * tau if half else tau
    rms, mean, margins, n_switches = signals
    order = np.argsort(-np.abs(mu))
    return PeriodicOrbit(U=U, x0=x, period_s=period, half_period_map=half, section=section,
                         multipliers=mu[order], map_multipliers=map_mu, monodromy=mono, iterations=iterations,
                         residual=err, rms=rms, mean=mean, edge_margins=margins, n_switches=n_switches)


def orbit_signals(plant: FreeplayPlant, x0, period_s: float, n_samples: int = _N_SAMPLES):
    """RMS, mean and edge margins of the turning points of beta along one period.

    Parameters
    ----------
    plant : FreeplayPlant
        The flow.
    x0 : array_like (n,)
        A point of the orbit [SI].
    period_s : float
        Its period [s].
    n_samples : int
        Samples per period of the exact simulation [-].

    Returns
    -------
    (rms, mean, margins, n_switches)
        Dicts over h [m], alpha, beta [rad], the margins [rad] and the edge
        crossings per period of :class:`PeriodicOrbit` (counted on the
        samples, closed over the period).
    """
    res = plant.simulate(x0, period_s, period_s / n_samples)
    A_in = plant.state_matrix(1)
    b_hinge = (plant.state_matrix(2) - A_in)[IBD, IB] / plant.K_beta  # d(beta_ddot)/dM_fp = -b_u[IBD]
    acc = A_in[IBD] @ res.x + b_hinge * plant.hinge.moment(res.x[IB], plant.K_beta)  # row IBD of the field
    return sampled_signals(res.t, res.x, acc, plant.hinge, period_s)


def orbit_from_run(plant: FreeplayPlant, response, section: str = "upper", k_max: int = 8,
                   half_period_map: bool | None = None, tol: float = 1e-12) -> PeriodicOrbit:
    """Shoot from the end of a simulated run: the guess is its last return to the section, the period
    the fewest returns ``k <= k_max`` after which the state on the section comes back closest to itself.

    Parameters
    ----------
    plant : FreeplayPlant
        The plant that produced the run.
    response : FreeplayResponse
        A run that has (nearly) settled on a cycle.
    section : {"upper", "lower"}
        Section used for the guess and the shooting.
    k_max : int
        Largest number of section returns per period tried [-].
    half_period_map : bool, optional
        As in :func:`shoot`.
    tol : float
        As in :func:`shoot`.

    Raises
    ------
    ValueError
        The run does not cross the section (at least twice) in its second half.
    """
    k_max = check_int("k_max", k_max, 1)
    cr, states = section_returns(plant, response, section, 2 * k_max + 2)
    if cr.size < 2:
        _, sgn = section_edge(plant, section)
        raise ValueError(f"section {section!r} (the {'upper' if sgn > 0 else 'lower'} gap edge crossed into the "
                         "stop) is not crossed by the run's second half: the motion decays or stays off that stop")
    X = response.x[:, response.t >= 0.5 * response.t[-1]]
    scale = np.maximum(np.abs(X).max(axis=1), 1e-12)
    last = len(cr) - 1
    dist = np.array([np.abs((states[last] - states[last - k]) / scale).max() for k in range(1, min(k_max, last) + 1)])
    best_k = 1 + int(np.flatnonzero(dist <= max(4.0 * dist.min(), 1e-3))[0])  # fewest returns that close up
    guess = (states[last], cr[last] - cr[last - best_k], section)
    if half_period_map is None and is_odd_symmetric(plant):
        try:  # a symmetric cycle; a cycle that broke the symmetry needs the full period
            orbit = shoot(plant, *guess, half_period_map=True, tol=tol, scale=scale)
            if np.abs((orbit.x0 - guess[0]) / scale).max() < _SAME_ORBIT:  # the run's own cycle, not a
                return orbit  # symmetric one nearby that the asymmetric run is not on
        except ShootingError:
            pass
        half_period_map = False
    return shoot(plant, *guess, half_period_map=half_period_map, tol=tol, scale=scale)


def section_returns(plant: FreeplayPlant, response, section: str = "upper", last: int | None = None):
    """Times [s] and exact states [SI] of a run's crossings of a section in its second half.

    Parameters
    ----------
    plant : FreeplayPlant
        The plant that produced the run.
    response : FreeplayResponse
        The run.
    section : {"upper", "lower"}
        As in :func:`shoot`.
    last : int, optional
        Keep only the last ``last`` crossings.

    Returns
    -------
    (times, states) : (ndarray (m,), ndarray (m, n))
    """
    edge, sgn = section_edge(plant, section)
    t, X = response.t, response.x
    keep = t >= 0.5 * t[-1]
    t, X = t[keep], X[:, keep]
    cr = poincare_crossings(t, sgn * X[IB], sgn * X[IBD], sgn * edge)
    if last is not None:
        cr = cr[-check_int("last", last, 1):]
    states = np.array([_state_at(plant, t, X, tc) for tc in cr]).reshape(len(cr), plant.n)
    return cr, states


def _state_at(plant, t, X, tc):
    """Exact state at time ``tc`` from the preceding sample (one propagation)."""
    i = max(int(np.searchsorted(t, tc)) - 1, 0)
    return X[:, i].copy() if tc <= t[i] else plant.transition(X[:, i], tc - t[i])[0]
