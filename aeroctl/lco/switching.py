"""Branch switching at the pitchfork points of a branch of limit cycles: the branches that are born there.

Two kinds of located point (:mod:`aeroctl.lco.bifurcations`) have a
multiplier of the solved map at -1, and a new branch of periodic orbits
through them:

- **symmetry breaking**, on a symmetric orbit solved on the half-period
  map ``x -> -phi_{T/2}(x)``: on the full-period map the multiplier is
  ``(-1)^2 = +1``, a pitchfork, and the pair of mirror-image asymmetric
  cycles (period near ``T``) branches off;
- **period doubling**, on a full-period orbit: the cycles of period near
  ``2 T`` branch off (on the map over two revolutions the multiplier is
  again ``+1``).

In both cases the orbit at the point, flown over the new map (the full
period, or two periods), is a solution of the new problem whose Jacobian
has a two-dimensional null space: the old branch's tangent and the
critical eigenvector ``v`` of the solved map (its eigenvalue -1, on the
section: its ``beta`` entry is zero). The first orbit of the new branch is
the pseudo-arclength corrector of :mod:`aeroctl.lco.continuation` with the
step ``eps`` taken along ``v`` (Keller 1977; the airspeed is free), so
Newton cannot fall back onto the old branch, which leaves the point along
its own tangent. The result starts :func:`~aeroctl.lco.continuation.continue_orbit`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aeroctl._validate import check_finite, check_positive
from aeroctl.freeplay import IB, FreeplayHinge, FreeplayPlant
from aeroctl.lco._corrector import SYMMETRIC, Problem, means
from aeroctl.lco.bifurcations import BifurcationPoint
from aeroctl.lco.shooting import PeriodicOrbit, ShootingError, _orbit_scale, map_matrix
from aeroctl.model import AeroelasticModel

__all__ = ["SWITCHABLE", "critical_direction", "switch_branch"]

#: The located point types with a branch to switch to.
SWITCHABLE = ("symmetry-breaking", "period-doubling")
_STEPS = np.array([1.0, -1.0, 0.25, -0.25, 0.05, -0.05])  # the steps tried, as multiples of eps
_NOT_SAME = 1e-6  # the new orbit must differ from the old (mirror or once-round) one by this, over its peaks [-]


def critical_direction(model: AeroelasticModel, hinge: FreeplayHinge, orbit: PeriodicOrbit) -> tuple:
    """``(v, mu)``: the unit eigenvector [SI, scaled to unit 2-norm, its largest entry positive] of the
    solved map's Jacobian (half-period map where the orbit was solved on it) for its real multiplier
    nearest to -1, and that multiplier.

    ``DP = s (I - f e_beta^T / f_beta) Phi`` (:func:`aeroctl.lco.shooting.map_matrix`) maps the
    section to itself, so ``v`` has a zero ``beta`` entry.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    hinge : FreeplayHinge
        The gap [rad].
    orbit : PeriodicOrbit
        The orbit (at a symmetry-breaking or period-doubling point).
    """
    plant = FreeplayPlant(model, orbit.U, hinge)
    tau = orbit.period_s / 2 if orbit.half_period_map else orbit.period_s
    x_end, Phi = plant.transition(orbit.x0, tau)
    mu, V = np.linalg.eig(map_matrix(plant.rhs(x_end), Phi, orbit.half_period_map))
    k = int(np.argmin(np.abs(mu + 1.0)))
    v = V[:, k].real
    v[IB] = 0.0  # zero to rounding: the map acts on the section
    v *= np.sign(v[np.argmax(np.abs(v))])  # a fixed sign (LAPACK's is arbitrary): its largest entry positive
    return v / np.linalg.norm(v), complex(mu[k])


def switch_branch(model: AeroelasticModel, hinge: FreeplayHinge, point: BifurcationPoint, eps: float = 0.02,
                  tol: float = 1e-10) -> PeriodicOrbit:
    """The first orbit of the branch born at a symmetry-breaking or period-doubling point.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model the branch was computed on.
    hinge : FreeplayHinge
        Its gap [rad].
    point : BifurcationPoint
        A located point of type ``"symmetry-breaking"`` or ``"period-doubling"``.
    eps : float
        First step along the critical eigenvector, in the orbit's scaled
        states (each state over its peak along the orbit) [-], nonzero; its
        sign picks the side tried first (the mirror-image cycle, or the
        period-doubled one half a revolution later: the same motion). Where
        the corrector fails from it, or returns the old orbit (near a fold
        or a grazing of the old branch), the other side is tried, then
        both sides at ``eps / 4`` and ``eps / 20``.
    tol : float
        Corrector tolerance on the scaled step and residual [-].

    Returns
    -------
    PeriodicOrbit
        On the full-period map: asymmetric with a period near ``T``
        (symmetry breaking), or with a period near ``2 T`` (period doubling).

    Raises
    ------
    ValueError
        Another type of point, or a critical multiplier not near -1.
    ShootingError
        From every step tried, the corrector did not converge or returned the old orbit.
    """
    if not isinstance(point, BifurcationPoint):
        raise TypeError(f"point must be a BifurcationPoint, got {type(point).__name__}")
    if point.type not in SWITCHABLE:
        raise ValueError(f"no branch to switch to at a {point.type!r} point; switchable: {', '.join(SWITCHABLE)}")
    eps = check_finite("eps", eps)
    if eps == 0.0:
        raise ValueError("eps must be nonzero (its sign picks the side)")
    tol = check_positive("tol", tol)
    o = point.orbit
    v, mu = critical_direction(model, hinge, o)
    if abs(mu + 1.0) > 1e-3:
        raise ValueError(f"the critical multiplier of the {point.type} point is {mu:.6g}, not -1: not located")
    doubling = point.type == "period-doubling"
    view = replace(o, half_period_map=False, period_s=2 * o.period_s if doubling else o.period_s)
    plant = FreeplayPlant(model, o.U, hinge)
    scale = _orbit_scale(plant, o.x0, view.period_s)
    prob = Problem(model, hinge, view, scale)
    v_base = prob.pack(o.x0, view.period_s, o.U)
    t_dir = np.zeros(prob.n + 1)
    t_dir[:prob.n] = v / scale
    t_dir[IB] = 0.0
    t_dir /= np.linalg.norm(t_dir)
    failures = []
    for step in _STEPS * eps:
        try:
            new, x_end, Phi, it = prob.correct(v_base + step * t_dir, t_dir, v_base, step, tol, 12)
            orbit = prob.orbit(new, x_end, Phi, it)
            _check_new(plant if orbit.U == o.U else FreeplayPlant(model, orbit.U, hinge), orbit, scale, doubling)
            return orbit
        except (ShootingError, np.linalg.LinAlgError) as exc:
            failures.append(f"{step:+.3g}: {exc}")
    raise ShootingError("no new orbit from the steps along the critical eigenvector (" + "; ".join(failures) + ")")


def _check_new(plant, orbit, scale, doubling):
    """Refuse the old orbit: the symmetric one (symmetry breaking) or the old one flown twice (doubling)."""
    if doubling:
        half_way = plant.transition(orbit.x0, orbit.period_s / 2)[0]
        if np.abs((half_way - orbit.x0) / scale).max() < _NOT_SAME:
            raise ShootingError("the corrector returned the old orbit flown twice, not a period-doubled one")
    elif np.abs(means(orbit)).max() < SYMMETRIC:
        raise ShootingError("the corrector returned the symmetric orbit, not an asymmetric one")
