"""Limit-cycle analysis of the freeplay plant: metrics, regimes, Floquet
multipliers and path-following speed sweeps (paper Figs. 5-10).

The Poincare section is the upward crossing of the flap angle through its
mean over the analysed window, ``beta = beta_mean, beta_dot > 0``; one
*cycle* is the time between two successive crossings. Amplitudes are RMS
values over whole cycles, as in the paper ("rms calculations over one cycle
of the steady-state time histories"), normalised for the bifurcation
diagrams by the half-gap ``delta`` (and by the semichord ``b`` for plunge).
"""

from __future__ import annotations

import concurrent.futures
import math
import os
from dataclasses import dataclass, field

import numpy as np

from aeroctl._validate import check_choice, check_int, check_positive
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import IB, IBD, FreeplayHinge, FreeplayPlant, FreeplayResponse, edge_initial_state
from aeroctl.model import AeroelasticModel

__all__ = ["LcoMetrics", "SweepBranch", "REGIMES", "poincare_crossings", "cycle_rms", "analyze",
           "floquet_multipliers", "sweep", "bifurcation", "regime_boundaries"]

REGIMES = ("decay", "lco", "nonperiodic", "divergent")
DOF = {"h": (0, 3), "alpha": (1, 4), "beta": (IB, IBD)}  # signal -> (index, index of its rate)


@dataclass(frozen=True)
class LcoMetrics:
    """Steady-state description of one response.

    Attributes
    ----------
    regime : str  "decay", "lco", "nonperiodic" or "divergent".
    period_k : int  Period multiplicity of an LCO (1 = period-1), 0 otherwise.
    frequency_hz : float  Cycle frequency (Poincare crossings per second) [Hz], NaN if none.
    period_s : float  Full period ``period_k / frequency_hz`` of an LCO [s], NaN otherwise.
    rms : dict  RMS over whole cycles of h [m], alpha, beta [rad].
    peak : dict  Largest ``|value|`` in the analysed window [m, rad].
    mean : dict  Mean over the whole cycles [m, rad].
    n_cycles : int  Whole cycles in the analysed window.
    growth_rate : float  Slope of log(cycle amplitude of beta) [1/s].
    floquet : tuple  Nontrivial Floquet multipliers (largest first) if computed.
    """

    regime: str
    period_k: int
    frequency_hz: float
    period_s: float
    rms: dict
    peak: dict
    mean: dict
    n_cycles: int
    growth_rate: float
    floquet: tuple = field(default=())

    def normalised(self, delta: float, b: float) -> dict:
        """RMS amplitudes ``alpha/delta, beta/delta, h/(b delta)`` [-] (paper Fig. 9)."""
        return {"alpha": self.rms["alpha"] / delta, "beta": self.rms["beta"] / delta,
                "h": self.rms["h"] / (b * delta)}

    def as_dict(self) -> dict:
        """JSON-friendly summary (angles in rad, plunge in m)."""
        return {"regime": self.regime, "period_k": self.period_k, "frequency_hz": self.frequency_hz,
                "period_s": self.period_s, "rms": dict(self.rms), "peak": dict(self.peak),
                "mean": dict(self.mean), "n_cycles": self.n_cycles, "growth_rate": self.growth_rate,
                "floquet_abs": [abs(m) for m in self.floquet]}


def poincare_crossings(t, value, rate, level: float = 0.0) -> np.ndarray:
    """Times [s] of upward crossings of ``value`` through ``level`` (the Poincare section).

    Each crossing is located on the cubic Hermite interpolant of the sampled
    ``value`` and its exact derivative ``rate`` (both are states), so the
    times are accurate to O(dt^4).
    """
    t, v, d = (np.asarray(a, dtype=float) for a in (t, value, rate))
    g = v - level
    i = np.flatnonzero((g[:-1] < 0) & (g[1:] >= 0))
    h = t[i + 1] - t[i]
    a, b, g1, d1 = g[i], d[i] * h, g[i + 1], d[i + 1] * h
    c, e = -3 * a - 2 * b + 3 * g1 - d1, 2 * a + b - 2 * g1 + d1
    lo, hi = np.zeros(i.size), np.ones(i.size)
    for _ in range(60):  # bisection on [lo, hi] where p(lo) < 0 <= p(hi), all crossings at once
        s = 0.5 * (lo + hi)
        below = a + s * (b + s * (c + s * e)) < 0
        lo, hi = np.where(below, s, lo), np.where(below, hi, s)
    return t[i] + 0.5 * (lo + hi) * h


