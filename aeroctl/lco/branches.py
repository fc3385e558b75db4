"""Several branches at once: seeds from time simulation, continuation, duplicates removed.

Each seed airspeed is simulated from the flap resting on a gap edge
(:func:`aeroctl.freeplay.edge_initial_state`), the settled run seeds Newton
shooting (:func:`aeroctl.lco.shooting.orbit_from_run`), and the orbit is
continued both ways (:func:`aeroctl.lco.continuation.continue_orbit`). The
independent jobs go through any ``concurrent.futures.Executor``, as the
sweeps do. Seeds that do not settle on a cycle are reported, not hidden.
A symmetric gap without preload needs only one computation for every gap
(:meth:`OrbitBranch.scaled`).
"""

from __future__ import annotations

import concurrent.futures
from dataclasses import dataclass, field

import numpy as np

from aeroctl._validate import check_int, check_positive
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco.continuation import OrbitBranch, continue_orbit
from aeroctl.lco.shooting import PeriodicOrbit, ShootingError, orbit_from_run
from aeroctl.lco.switching import SWITCHABLE, switch_branch
from aeroctl.model import AeroelasticModel

__all__ = ["BranchSet", "trace_branches", "seed_orbit", "hysteresis_interval", "coexistence_intervals",
           "stable_stretches"]


@dataclass(frozen=True)
class BranchSet:
    """Distinct branches and what happened to every seed.

    Attributes
    ----------
    branches : list of OrbitBranch  Distinct branches: the seeds' in seed order, then those switched to.
    seeds : list of dict  Per seed airspeed [m/s]: ``{"U": ..., "status": ..., "branch": index or None}``.
    switched : list of dict  Per symmetry-breaking or period-doubling point switched at:
        ``{"from": branch index, "type": ..., "U": [m/s], "status": ..., "branch": index or None}``.
    """

    branches: list
    seeds: list
    switched: list = field(default_factory=list)


def seed_orbit(model: AeroelasticModel, hinge: FreeplayHinge, U: float, t_settle: float = 40.0,
               edge: str = "upper", dt_out: float = 5e-3) -> PeriodicOrbit:
    """The periodic orbit a run from a gap edge settles on, refined by shooting.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    hinge : FreeplayHinge
        The gap.
    U : float
        Airspeed [m/s].
    t_settle : float
        Simulated time before shooting [s].
    edge : {"upper", "lower"}
        Edge the flap starts from, and the section tried first (then the other edge's: the settled cycle
        may cross only one of them, or shoot better on the other).
    dt_out : float
        Output interval of the run [s].

    Raises
    ------
    ValueError
        The run decays, diverges, or does not settle near a cycle (the
        section is not crossed, or Newton does not converge: on the full
        Peters model, whose rounding stalls Newton, the message says which
        model to use instead).
    """
    t_settle = check_positive("t_settle", t_settle)
    plant = FreeplayPlant(model, U, hinge)
    run = plant.simulate(edge_initial_state(model, hinge, edge), t_settle, dt_out,
                         beta_bound=100 * max(hinge.half_width, 1e-12))
    if run.diverged:
        raise ValueError(f"the run at U={U:.6g} m/s diverges: no cycle to seed from")
    first, other = ("upper", "lower") if edge == "upper" else ("lower", "upper")
    try:
        return orbit_from_run(plant, run, first)
    except ValueError as exc:  # (ShootingError too) the cycle may cross only the other edge, or shoot there
        try:
            return orbit_from_run(plant, run, other)
        except ValueError:
            pass
        if model.kind != "peters" or not isinstance(exc, ShootingError):
            raise exc from None
        raise ShootingError(f"{exc} (on the full Peters model shooting stalls at the rounding of its lambda_n "
                            f"realization, near 1e-8 at N = 10: AeroelasticModel(kind='rom', M={model.N}) is the "
                            "same model in modal coordinates, and well conditioned)") from exc


def _job(model, hinge, U, U_min, U_max, t_settle, options):
    """One seed: ``(branch or None, status)`` (picklable for process pools)."""
    try:
        start = seed_orbit(model, hinge, U, t_settle)
    except ValueError as exc:
        return None, f"no cycle: {exc}"
    return continue_orbit(model, hinge, start, U_min, U_max, **options), "ok"


