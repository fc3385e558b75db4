"""Path-following airspeed sweeps of the freeplay plant by time simulation (paper Figs. 9, 10).

Each speed starts from the end state of the previous one, so an "up" and a
"down" sweep expose the hysteresis of the limit cycles; the steady state of
every run is measured by :func:`aeroctl.lco.metrics.analyze`.

Units are SI, as everywhere in the library: the gap is a
:class:`~aeroctl.freeplay.FreeplayHinge` [rad], the airspeeds are in m/s.
The paper's coordinates (half-gap in degrees, ``U / U_f``) are derived from
them by :class:`SweepBranch` for plots and JSON; the command line converts
its ``--gap-deg`` and ``--ratios`` at its edge.
"""

from __future__ import annotations

import concurrent.futures
import math
import numbers
import os
from dataclasses import dataclass

import numpy as np

from aeroctl._validate import check_choice, check_int, check_positive
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco.metrics import analyze
from aeroctl.model import AeroelasticModel

__all__ = ["SweepBranch", "sweep", "bifurcation", "regime_boundaries", "regime_boundaries_ratio"]


def _old_api(what: str, value, many: bool = False) -> str:
    """What an old call site (half-gap in degrees, speeds as ``U / U_f``) is told to write instead."""
    value = float(value)
    hinge = f"[FreeplayHinge.from_deg({value!r}), ...]" if many else f"FreeplayHinge.from_deg({value!r})"
    return (f"{what} takes the gap as a FreeplayHinge [rad] and the airspeeds in m/s; the half-gap in degrees "
            f"and the ratios U/U_f are no longer accepted. Got the number {value!r} where the "
            f"{'hinges go' if many else 'hinge goes'}: pass {hinge} and speeds = [r * U_f for r in U_ratios]")


def _check_hinge(hinge, what: str = "sweep()") -> FreeplayHinge:
    """``hinge`` if it is a FreeplayHinge with a gap of non-zero width, else a TypeError / ValueError."""
    if isinstance(hinge, numbers.Real) and not isinstance(hinge, bool):
        raise TypeError(_old_api(what, hinge))
    if not isinstance(hinge, FreeplayHinge):
        raise TypeError(f"{what}: hinge must be a FreeplayHinge (e.g. FreeplayHinge.from_deg(gap_deg)), "
                        f"got {type(hinge).__name__}")
    if not hinge.width > 0:
        raise ValueError(f"{what}: the hinge has a zero-width gap (delta_lo = delta_hi = {hinge.delta_hi}), a "
                         "linear spring; the sweep's analysis scales by the half-width of the gap: give a hinge "
                         "with delta_hi > delta_lo")
    return hinge


def _check_speeds(speeds) -> np.ndarray:
    """The airspeeds [m/s] as a float array in ascending order (each finite and > 0, at least one)."""
    if isinstance(speeds, (numbers.Real, str, bytes)) or np.ndim(speeds) > 1:
        raise TypeError(f"speeds must be a sequence of airspeeds [m/s], got {speeds!r}")
    values = np.array(sorted(float(check_positive("speeds", s)) for s in speeds))
    if values.size == 0:
        raise ValueError("speeds must not be empty")
    return values


def _shortest_decimal(approx: float, is_exact) -> float:
    """The number with the fewest significant digits near ``approx`` for which ``is_exact`` holds, else ``approx``.

    Undoes the rounding of a conversion to SI: ``r * U_f`` or ``radians(g)``
    maps a short decimal ``r`` or ``g`` to a float from which the plain
    inverse (``U / U_f``, ``degrees``) is often one unit in the last place
    off; the shortest decimal that maps to the stored SI value is the one
    the caller converted (for every input of at most 15 significant digits:
    two such numbers are further apart than the conversion's rounding).
    """
    for digits in range(1, 18):
        candidate = float(f"{approx:.{digits}g}")
        if is_exact(candidate):
            return candidate
    return approx


def _gap_deg(hinge: FreeplayHinge) -> float:
    """Half-width of the gap [deg], exactly ``g`` for ``FreeplayHinge.from_deg(g)``."""
    half = hinge.half_width
    return _shortest_decimal(math.degrees(half), lambda g: math.radians(g) == half)