def _hermite(t, v, d, tq):
    """Cubic Hermite interpolant of samples ``v`` with exact derivatives ``d`` at times ``tq``."""
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    h = t[i + 1] - t[i]
    s = (tq - t[i]) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * v[i] + h10 * h * d[i] + h01 * v[i + 1] + h11 * h * d[i + 1]


def cycle_rms(t, value, rate, t_a: float, t_b: float) -> tuple[float, float]:
    """RMS and mean of a sampled signal over ``[t_a, t_b]`` [s].

    Corrected trapezoidal rule (fourth order) using the signal's exact rate,
    with the end values taken from the cubic Hermite interpolant.
    """
    t, v, d = (np.asarray(a, dtype=float) for a in (t, value, rate))
    inside = (t > t_a) & (t < t_b)
    ends = np.array([t_a, t_b])
    ve = _hermite(t, v, d, ends)
    de = np.gradient(np.array([_hermite(t, v, d, ends - 1e-7), _hermite(t, v, d, ends + 1e-7)]), axis=0)[0] / 1e-7
    tt = np.concatenate([[t_a], t[inside], [t_b]])
    vv = np.concatenate([[ve[0]], v[inside], [ve[1]]])
    dd = np.concatenate([[de[0]], d[inside], [de[1]]])
    h = np.diff(tt)
    span = t_b - t_a

    def integral(f, fp):
        return float(np.sum(h / 2 * (f[:-1] + f[1:]) + h * h / 12 * (fp[:-1] - fp[1:])))

    mean = integral(vv, dd) / span
    return math.sqrt(max(integral(vv * vv, 2 * vv * dd) / span, 0.0)), mean


def _cycle_features(t, x, crossings):
    """Per-cycle Poincare data: cycle duration and h, alpha at the section (Hermite, O(dt^4))."""
    dur = np.diff(crossings)
    h = _hermite(t, x[0], x[3], crossings[1:])
    a = _hermite(t, x[1], x[4], crossings[1:])
    return np.column_stack([dur, h, a])


def _cycle_amplitude(t, v, d, crossings):
    """Peak-to-peak of a signal in each cycle; extrema refined on the Hermite interpolant."""
    idx = np.searchsorted(t, crossings)
    n = len(crossings) - 1
    amp = np.full(n, np.nan)
    ext_idx = np.zeros((n, 2), dtype=int)
    ok = np.zeros(n, dtype=bool)
    for m, (i, j) in enumerate(zip(idx[:-1], idx[1:])):
        if j - i >= 2:
            seg = v[i:j]
            ext_idx[m] = (i + int(np.argmin(seg)), i + int(np.argmax(seg)))
            ok[m] = True
    if ok.any():  # one batched Hermite evaluation on 17 points around every extremum
        k = ext_idx[ok]
        left, right = t[np.maximum(k - 1, 0)], t[np.minimum(k + 1, len(t) - 1)]
        s = np.linspace(0.0, 1.0, 17)
        tq = left[..., None] + (right - left)[..., None] * s
        vals = _hermite(t, v, d, tq.ravel()).reshape(tq.shape)
        amp[ok] = vals[:, 1].max(axis=1) - vals[:, 0].min(axis=1)
    return amp


def _period_multiplicity(features, scale, rtol: float, k_max: int) -> int:
    """Smallest k with ``features[i + k] == features[i]`` to ``rtol * scale`` for all i, else 0."""
    n = len(features)
    for k in range(1, k_max + 1):
        if n < 2 * k + 2:
            break
        if (np.abs(features[k:] - features[:-k]) / scale).max() <= rtol:
            return k
    return 0