def _on(branch: OrbitBranch, orbit: PeriodicOrbit, rtol: float = 1e-4) -> bool:
    """Whether ``orbit`` lies on ``branch`` (between two of its points, matching period, amplitude and the
    size of its mean: a cycle just off a symmetry-breaking point is not on the symmetric branch). The located
    bifurcations count among its points (a fold lies beyond the last point before it)."""
    located = {}
    for b in branch.bifurcations:
        located.setdefault(b.index, []).append(b.orbit)
    points = [p for i, o in enumerate(branch.orbits) for p in located.get(i, []) + [o]] + \
        located.get(len(branch.orbits), [])
    U, T = np.array([o.U for o in points]), np.array([o.period_s for o in points])
    A, M = np.array([o.rms["beta"] for o in points]), np.abs([o.mean["beta"] for o in points])
    for i in range(len(U) - 1):
        lo, hi = sorted((U[i], U[i + 1]))
        if not lo <= orbit.U <= hi:
            continue
        w = 0.0 if hi == lo else (orbit.U - U[i]) / (U[i + 1] - U[i])
        T_i, A_i, M_i = (X[i] + w * (X[i + 1] - X[i]) for X in (T, A, M))
        if abs(T_i - orbit.period_s) < 1e-2 * orbit.period_s and abs(A_i - orbit.rms["beta"]) < 1e-2 * A_i and \
                abs(M_i - abs(orbit.mean["beta"])) < 1e-2 * A_i:
            return True
    return any(abs(o.U - orbit.U) <= rtol * o.U and abs(o.period_s - orbit.period_s) <= rtol * o.period_s
               for o in points)


def trace_branches(model: AeroelasticModel, hinge: FreeplayHinge, seeds_U, U_min: float, U_max: float,
                   executor: concurrent.futures.Executor | None = None, t_settle: float = 40.0, *,
                   ds: float = 0.02, ds_max: float = 0.1, max_points: int = 400, amplitude_max: float = 5.0,
                   tol: float = 1e-10, locate: bool = True, switch: int = 0) -> BranchSet:
    """Branches through the cycles that runs from the gap edge settle on at the seed airspeeds.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    hinge : FreeplayHinge
        The gap (any: symmetric, asymmetric, preloaded).
    seeds_U : sequence of float
        Seed airspeeds [m/s].
    U_min, U_max : float
        Continuation range [m/s].
    executor : concurrent.futures.Executor, optional
        Runs the seeds (default: one after the other in this process).
    t_settle : float
        Simulated time of each seed run [s].
    ds, ds_max, max_points, amplitude_max, tol, locate
        As in :func:`aeroctl.lco.continuation.continue_orbit`.
    switch : int
        Levels of branch switching (:func:`aeroctl.lco.switching.switch_branch`): 0 none; 1 at the
        symmetry-breaking and period-doubling points of the seeds' branches; 2 also at those of the
        branches switched to, and so on. Run in this process, after the seeds.

    Returns
    -------
    BranchSet
        A seed, or a switched orbit, that lies on an earlier branch adds no branch.
    """
    continuation_options = dict(ds=ds, ds_max=ds_max, max_points=max_points, amplitude_max=amplitude_max, tol=tol,
                                locate=locate)
    if model.section.flap_locked:  # refused once here, not as every seed's "no cycle"
        raise ValueError("the section's flap is locked (2-DOF): there is no flap hinge for freeplay")
    seeds = [check_positive("seeds_U", U) for U in seeds_U]
    if not seeds:
        raise ValueError("seeds_U must hold at least one airspeed")
    U_min, U_max = check_positive("U_min", U_min), check_positive("U_max", U_max)
    for U in seeds:
        if not U_min < U < U_max:
            raise ValueError(f"seed U={U:.6g} m/s must lie inside (U_min, U_max) = ({U_min:.6g}, {U_max:.6g})")
    args = [(model, hinge, U, U_min, U_max, t_settle, continuation_options) for U in seeds]
    if executor is None:  # one after the other: a seed on a branch already traced is not continued again
        results, done = [], []
        for a in args:
            try:
                start = seed_orbit(model, hinge, a[2], t_settle)
            except ValueError as exc:
                results.append((None, f"no cycle: {exc}"))
                continue
            if any(_on(b, start) for b in done):
                results.append((OrbitBranch(hinge, [start], [], np.zeros(1, int)), "ok"))
                continue
            done.append(continue_orbit(model, hinge, start, U_min, U_max, **continuation_options))
            results.append((done[-1], "ok"))
    else:
        results = [f.result() for f in [executor.submit(_job, *a) for a in args]]
    branches, report = [], []
    for U, (branch, status) in zip(seeds, results):
        index = None
        if branch is not None:
            start = branch.orbits[branch.start_index]
            index = next((i for i, b in enumerate(branches) if _on(b, start)), None)
            if index is None:
                branches.append(branch)
                index = len(branches) - 1
            else:
                status = "ok (on an earlier branch)"
        report.append({"U": U, "status": status, "branch": index})
    switched = _switch(model, hinge, branches, U_min, U_max, continuation_options, check_int("switch", switch, 0))
    return BranchSet(branches=branches, seeds=report, switched=switched)