@dataclass(frozen=True)
class SweepBranch:
    """One path-following sweep in airspeed.

    SI inside: the gap and the airspeeds are stored as given to
    :func:`sweep`. The paper's coordinates are derived, read-only
    properties: :attr:`gap_deg` (half-width of the gap [deg]) and
    :attr:`U_ratio` (``U / U_f`` [-]), exactly the numbers converted to SI
    at the caller's edge (``FreeplayHinge.from_deg(g)``, ``r * U_f``).

    Attributes
    ----------
    hinge : FreeplayHinge  The gap [rad]: edges ``delta_lo``, ``delta_hi``.
    direction : str  "up" or "down".
    U_f : float  Linear flutter speed the ratios refer to [m/s] (by default the model's, flap spring engaged).
    U : ndarray  Airspeeds in the order run [m/s].
    metrics : list of LcoMetrics  One per speed.
    """

    hinge: FreeplayHinge
    direction: str
    U_f: float
    U: np.ndarray
    metrics: list

    def __post_init__(self):
        _check_hinge(self.hinge, "SweepBranch")
        check_choice("direction", self.direction, ("up", "down"))
        object.__setattr__(self, "U_f", check_positive("U_f", self.U_f))
        U = np.array(self.U, dtype=float).reshape(-1)
        if len(U) != len(self.metrics):
            raise ValueError(f"SweepBranch: {len(U)} speeds but {len(self.metrics)} metrics")
        object.__setattr__(self, "U", U)

    @property
    def gap_deg(self) -> float:
        """Half-gap [deg]: half the gap's width (the paper's ``delta`` for a symmetric gap)."""
        return _gap_deg(self.hinge)

    @property
    def U_ratio(self) -> np.ndarray:
        """Airspeeds ``U / U_f`` in the order run [-] (a new array on every access)."""
        U_f = self.U_f
        return np.array([_shortest_decimal(U / U_f, lambda r, U=U: r * U_f == U) for U in self.U.tolist()],
                        dtype=float)

    @property
    def regimes(self) -> list:
        """Regime at each speed."""
        return [m.regime for m in self.metrics]

    def normalised(self, b: float) -> dict:
        """``{"alpha", "beta", "h"}`` arrays of RMS / delta (h also / b) [-] (Fig. 9).

        ``delta`` is the half-width of the gap, ``hinge.half_width`` [rad].

        Parameters
        ----------
        b : float
            Semichord [m].
        """
        d = self.hinge.half_width
        rows = [m.normalised(d, b) for m in self.metrics]
        return {k: np.array([r[k] for r in rows]) for k in ("alpha", "beta", "h")}

    @property
    def frequency_hz(self) -> np.ndarray:
        """Cycle frequency at each speed [Hz] (NaN when there is no cycle) (Fig. 10)."""
        return np.array([m.frequency_hz for m in self.metrics])

    def as_dict(self, b: float) -> dict:
        """JSON-friendly summary, in the paper's coordinates.

        Keys: ``gap_deg`` [deg], ``direction``, ``U_f_m_s`` [m/s],
        ``U_ratio`` [-], ``regime``, ``period_k``, ``frequency_hz`` [Hz],
        ``rms_normalised`` [-] (as :meth:`normalised`).

        Parameters
        ----------
        b : float
            Semichord [m] (for the normalised plunge).
        """
        return {"gap_deg": self.gap_deg, "direction": self.direction, "U_f_m_s": self.U_f,
                "U_ratio": self.U_ratio.tolist(), "regime": self.regimes,
                "period_k": [m.period_k for m in self.metrics],
                "frequency_hz": self.frequency_hz.tolist(),
                "rms_normalised": {k: v.tolist() for k, v in self.normalised(b).items()}}