def analyze(response: FreeplayResponse, delta: float, t_transient: float | None = None,
            rtol: float = 2e-3, k_max: int = 8, decay_tol: float = 1e-3,
            plant: FreeplayPlant | None = None) -> LcoMetrics:
    """Classify a response and measure its steady state (paper Figs. 9, 10).

    Parameters
    ----------
    response : FreeplayResponse
        From :meth:`FreeplayPlant.simulate`.
    delta : float
        Half-gap [rad]: the amplitude scale for the decay test.
    t_transient : float, optional
        Time [s] discarded as transient (default: the first half of the record).
    rtol : float
        Tolerance for periodicity [-]: the Poincare data of each cycle
        (duration, h and alpha on the section) must repeat after ``period_k``
        cycles to ``rtol`` times the mean cycle duration / the peak |h| /
        the peak |alpha|.
    k_max : int
        Largest period multiplicity tested.
    decay_tol : float
        The motion has decayed when the flap's peak-to-peak swing in the
        window is below ``decay_tol * delta`` [-].
    plant : FreeplayPlant, optional
        If given, the Floquet multipliers of an LCO are computed.

    Returns
    -------
    LcoMetrics
        Regime: ``divergent`` (run stopped at its bound, or cycle amplitude
        growing by more than 1 % per cycle), ``decay`` (swing below
        ``decay_tol`` or shrinking by more than 1 % per cycle), ``lco``
        (per-cycle features repeat after ``period_k`` cycles) or
        ``nonperiodic``.
    """
    delta = check_positive("delta", delta)
    t, x = response.t, response.x
    if t_transient is None:
        t_transient = 0.5 * t[-1]
    if response.diverged or not np.all(np.isfinite(x)):
        return _empty("divergent", math.inf)
    sel = t >= t_transient
    tw, xw = t[sel], x[:, sel]
    swing = np.ptp(xw[IB]) if tw.size else 0.0
    if tw.size < 4 or swing < decay_tol * delta:
        return _empty("decay", -math.inf)
    level = float(xw[IB].mean())
    cr = poincare_crossings(tw, xw[IB], xw[IBD], level)
    if cr.size < 3:
        return _empty("decay" if swing < 0.1 * delta else "nonperiodic", 0.0)
    feats = _cycle_features(tw, xw, cr)
    amp = _cycle_amplitude(tw, xw[IB], xw[IBD], cr)
    growth = float(np.polyfit(cr[1:], np.log(amp), 1)[0]) if len(amp) > 2 else 0.0
    per_cycle = growth * float(np.mean(np.diff(cr)))
    if per_cycle > 0.01:
        return _empty("divergent", growth)
    if per_cycle < -0.01:
        return _empty("decay", growth)
    scale = np.array([np.mean(feats[:, 0]), np.abs(xw[0]).max(), np.abs(xw[1]).max()])
    k = _period_multiplicity(feats, np.where(scale > 0, scale, 1.0), rtol, k_max)
    n_cyc = (len(cr) - 1) // k * k if k else len(cr) - 1
    t_a, t_b = cr[0], cr[n_cyc]
    rms, mean = {}, {}
    for name, (i, j) in DOF.items():
        rms[name], mean[name] = cycle_rms(tw, xw[i], xw[j], t_a, t_b)
    freq = n_cyc / (t_b - t_a)
    floq = ()
    if k and plant is not None:
        floq = tuple(floquet_multipliers(plant, tw, xw, t_a, k / freq, level))
    return LcoMetrics(regime="lco" if k else "nonperiodic", period_k=k, frequency_hz=freq,
                      period_s=k / freq if k else math.nan, rms=rms,
                      peak={n: float(np.abs(xw[i]).max()) for n, (i, _) in DOF.items()},
                      mean=mean, n_cycles=n_cyc, growth_rate=growth, floquet=floq)


def _empty(regime, growth):
    zero = {n: 0.0 for n in DOF}
    return LcoMetrics(regime=regime, period_k=0, frequency_hz=math.nan, period_s=math.nan,
                      rms=dict(zero), peak=dict(zero), mean=dict(zero), n_cycles=0, growth_rate=growth)


