"""Stability margins of a fixed flap controller in its loop: gain, phase, disk and delay margins, damping.

Flutter-suppression controllers are cleared on the loop broken at the
actuator command (MIL-F-9490D style: +-6 dB gain margin, 45 deg phase
margin) and on a floor of the closed-loop damping ratio. Per airspeed
:func:`loop_margins` gives, for the broken loop ``L`` of
:func:`aeroctl.sampled.broken_loop` (closed loop ``1 + L = 0``):

* gain margins in both directions: the loop with its gain scaled by ``k``
  stays stable on an interval ``k_lo < 1 < k_hi``; the ends are the points
  where the Nyquist curve crosses the real axis at ``-1/k``. Above the
  flutter speed the open loop is unstable, ``k_lo > 0`` and the margin is
  two-sided (gain reduction destabilises too);
* the phase margin (smallest rotation of ``L`` at a unit-gain crossing
  that puts it on ``-1``) and the delay margin: estimated as the smallest
  ``(phase lag to -1) / omega`` over the crossings, then found exactly on
  the loop resampled with the extra delay (:func:`delay_margin`);
* symmetric disk margins (``control.disk_margins``, skew 0);
* the closed-loop poles, their smallest damping ratio, and stability with
  the flap spring lost (``flap_stiffness = 0``, freeplay inside its gap).

The tables over airspeed, the damping-floor stable ranges and the
requirement check are in :mod:`aeroctl.clearance`.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.optimize

from aeroctl._validate import check_positive
from aeroctl.flap_controller import FlapController
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import (
    broken_loop,
    closed_loop_matrix,
    closed_loop_poles,
    damping_ratios,
    is_stable,
    resolve_loop,
)

__all__ = ["loop_margins", "siso_margins", "delay_margin", "min_damping"]

_N_OMEGA = 2000


def _omega_grid(L: control.StateSpace) -> np.ndarray:
    """Frequencies [rad/s]: a log grid to the Nyquist frequency (or 1e5 rad/s) plus the pole frequencies."""
    top = math.pi / L.dt if L.isdtime(strict=True) else 1e5
    poles = np.linalg.eigvals(L.A)
    if L.isdtime(strict=True):
        poles = np.log(poles[np.abs(poles) > 1e-300].astype(complex)) / L.dt
    w_p = np.abs(poles.imag)
    w = np.concatenate([np.logspace(-2, math.log10(top), _N_OMEGA), w_p[(w_p > 1e-2) & (w_p < top)]])
    w = np.unique(np.clip(w, 1e-2, top))
    return w


class _Response:
    """Exact frequency response of a SISO state-space loop at any frequency (one linear solve each)."""

    def __init__(self, L):
        self.A, self.b, self.c = L.A, L.B[:, 0], L.C[0]
        self.dt = L.dt if L.isdtime(strict=True) else 0.0
        self.I = np.eye(L.nstates)

    def __call__(self, w: float) -> complex:
        z = np.exp(1j * w * self.dt) if self.dt else 1j * w
        return complex(self.c @ np.linalg.solve(z * self.I - self.A, self.b))

    def grid(self, w) -> np.ndarray:
        """``L`` on an array of frequencies [rad/s]: modal sum, or one solve per point if ``A`` is near-defective."""
        z = np.exp(1j * np.asarray(w) * self.dt) if self.dt else 1j * np.asarray(w)
        lam, V = np.linalg.eig(self.A)
        if np.linalg.cond(V) < 1e8:
            r = (self.c @ V) * np.linalg.solve(V, self.b)  # residues
            return (r[None, :] / (z[:, None] - lam[None, :])).sum(axis=1)
        return np.array([complex(self.c @ np.linalg.solve(x * self.I - self.A, self.b)) for x in z])



def _crossings(f, w, values):
    """Roots of the real function ``f`` between sign changes of ``values`` on ``w`` (Brent)."""
    out = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        if f(w[i]) * f(w[i + 1]) < 0:  # the grid response and the exact one agree on the sign change
            out.append(scipy.optimize.brentq(f, w[i], w[i + 1], xtol=1e-10 * w[i + 1]))
    return out


def loop_margins(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                 loop: DigitalLoop | None = None) -> dict:
    """Stability margins and damping of the loop at ``U`` [m/s] (see the module docstring).

    Parameters
    ----------
    controller : FlapController
        Fixed controller (discrete, or continuous: sampled at the loop's ``Ts``).
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's, else :class:`~aeroctl.loop.DigitalLoop`).

    Returns
    -------
    dict
        ``U_m_s``, ``stable``, ``spectral_radius`` (sampled) or
        ``spectral_abscissa_1_s`` (continuous), ``min_damping_ratio``,
        ``gain_margin_up_dB``, ``gain_margin_down_dB`` (inf when the gain can
        go to zero), ``gain_margin_dB`` (the smaller), ``phase_margin_deg``,
        ``delay_margin_s`` (exact, :func:`delay_margin`; the phase estimate
        for ``Ts = 0``), ``delay_margin_phase_s`` (phase lag / crossover),
        ``disk_margin``, ``disk_gain_margin_dB``, ``disk_phase_margin_deg``,
        ``crossover_rad_s`` (unit-gain crossings). Margins are 0 when the
        nominal loop is unstable.
    """
    U = check_positive("U", U)
    loop = resolve_loop(controller, loop)
    poles = closed_loop_poles(controller, U, model, loop)
    zeta = damping_ratios(poles, loop.Ts)
    out = {"U_m_s": U, "stable": is_stable(poles, loop.Ts), "min_damping_ratio": float(zeta.min())}
    if loop.Ts > 0:
        out["spectral_radius"] = float(np.abs(poles).max())
    else:
        out["spectral_abscissa_1_s"] = float(poles.real.max())
    if out["stable"]:
        out.update(siso_margins(broken_loop(controller, U, model, loop)))
        out["delay_margin_phase_s"] = out["delay_margin_s"]
        if loop.Ts > 0:
            out["delay_margin_s"] = delay_margin(controller, U, model, loop, out["delay_margin_phase_s"])
    else:
        out.update({key: 0.0 for key in _MARGIN_KEYS}, crossover_rad_s=[], delay_margin_phase_s=0.0)
    return out


def delay_margin(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                 loop: DigitalLoop | None = None, estimate: float | None = None) -> float:
    """Smallest extra command delay [s] that destabilises the sampled loop at ``U`` [m/s], exactly.

    A fractional delay is not a pure phase lag of the sampled loop (it
    splits each hold interval), so the phase-margin estimate ``PM /
    omega_c`` can be optimistic. Here the plant is resampled with the extra
    delay (:meth:`aeroctl.loop.DigitalLoop.discretize`, ``extra_delay``) on
    a grid of half a sample up to 1.5 times ``estimate`` (at least 4
    samples), and the first loss of stability is refined by Brent's method
    (to 1e-4 samples).

    Parameters
    ----------
    controller : FlapController
        Fixed controller, stable in the nominal loop.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Sampled loop (default: the controller's).
    estimate : float, optional
        Phase-margin estimate [s] (sets the search range; inf: no crossover,
        the delay margin is infinite).

    Returns
    -------
    float
        Delay margin [s]; inf if none is found in the searched range.
    """
    loop = resolve_loop(controller, loop)
    if loop.is_continuous:
        raise ValueError("delay_margin resamples a sampled loop; give a loop with Ts > 0")
    if estimate is not None and not math.isfinite(estimate):
        return math.inf

    def excess(tau):
        return float(np.abs(np.linalg.eigvals(closed_loop_matrix(controller, U, model, loop, tau))).max()) - 1.0

    top = max(1.5 * (estimate or 0.0), 4 * loop.Ts)
    grid = np.arange(0.0, top + loop.Ts / 4, loop.Ts / 2)
    prev = excess(0.0)
    if prev >= 0:
        return 0.0
    for a, b in zip(grid[:-1], grid[1:]):
        cur = excess(b)
        if cur >= 0:
            return float(scipy.optimize.brentq(excess, a, b, xtol=1e-4 * loop.Ts))
    return math.inf


_MARGIN_KEYS = ("gain_margin_up_dB", "gain_margin_down_dB", "gain_margin_dB", "phase_margin_deg", "delay_margin_s",
                "disk_margin", "disk_gain_margin_dB", "disk_phase_margin_deg")


def _disk_margins(L, w, Lw):
    """``control.disk_margins`` (skew 0) on a coarse grid, then on a fine grid around its worst frequency.

    The balanced sensitivity ``|S - 1/2| = |1 - L| / (2 |1 + L|)`` picks the grid points.
    """
    bad = np.abs(1 - Lw) / np.maximum(2 * np.abs(1 + Lw), 1e-300)
    coarse = w[np.unique(np.linspace(0, len(w) - 1, 200).astype(int))]
    i = int(np.argmax(bad))
    fine = np.linspace(w[max(i - 2, 0)], w[min(i + 2, len(w) - 1)], 100)
    with np.errstate(divide="ignore", invalid="ignore"):
        return control.disk_margins(L, np.unique(np.concatenate([coarse, fine])), skew=0.0)


def siso_margins(L: control.StateSpace) -> dict:
    """Margins of a SISO loop ``L`` whose closed loop ``1 + L = 0`` is stable (see the module docstring).

    Parameters
    ----------
    L : control.StateSpace
        Loop transfer function, continuous or discrete, strictly proper.

    Returns
    -------
    dict
        ``gain_margin_up_dB``, ``gain_margin_down_dB`` (inf when the gain can
        go to zero), ``gain_margin_dB`` (the smaller), ``phase_margin_deg``,
        ``delay_margin_s`` [s], ``disk_margin`` [-], ``disk_gain_margin_dB``,
        ``disk_phase_margin_deg``, ``crossover_rad_s`` (unit-gain crossings [rad/s]).
    """
    if not isinstance(L, control.StateSpace) or L.ninputs != 1 or L.noutputs != 1:
        raise TypeError("L must be a SISO control.StateSpace")
    f = _Response(L)
    w = _omega_grid(L)
    Lw = f.grid(w)
    # gain margins: real-axis crossings L = -1/k (and the ends of the frequency axis, where L is real)
    w_real = _crossings(lambda x: f(x).imag, w, Lw.imag)
    ends = [0.0] + ([math.pi / L.dt] if L.isdtime(strict=True) else [])
    re = np.array([f(x).real for x in ends + w_real])
    k = -1.0 / re[re < 0]
    k_hi = k[k > 1].min(initial=math.inf)
    k_lo = k[k < 1].max(initial=0.0)
    # unit-gain crossings: phase margin and delay margin
    w_c = _crossings(lambda x: abs(f(x)) - 1.0, w, np.abs(Lw) - 1.0)
    lag = [((np.angle(f(x)) + math.pi) % (2 * math.pi), x) for x in w_c]
    pm = min((min(a, 2 * math.pi - a) for a, _ in lag), default=math.pi)
    dm = min((a / x for a, x in lag if a > 0), default=math.inf)
    DM, DGM, DPM = _disk_margins(L, w, Lw)
    up, down = 20 * math.log10(k_hi), (-20 * math.log10(k_lo) if k_lo > 0 else math.inf)
    return {"gain_margin_up_dB": up, "gain_margin_down_dB": down, "gain_margin_dB": min(up, down),
            "phase_margin_deg": math.degrees(pm), "delay_margin_s": float(dm), "disk_margin": float(DM),
            "disk_gain_margin_dB": float(DGM), "disk_phase_margin_deg": float(DPM),
            "crossover_rad_s": [float(x) for x in w_c]}


def min_damping(controller: FlapController, U: float, model: AeroelasticModel | None = None,
                loop: DigitalLoop | None = None) -> float:
    """Smallest closed-loop damping ratio at ``U`` [m/s] [-] (negative when unstable).

    Parameters
    ----------
    controller : FlapController
        Fixed controller.
    U : float
        Airspeed [m/s].
    model : AeroelasticModel, optional
        Plant (default: the controller's model).
    loop : DigitalLoop, optional
        Loop (default: the controller's).
    """
    loop = resolve_loop(controller, loop)
    return float(damping_ratios(closed_loop_poles(controller, check_positive("U", U), model, loop), loop.Ts).min())