def sweep(model: AeroelasticModel, hinge: FreeplayHinge, speeds, direction: str = "up",
          U_f: float | None = None, t_transient: float = 20.0, t_record: float = 20.0,
          dt_out: float = 5e-3, edge: str = "upper", max_extend: int = 2,
          progress: bool = False) -> SweepBranch:
    """Path-following sweep in airspeed (paper Fig. 9).

    The first speed starts from the flap at rest at one edge of the gap
    (:func:`edge_initial_state`: ``beta = hinge.delta_hi`` or
    ``hinge.delta_lo``); each later speed starts from the end state of the
    previous one, so "up" and "down" sweeps expose hysteresis. After a
    decayed or divergent run the edge initial condition is used again (the
    flap resting against the stop, as in the experiment).

    Any gap of non-zero width is accepted: the paper's symmetric one
    (``FreeplayHinge.from_deg(gap_deg)``), asymmetric and preloaded ones. The
    amplitude scale of the analysis (decay test, normalised amplitudes,
    :attr:`SweepBranch.gap_deg`) is the half-width ``hinge.half_width``; a
    run is stopped as divergent once ``|beta|`` exceeds
    ``|centre of the gap| + 100 hinge.half_width``.

    Parameters
    ----------
    model : AeroelasticModel
        Any kind; its flap spring is replaced by the freeplay law.
    hinge : FreeplayHinge
        The gap [rad], of non-zero width. A number here is refused: the
        half-gap in degrees of the old signature is now
        ``FreeplayHinge.from_deg(gap_deg)``.
    speeds : sequence of float
        Airspeeds [m/s], each > 0, at least one; run in ascending ("up") or
        descending ("down") order. From ratios: ``[r * U_f for r in ratios]``.
    direction : {"up", "down"}
        Order of the speeds.
    U_f : float, optional
        Linear flutter speed [m/s] the branch's ratios :attr:`SweepBranch.U_ratio`
        refer to (default: computed for the model). It does not change the runs.
    t_transient, t_record : float
        Simulated time discarded as transient and analysed [s].
    dt_out : float
        Output interval [s].
    edge : {"upper", "lower"}
        Edge of the gap the flap starts from (``delta_hi`` or ``delta_lo``).
    max_extend : int
        A run still "nonperiodic" after ``t_transient + t_record`` is
        continued up to this many times by ``2 t_record`` (slow transients).
    progress : bool
        Show a tqdm bar over the speeds.

    Returns
    -------
    SweepBranch
        The speeds [m/s] in the order run and the metrics at each.

    Raises
    ------
    TypeError
        ``hinge`` is not a FreeplayHinge (a number: the old half-gap in
        degrees), or ``speeds`` is not a sequence.
    ValueError
        A zero-width gap, no speeds, a speed or ``U_f`` not > 0, an unknown
        ``direction`` or ``edge``.
    """
    hinge = _check_hinge(hinge)
    max_extend = check_int("max_extend", max_extend, 0)
    check_choice("direction", direction, ("up", "down"))
    check_choice("edge", edge, ("upper", "lower"))
    U = _check_speeds(speeds)
    if direction == "down":
        U = U[::-1]
    U_f = flutter_speed(model).speed_m_s if U_f is None else check_positive("U_f", U_f)
    delta = hinge.half_width
    bound = abs(0.5 * (hinge.delta_lo + hinge.delta_hi)) + 100 * delta  # 100 delta for a symmetric gap
    x_edge = edge_initial_state(model, hinge, edge)
    x0, out = x_edge, []
    it = U
    if progress:
        from tqdm import tqdm
        it = tqdm(U, desc=f"gap {_gap_deg(hinge):g} deg {direction}", unit="speed", leave=False)
    for speed in it:
        plant = FreeplayPlant(model, float(speed), hinge)
        res = plant.simulate(x0, t_transient + t_record, dt_out, beta_bound=bound)
        met = analyze(res, delta, t_transient)
        for _ in range(max_extend):  # slow transients: keep going from where the run ended
            if met.regime != "nonperiodic":
                break
            res = plant.simulate(res.final_state, 2 * t_record, dt_out, beta_bound=bound)
            met = analyze(res, delta, t_record)
        out.append(met)
        x0 = x_edge if met.regime in ("decay", "divergent") else res.final_state
    return SweepBranch(hinge=hinge, direction=direction, U_f=U_f, U=U, metrics=out)


def _run_branch(kwargs):
    return sweep(**kwargs)


