"""Figure of a closed-loop NMPC run on the freeplay plant."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_nmpc_run(run, hinge, path=None, title=None):
    """Flap angle, pitch, plunge and hinge moment against time; controller switch-on marked."""
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    data = [(np.degrees(run.x[:, 2]), "beta [deg]"), (np.degrees(run.x[:, 1]), "alpha [deg]"),
            (1e3 * run.x[:, 0], "h [mm]"), (run.u, "hinge moment [N m/m]")]
    for ax, (y, label) in zip(axes, data):
        ax.plot(run.t, y, lw=0.9)
        ax.set_ylabel(label)
        ax.axvline(run.t_on, color="k", ls=":", lw=0.8)
    for edge in (hinge.delta_lo, hinge.delta_hi):
        axes[0].axhline(np.degrees(edge), color="0.6", lw=0.6)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title or "NMPC on the freeplay plant")
    if path:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return fig
