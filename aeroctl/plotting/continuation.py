"""Bifurcation diagram of continued limit-cycle branches (paper Figs. 9-10 style).

Draws what it is given: branch summaries in speed ratios (as in the JSON of
``aeroctl continuation``), stable stretches solid, unstable dashed, the
located bifurcations marked by type, optionally time-simulation sweep
points and the describing-function prediction on top.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from aeroctl.plotting._style import finish, outside_legend

__all__ = ["plot_continuation"]

_MARK = {"fold": ("o", "tab:red"), "period-doubling": ("s", "tab:purple"), "symmetry-breaking": ("D", "tab:purple"),
         "branch-point": ("X", "tab:brown"), "neimark-sacker": ("^", "tab:green"), "grazing": ("v", "tab:orange")}
_AMP_VIEW = 2.5  # largest beta_rms/delta shown [-]
_PANELS = (("rms_beta_over_delta", "$\\beta_{rms}/\\delta$ [-]"), ("frequency_hz", "frequency [Hz]"))


def _runs(stable):
    """Index slices of constant stability (each extended by one point so the line is continuous)."""
    stable = np.asarray(stable, dtype=bool)
    cuts = np.flatnonzero(np.diff(stable.astype(int))) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, stable.size]
    return [(slice(a, min(b + 1, stable.size)), bool(stable[a])) for a, b in zip(starts, ends)]


def plot_continuation(branches, bifurcations=(), sweeps=(), describing=None, title=None, path=None):
    """Amplitude and frequency of limit cycles against airspeed, with their stability.

    Parameters
    ----------
    branches : sequence of dict
        Each ``{"U_ratio", "rms_beta_over_delta", "frequency_hz", "stable"}``:
        arrays along the branch (``U_ratio`` = U / U_f [-], frequency [Hz]).
    bifurcations : sequence of dict
        Each ``{"type", "U_ratio", "rms_beta_over_delta", "frequency_hz"}``, and optionally ``"located"``
        (False: detected between two points, not refined; drawn hollow).
    sweeps : sequence of dict
        Time-simulation points, each ``{"label", "U_ratio", "rms_beta_over_delta", "frequency_hz"}``
        (NaN where the run found no cycle).
    describing : dict, optional
        Describing-function points ``{"U_ratio", "rms_beta_over_delta", "frequency_hz", "stable"}``.
    title : str, optional
        Figure title.
    path : str, optional
        File to save the figure to.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True, layout="constrained")
    for k, br in enumerate(branches):
        color = f"C{k}"
        U = np.asarray(br["U_ratio"], dtype=float)
        for ax, (key, _) in zip(axes, _PANELS):
            y = np.asarray(br[key], dtype=float)
            for sl, stable in _runs(br["stable"]):
                ax.plot(U[sl], y[sl], color=color, lw=1.6 if stable else 1.0, ls="-" if stable else "--",
                        label=f"branch {k + 1}, {'stable' if stable else 'unstable'}")
    for b in bifurcations:
        marker, color = _MARK.get(b["type"], ("*", "k"))
        refined = b.get("located", True)
        for ax, (key, _) in zip(axes, _PANELS):
            ax.plot([b["U_ratio"]], [b[key]], marker=marker, color=color, ls="none", ms=7,
                    mec="k" if refined else color, mew=0.6 if refined else 1.2, mfc=color if refined else "none",
                    label=b["type"] if refined else f"{b['type']} (detected, not located)")
    for k, sw in enumerate(sweeps):
        for ax, (key, _) in zip(axes, _PANELS):
            ax.plot(sw["U_ratio"], sw[key], ls="none", marker="o+"[k % 2], ms=5, mfc="none", color="0.35",
                    label=f"simulation: {sw['label']}")
    if describing is not None:
        st = np.asarray(describing["stable"], dtype=bool)
        U = np.asarray(describing["U_ratio"], dtype=float)
        for ax, (key, _) in zip(axes, _PANELS):
            y = np.asarray(describing[key], dtype=float)
            ax.plot(U[st], y[st], ls="none", marker=".", ms=3, color="tab:cyan",
                    label="describing function, stable")
            ax.plot(U[~st], y[~st], ls="none", marker=".", ms=2, color="tab:pink",
                    label="describing function, unstable")
    amp = [a for br in branches for a in np.asarray(br["rms_beta_over_delta"], dtype=float) if np.isfinite(a)]
    if amp:  # the cycles near U_f grow without bound: show the range where the branches live
        axes[0].set_ylim(0.0, 1.15 * min(max(amp), _AMP_VIEW))
    for ax, (_, ylabel) in zip(axes, _PANELS):
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("$U/U_f$ [-]")
    if title:
        axes[0].set_title(title)
    outside_legend(fig, *axes, ncol=3)
    return finish(fig, path)