def bifurcation(model: AeroelasticModel, hinges, speeds, directions=("up", "down"),
                executor: concurrent.futures.Executor | None = None, progress: bool = False, *,
                U_f: float | None = None, t_transient: float = 20.0, t_record: float = 20.0,
                dt_out: float = 5e-3, edge: str = "upper", max_extend: int = 2) -> list:
    """Bifurcation diagrams: one :func:`sweep` per gap and direction (paper Figs. 9, 10).

    The independent sweeps are submitted to ``executor`` (any
    ``concurrent.futures.Executor``: a Dask or Ray cluster's executor works
    unchanged); by default a local process pool with one worker per core.

    Parameters
    ----------
    model : AeroelasticModel
        Any kind; its flap spring is replaced by the freeplay law.
    hinges : sequence of FreeplayHinge
        The gaps [rad], each of non-zero width (as in :func:`sweep`); the
        paper's: ``[FreeplayHinge.from_deg(g) for g in PAPER_GAPS_DEG]``.
    speeds : sequence of float
        Airspeeds [m/s], each > 0, at least one.
    directions : sequence of {"up", "down"}
        Sweep directions.
    executor : concurrent.futures.Executor, optional
        Runs the sweeps (default: a local process pool).
    progress : bool
        Show a tqdm bar of finished sweeps.
    U_f, t_transient, t_record, dt_out, edge, max_extend
        As in :func:`sweep` (``U_f`` [m/s], times [s]); ``U_f`` is computed once for all.

    Returns
    -------
    list of SweepBranch
        In the order ``[(hinge, direction) for hinge in hinges for direction in directions]``.

    Raises
    ------
    TypeError
        ``hinges`` is not a sequence of FreeplayHinge (numbers: the old half-gaps in degrees).
    ValueError
        No hinge, direction or speed, a zero-width gap, a speed or ``U_f`` not > 0.
    """
    if isinstance(hinges, numbers.Real) and not isinstance(hinges, bool):
        raise TypeError(_old_api("bifurcation()", hinges, many=True))
    if isinstance(hinges, FreeplayHinge):
        raise TypeError("bifurcation(): hinges must be a sequence of FreeplayHinge; wrap one hinge in a list")
    hinges = list(hinges)
    for h in hinges:
        if isinstance(h, numbers.Real) and not isinstance(h, bool):
            raise TypeError(_old_api("bifurcation()", h, many=True))
        _check_hinge(h, "bifurcation()")
    for d in directions:
        check_choice("direction", d, ("up", "down"))
    if not hinges or not directions:
        raise ValueError("need at least one hinge and one direction")
    U = _check_speeds(speeds).tolist()
    U_f = flutter_speed(model).speed_m_s if U_f is None else check_positive("U_f", U_f)
    options = dict(t_transient=t_transient, t_record=t_record, dt_out=dt_out, edge=edge, max_extend=max_extend)
    jobs = [dict(model=model, hinge=h, speeds=U, direction=d, U_f=U_f, **options)
            for h in hinges for d in directions]
    own = executor is None
    if own:
        executor = concurrent.futures.ProcessPoolExecutor(max_workers=min(len(jobs), os.cpu_count() or 1))
    try:
        futures = [executor.submit(_run_branch, job) for job in jobs]
        if progress:
            from tqdm import tqdm
            for _ in tqdm(concurrent.futures.as_completed(futures), total=len(futures),
                          desc="bifurcation sweeps", unit="sweep"):
                pass
        return [f.result() for f in futures]
    finally:
        if own:
            executor.shutdown()


def regime_boundaries(branch: SweepBranch, jump_ratio: float = 1.5) -> dict:
    """Where the regimes change along a sweep [m/s], read in ascending airspeed.

    Returns ``lco_onset`` (first change from decay to an oscillation),
    ``jump`` (first speed whose cycle frequency exceeds ``jump_ratio``
    times that of the lowest oscillating speed: the low- to high-frequency
    limit cycle) and ``divergence`` (first change to
    divergent), each the midpoint between the two bracketing speeds [m/s],
    or None. For a "down" sweep these are where each regime was lost.
    :func:`regime_boundaries_ratio` gives them as the paper's ``U / U_f``.

    Parameters
    ----------
    branch : SweepBranch
        A sweep.
    jump_ratio : float
        Frequency ratio that marks the jump [-].
    """
    return _boundaries(branch, "U", jump_ratio)


def _boundaries(branch, coordinate: str, jump_ratio: float) -> dict:
    """:func:`regime_boundaries` as midpoints of ``branch.<coordinate>`` (``U`` [m/s] or ``U_ratio`` [-])."""
    if not isinstance(branch, SweepBranch):
        raise TypeError(f"branch must be a SweepBranch, got {type(branch).__name__}")
    order = np.argsort(branch.U, kind="stable")
    at, f = getattr(branch, coordinate)[order], branch.frequency_hz[order]
    reg = [branch.regimes[i] for i in order]
    out = {"lco_onset": None, "jump": None, "divergence": None}
    f_low = next((x for x in f if np.isfinite(x)), math.nan)
    for i in range(1, len(at)):
        mid = float(0.5 * (at[i - 1] + at[i]))
        if out["lco_onset"] is None and reg[i - 1] == "decay" and reg[i] in ("lco", "nonperiodic"):
            out["lco_onset"] = mid
        if out["jump"] is None and np.isfinite(f[i - 1]) and f[i] > jump_ratio * f_low:
            out["jump"] = mid
        if out["divergence"] is None and reg[i] == "divergent" and reg[i - 1] != "divergent":
            out["divergence"] = mid
    return out


def regime_boundaries_ratio(branch: SweepBranch, jump_ratio: float = 1.5) -> dict:
    """:func:`regime_boundaries` in the paper's coordinates, ``U / U_f`` [-] (``branch.U_f``), for plots,
    tables and JSON: the midpoints of the bracketing ratios :attr:`SweepBranch.U_ratio` (equal to the
    boundaries in m/s over ``U_f`` to rounding, and as short as the ratios the caller gave).

    Parameters
    ----------
    branch : SweepBranch
        A sweep.
    jump_ratio : float
        Frequency ratio that marks the jump [-].
    """
    return _boundaries(branch, "U_ratio", jump_ratio)