def _switch(model, hinge, branches, U_min, U_max, options, levels):
    """Switch at every symmetry-breaking and period-doubling point, ``levels`` deep (``branches`` appended to)."""
    report, todo = [], list(range(len(branches)))
    for _ in range(levels):
        new = []
        for pos, i in enumerate(todo):
            for b in [b for b in branches[i].bifurcations if b.type in SWITCHABLE]:
                entry = {"from": i, "type": b.type, "U": b.U, "status": "ok", "branch": None}
                if not b.located:
                    entry["status"] = "not switched: the point was detected between two points, not located"
                    report.append(entry)
                    continue
                try:
                    start = switch_branch(model, hinge, b)
                except (ShootingError, ValueError, np.linalg.LinAlgError) as exc:
                    entry["status"] = f"not switched: {exc}"
                else:
                    entry["branch"] = next((j for j, br in enumerate(branches) if j != i and _on(br, start)),
                                           None)  # (never on its own branch: asymmetric, or of twice the period)
                    if entry["branch"] is None and U_min < start.U < U_max:
                        branch = continue_orbit(model, hinge, start, U_min, U_max, **options)
                        entry["branch"] = _earlier(branches, branch, i)
                        if entry["branch"] is not None:
                            entry["status"] = "ok (on an earlier branch)"
                        else:
                            j = next((j for j, other in enumerate(branches) if j != i and _earlier([branch], other,
                                                                                                  None) == 0), None)
                            if j is None:  # a branch of its own
                                branches.append(branch)
                                j = len(branches) - 1
                            else:  # an earlier trace of it stopped short (e.g. its corrector failed): replaced
                                branches[j] = branch
                                entry["status"] = "ok (extends an earlier branch, traced before only in part)"
                            entry["branch"] = j
                            if j not in new and j not in todo[pos + 1:]:  # its points switched at once
                                new.append(j)
                    elif entry["branch"] is not None:
                        entry["status"] = "ok (on an earlier branch)"
                    else:
                        entry["status"] = "not switched: the first orbit left the airspeed range"
                report.append(entry)
        todo = new
    return report


def _earlier(branches, branch, source):
    """Index of an earlier branch (not ``source``) that holds all the orbits at 1/6 .. 5/6 of the way along
    ``branch`` (it adds nothing to it), or None. A switched orbit just beyond the last point of the branch it
    lies on (one that ended closing in on the same pitchfork) is not caught by :func:`_on`, but the branch
    continued from it is. The other way round (``[new]`` as ``branches``, an earlier branch as ``branch``) it
    tells an earlier trace that stopped short on the new branch."""
    n = len(branch.orbits)
    if n < 7:
        return None
    probes = [branch.orbits[k * (n - 1) // 6] for k in range(1, 6)]
    return next((j for j, other in enumerate(branches) if j != source and all(_on(other, o) for o in probes)),
                None)


def hysteresis_interval(branches, U_equilibrium_loss: float):
    """Airspeeds [m/s] where a stable limit cycle coexists with the stable equilibrium, or None.

    Below ``U_equilibrium_loss`` the flap at rest in the gap is stable; a
    stable cycle there coexists with it, so which one the wing shows
    depends on its history: the onset hysteresis between up and down
    sweeps. The interval runs from the lowest airspeed of a stable cycle to
    ``U_equilibrium_loss``.

    Parameters
    ----------
    branches : sequence of OrbitBranch
        Continued branches.
    U_equilibrium_loss : float
        Airspeed where the equilibrium inside the gap loses stability: the
        flutter speed of the free-flap linear plant [m/s].

    Returns
    -------
    (lo, hi) or None
    """
    U_eq = check_positive("U_equilibrium_loss", U_equilibrium_loss)
    lows = [lo for b in branches for lo, _ in stable_stretches(b) if lo < U_eq]
    return (float(min(lows)), U_eq) if lows else None


def coexistence_intervals(branches) -> list:
    """Airspeed intervals [m/s] where two stable cycles coexist (two stretches of the same or other branches).

    Parameters
    ----------
    branches : sequence of OrbitBranch
        Continued branches.

    Returns
    -------
    list of (lo, hi)
    """
    st = [s for b in branches for s in stable_stretches(b)]
    pairs = [(max(a[0], b[0]), min(a[1], b[1])) for i, a in enumerate(st) for b in st[i + 1:]]
    return sorted((float(lo), float(hi)) for lo, hi in pairs if lo < hi)


def stable_stretches(branch: OrbitBranch) -> list:
    """``(U_lo, U_hi)`` [m/s] of each run of consecutive stable points of a branch, out to the located
    bifurcations where the run's stability begins and ends (not to its outermost points).

    Parameters
    ----------
    branch : OrbitBranch
        A continued branch.
    """
    edges = {}  # point index -> airspeeds of the stability changes located just before it
    for b in branch.bifurcations:
        if b.type != "grazing":
            edges.setdefault(b.index, []).append(b.U)
    out, run = [], []
    for i, o in enumerate(branch.orbits + [None]):
        if o is not None and o.stable:
            if not run:
                run += edges.get(i, [])
            run.append(o.U)
        elif run:
            run += edges.get(i, [])
            out.append((min(run), max(run)))
            run = []
    return out