def floquet_multipliers(plant: FreeplayPlant, t, x, t_cross: float, period_s: float,
                        level: float) -> np.ndarray:
    """Nontrivial Floquet multipliers of an LCO from the Poincare-map Jacobian.

    The state on the section ``beta = level`` at ``t_cross`` is propagated
    exactly from the preceding sample, the period is corrected by Newton's
    method so the orbit returns to the section, and the monodromy matrix
    ``Phi`` (product of the regions' matrix exponentials; the saltation
    matrices are the identity because the hinge law is continuous) is
    projected on the section: ``DP = (I - f n^T / (n^T f)) Phi`` with
    ``n = e_beta`` and ``f`` the vector field. ``DP`` has one zero eigenvalue
    (the flow direction); the others are returned, largest modulus first.
    The LCO is stable when all have modulus < 1.
    """
    period_s = check_positive("period_s", period_s)
    i = int(np.searchsorted(t, t_cross)) - 1
    x0, _ = plant.transition(x[:, i], t_cross - t[i]) if t_cross > t[i] else (x[:, i], None)
    T = period_s
    for _ in range(8):  # return to the section
        xT, Phi = plant.transition(x0, T)
        dT = -(xT[IB] - level) / plant.rhs(xT)[IB]
        T += dT
        if abs(dT) < 1e-13 * T:
            break
    xT, Phi = plant.transition(x0, T)
    f = plant.rhs(xT)
    n = np.zeros(plant.n)
    n[IB] = 1.0
    DP = (np.eye(plant.n) - np.outer(f, n) / f[IB]) @ Phi
    mu = np.linalg.eigvals(DP)
    mu = np.delete(mu, np.argmin(np.abs(mu)))
    return mu[np.argsort(-np.abs(mu))]


@dataclass(frozen=True)
class SweepBranch:
    """One path-following sweep in airspeed.

    Attributes
    ----------
    gap_deg : float  Half-gap [deg].
    direction : str  "up" or "down".
    U_f : float  Linear flutter speed of the model (flap spring engaged) [m/s].
    U_ratio : ndarray  Airspeeds ``U / U_f`` in the order run [-].
    metrics : list of LcoMetrics  One per speed.
    """

    gap_deg: float
    direction: str
    U_f: float
    U_ratio: np.ndarray
    metrics: list

    @property
    def regimes(self) -> list:
        """Regime at each speed."""
        return [m.regime for m in self.metrics]

    def normalised(self, b: float) -> dict:
        """``{"alpha", "beta", "h"}`` arrays of RMS / delta (h also / b) [-] (Fig. 9)."""
        d = math.radians(self.gap_deg)
        rows = [m.normalised(d, b) for m in self.metrics]
        return {k: np.array([r[k] for r in rows]) for k in ("alpha", "beta", "h")}

    @property
    def frequency_hz(self) -> np.ndarray:
        """Cycle frequency at each speed [Hz] (NaN when there is no cycle) (Fig. 10)."""
        return np.array([m.frequency_hz for m in self.metrics])

    def as_dict(self, b: float) -> dict:
        """JSON-friendly summary."""
        return {"gap_deg": self.gap_deg, "direction": self.direction, "U_f_m_s": self.U_f,
                "U_ratio": self.U_ratio.tolist(), "regime": self.regimes,
                "period_k": [m.period_k for m in self.metrics],
                "frequency_hz": self.frequency_hz.tolist(),
                "rms_normalised": {k: v.tolist() for k, v in self.normalised(b).items()}}


