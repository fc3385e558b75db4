"""Figures of the freeplay analysis: time histories (paper Figs. 5-8), LCO
amplitudes (Fig. 9) and frequencies (Fig. 10) against ``U / U_f``."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_PANELS = (("alpha", "torsion $\\alpha$ [deg]"), ("beta", "flap $\\beta$ [deg]"), ("h", "plunge $h$ [mm]"))
_SCALE = {"alpha": 180 / math.pi, "beta": 180 / math.pi, "h": 1e3}


def _save(fig, path):
    if path:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return fig


def plot_time_histories(responses: dict, gap_deg: float | None = None, t_window=None,
                        path=None, title=None):
    """Paper Figs. 5-8: a) torsion, b) flap rotation, c) plunge against time.

    ``responses`` maps a label to a :class:`aeroctl.freeplay.FreeplayResponse`;
    ``t_window = (t0, t1)`` [s] restricts the plotted time; the gap edges
    ``+/- gap_deg`` are drawn on the flap panel.
    """
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for label, res in responses.items():
        sel = slice(None) if t_window is None else (res.t >= t_window[0]) & (res.t <= t_window[1])
        for ax, (name, _) in zip(axes, _PANELS):
            ax.plot(res.t[sel], res[name][sel] * _SCALE[name], lw=1, label=label)
    for ax, (_, ylabel) in zip(axes, _PANELS):
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if gap_deg:
        for s in (-1, 1):
            axes[1].axhline(s * gap_deg, color="k", lw=0.6, ls=":")
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="upper right", fontsize=8)
    if title:
        axes[0].set_title(title)
    return _save(fig, path)


def plot_bifurcation(branches, b: float, path=None, title=None):
    """Paper Fig. 9: RMS amplitudes ``alpha/delta``, ``beta/delta``, ``h/(b delta)`` vs ``U/U_f``.

    ``branches`` are :class:`aeroctl.lco.SweepBranch` (filled markers: up
    sweeps, open: down sweeps); divergent points are drawn at the top as ``^``.
    """
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    markers = ["s", "o", "D", "v", "P", "X"]
    gaps = sorted({br.gap_deg for br in branches})
    for br in branches:
        amp = br.normalised(b)
        mk = markers[gaps.index(br.gap_deg) % len(markers)]
        face = None if br.direction == "up" else "none"
        color = f"C{gaps.index(br.gap_deg)}"
        for ax, (name, _) in zip(axes, _PANELS):
            ok = np.array([r in ("lco", "nonperiodic") for r in br.regimes])
            ax.plot(br.U_ratio[ok], amp[name][ok], mk, ms=4, color=color, mfc=face,
                    label=f"gap {br.gap_deg:g} deg, {br.direction}")
            div = np.array([r == "divergent" for r in br.regimes])
            if div.any():
                ax.plot(br.U_ratio[div], np.full(div.sum(), np.nanmax(amp[name][ok]) * 1.1 if ok.any() else 1),
                        "^", ms=4, color=color, mfc=face)
    labels = ("$\\alpha_{rms}/\\delta$", "$\\beta_{rms}/\\delta$", "$h_{rms}/(b\\delta)$")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("$U/U_f$")
    axes[0].legend(fontsize=7, ncol=2)
    if title:
        axes[0].set_title(title)
    return _save(fig, path)


def plot_frequency(branches, path=None, title=None):
    """Paper Fig. 10: LCO (cycle) frequency [Hz] against ``U/U_f``."""
    fig, ax = plt.subplots(figsize=(7, 4))
    gaps = sorted({br.gap_deg for br in branches})
    for br in branches:
        color = f"C{gaps.index(br.gap_deg)}"
        face = None if br.direction == "up" else "none"
        ax.plot(br.U_ratio, br.frequency_hz, "s", ms=4, color=color, mfc=face,
                label=f"gap {br.gap_deg:g} deg, {br.direction}")
    ax.set_xlabel("$U/U_f$")
    ax.set_ylabel("LCO frequency [Hz]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    if title:
        ax.set_title(title)
    return _save(fig, path)
