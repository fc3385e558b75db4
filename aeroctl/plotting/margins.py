"""Clearance figures: margins vs airspeed with the requirement lines; Bode and Nyquist of the broken loop.

The functions draw what they are given (:func:`aeroctl.clearance.clearance`
rows, frequency responses computed by the caller); they compute nothing.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from aeroctl.plotting._style import finish, outside_legend

__all__ = ["plot_margins", "plot_broken_loop"]


def _finite(values, cap):
    return np.array([min(v, cap) if math.isfinite(v) else cap for v in values])


def plot_margins(rows, U_f: float, requirements: dict, path=None, title: str = ""):
    """Gain, phase, disk and delay margins and the smallest damping ratio vs ``U / U_f``.

    Parameters
    ----------
    rows : list of dict
        :func:`aeroctl.margins.loop_margins` rows (with ``U_m_s``).
    U_f : float
        Open-loop flutter speed the axis is scaled by [m/s].
    requirements : dict
        :data:`aeroctl.margins.REQUIREMENTS` (drawn as dashed lines).
    path : str, optional
        File to save to.
    title : str
        Figure title.
    """
    r = np.array([row["U_m_s"] for row in rows]) / U_f
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), layout="constrained", sharex=True)
    cap = 30.0
    ax[0, 0].plot(r, _finite([row["gain_margin_up_dB"] for row in rows], cap), "o-", ms=3, label="gain increase")
    ax[0, 0].plot(r, _finite([row["gain_margin_down_dB"] for row in rows], cap), "s-", ms=3,
                  label="gain reduction (capped at 30 dB = none)")
    ax[0, 0].plot(r, [row["disk_gain_margin_dB"] for row in rows], "^-", ms=3, label="disk gain margin")
    ax[0, 0].axhline(requirements["gain_margin_dB"], color="k", ls="--", lw=1, label="requirement")
    ax[0, 0].axhline(requirements["disk_gain_margin_dB"], color="grey", ls=":", lw=1, label="disk requirement")
    ax[0, 0].set(ylabel="gain margin [dB]", ylim=(0, cap + 2))
    ax[0, 1].plot(r, [row["phase_margin_deg"] for row in rows], "o-", ms=3, label="phase margin")
    ax[0, 1].plot(r, [row["disk_phase_margin_deg"] for row in rows], "^-", ms=3, label="disk phase margin")
    ax[0, 1].axhline(requirements["phase_margin_deg"], color="k", ls="--", lw=1)
    ax[0, 1].axhline(requirements["phase_margin_floor_deg"], color="k", ls="-.", lw=1, label="floor (everywhere)")
    ax[0, 1].axhline(requirements["disk_phase_margin_deg"], color="grey", ls=":", lw=1)
    ax[0, 1].set(ylabel="phase margin [deg]", ylim=(0, 90))
    ax[1, 0].plot(r, [1e3 * min(row["delay_margin_s"], 0.05) for row in rows], "o-", ms=3, label="delay margin")
    ax[1, 0].axhline(1e3 * requirements["delay_margin_s"], color="k", ls="--", lw=1)
    ax[1, 0].set(xlabel="U / U_f", ylabel="delay margin [ms]", ylim=(0, None))
    ax[1, 1].plot(r, [100 * row["min_damping_ratio"] for row in rows], "o-", ms=3, label="smallest damping ratio")
    ax[1, 1].axhline(100 * requirements["min_damping_ratio"], color="k", ls="--", lw=1)
    ax[1, 1].axhline(0.0, color="r", lw=0.8)
    bad = [x for x, row in zip(r, rows) if not row.get("nu0_stable", True)]
    if bad:
        ax[1, 1].plot(bad, np.zeros(len(bad)), "rx", label="unstable with the flap spring lost")
    ax[1, 1].set(xlabel="U / U_f", ylabel="damping ratio [%]")
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title or "clearance of the loop broken at the hinge-moment command")
    outside_legend(fig, *ax.flat, ncol=4)
    return finish(fig, path)


def plot_broken_loop(responses: dict, path=None, title: str = ""):
    """Bode magnitude and phase and the Nyquist curve of the broken loop at chosen airspeeds.

    Parameters
    ----------
    responses : dict
        ``{label: (omega [rad/s], L(j omega) complex array)}``.
    path : str, optional
        File to save to.
    title : str
        Figure title.
    """
    fig = plt.figure(figsize=(12, 5.5), layout="constrained")
    gs = fig.add_gridspec(2, 2)
    mag, ph, nyq = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[:, 1])
    for label, (w, L) in responses.items():
        L = np.asarray(L)
        mag.semilogx(w, 20 * np.log10(np.abs(L)), label=label)
        ph.semilogx(w, np.degrees(np.unwrap(np.angle(L))))
        nyq.plot(L.real, L.imag)
    mag.axhline(0, color="k", lw=0.8)
    mag.set(ylabel="|L| [dB]")
    ph.set(xlabel="omega [rad/s]", ylabel="phase of L [deg]")
    t = np.linspace(0, 2 * np.pi, 200)
    nyq.plot(np.cos(t), np.sin(t), color="grey", lw=0.8, ls=":", label="unit circle")
    nyq.plot([-1], [0], "k+", ms=12, mew=2, label="-1")
    nyq.set(xlim=(-3, 2), ylim=(-2.5, 2.5), xlabel="Re L", ylabel="Im L", aspect="equal", title="Nyquist")
    for a in (mag, ph, nyq):
        a.grid(alpha=0.3)
    fig.suptitle(title or "loop broken at the hinge-moment command")
    outside_legend(fig, mag, nyq)
    return finish(fig, path)