def sweep(model: AeroelasticModel, gap_deg: float, U_ratios, direction: str = "up",
          U_f: float | None = None, t_transient: float = 20.0, t_record: float = 20.0,
          dt_out: float = 5e-3, edge: str = "upper", max_extend: int = 2,
          progress: bool = False) -> SweepBranch:
    """Path-following sweep in airspeed for a symmetric gap (paper Fig. 9).

    The first speed starts from the flap at rest at one edge of the gap
    (:func:`edge_initial_state`); each later speed starts from the end state
    of the previous one, so "up" and "down" sweeps expose hysteresis. After a
    decayed or divergent run the edge initial condition is used again (the
    flap resting against the stop, as in the experiment).

    Parameters
    ----------
    model : AeroelasticModel
        Any kind; its flap spring is replaced by the freeplay law.
    gap_deg : float
        Half-gap ``delta`` [deg], > 0.
    U_ratios : sequence of float
        Airspeeds ``U / U_f`` [-]; run in ascending ("up") or descending
        ("down") order.
    U_f : float, optional
        Linear flutter speed [m/s] (default: computed for the model).
    t_transient, t_record : float
        Simulated time discarded as transient and analysed [s].
    dt_out : float
        Output interval [s].
    edge : {"upper", "lower"}
        Edge of the gap the flap starts from.
    max_extend : int
        A run still "nonperiodic" after ``t_transient + t_record`` is
        continued up to this many times by ``2 t_record`` (slow transients).
    progress : bool
        Show a tqdm bar over the speeds.
    """
    max_extend = check_int("max_extend", max_extend, 0)
    gap_deg = check_positive("gap_deg", gap_deg)
    check_choice("direction", direction, ("up", "down"))
    ratios = np.array(sorted(float(check_positive("U_ratio", r)) for r in U_ratios))
    if ratios.size == 0:
        raise ValueError("U_ratios must not be empty")
    if direction == "down":
        ratios = ratios[::-1]
    U_f = flutter_speed(model).speed_m_s if U_f is None else check_positive("U_f", U_f)
    hinge = FreeplayHinge.from_deg(gap_deg)
    delta = hinge.half_width
    x_edge = edge_initial_state(model, hinge, edge)
    x0, out = x_edge, []
    it = ratios
    if progress:
        from tqdm import tqdm
        it = tqdm(ratios, desc=f"gap {gap_deg:g} deg {direction}", unit="speed", leave=False)
    for ratio in it:
        plant = FreeplayPlant(model, ratio * U_f, hinge)
        res = plant.simulate(x0, t_transient + t_record, dt_out, beta_bound=100 * delta)
        met = analyze(res, delta, t_transient)
        for _ in range(max_extend):  # slow transients: keep going from where the run ended
            if met.regime != "nonperiodic":
                break
            res = plant.simulate(res.final_state, 2 * t_record, dt_out, beta_bound=100 * delta)
            met = analyze(res, delta, t_record)
        out.append(met)
        x0 = x_edge if met.regime in ("decay", "divergent") else res.final_state
    return SweepBranch(gap_deg=gap_deg, direction=direction, U_f=U_f, U_ratio=ratios, metrics=out)


def _run_branch(kwargs):
    return sweep(**kwargs)


def bifurcation(model: AeroelasticModel, gaps_deg, U_ratios, directions=("up", "down"),
                executor: concurrent.futures.Executor | None = None, progress: bool = False,
                **sweep_options) -> list:
    """Bifurcation diagrams: one :func:`sweep` per gap and direction (paper Figs. 9, 10).

    The independent sweeps are submitted to ``executor`` (any
    ``concurrent.futures.Executor``: a Dask or Ray cluster's executor works
    unchanged); by default a local process pool with one worker per core.
    ``progress`` shows a tqdm bar of finished sweeps. Returns the branches
    in the order ``[(gap, direction) for gap in gaps_deg for direction in directions]``.
    """
    gaps = [check_positive("gap_deg", g) for g in gaps_deg]
    for d in directions:
        check_choice("direction", d, ("up", "down"))
    if not gaps or not directions:
        raise ValueError("need at least one gap and one direction")
    U_f = sweep_options.pop("U_f", None) or flutter_speed(model).speed_m_s
    jobs = [dict(model=model, gap_deg=g, U_ratios=list(U_ratios), direction=d, U_f=U_f, **sweep_options)
            for g in gaps for d in directions]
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
    """Where the regimes change along a sweep [U/U_f], read in ascending airspeed.

    Returns ``lco_onset`` (first change from decay to an oscillation),
    ``jump`` (first speed whose cycle frequency exceeds ``jump_ratio``
    times that of the lowest oscillating speed: the low- to high-frequency
    limit cycle) and ``divergence`` (first change to
    divergent), each the midpoint between the two bracketing speeds, or
    None. For a "down" sweep these are where each regime was lost.
    """
    order = np.argsort(branch.U_ratio)
    r, f = branch.U_ratio[order], branch.frequency_hz[order]
    reg = [branch.regimes[i] for i in order]
    out = {"lco_onset": None, "jump": None, "divergence": None}
    f_low = next((x for x in f if np.isfinite(x)), math.nan)
    for i in range(1, len(r)):
        mid = float(0.5 * (r[i - 1] + r[i]))
        if out["lco_onset"] is None and reg[i - 1] == "decay" and reg[i] in ("lco", "nonperiodic"):
            out["lco_onset"] = mid
        if out["jump"] is None and np.isfinite(f[i - 1]) and f[i] > jump_ratio * f_low:
            out["jump"] = mid
        if out["divergence"] is None and reg[i] == "divergent" and reg[i - 1] != "divergent":
            out["divergence"] = mid
    return out
