"""Figures of the flutter-suppression toolkit (nothing imports this module).

Every function draws on new matplotlib axes, optionally saves to ``path``
and returns the figure.
"""

from __future__ import annotations

import control
import matplotlib.pyplot as plt
import numpy as np

from aeroctl.lti import to_statespace

__all__ = ["plot_reduction", "plot_freeplay_run", "plot_root_locus", "plot_airspeed_locus", "plot_stiffness_map"]


def _finish(fig, path):
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig


def plot_reduction(model, U: float, comparison: dict, path=None):
    """Hankel values, error norms vs order and hinge-moment -> alpha responses (full, BT, ROM).

    Parameters
    ----------
    model : AeroelasticModel
    U : float
        Airspeed [m/s].
    comparison : dict
        Output of :func:`aeroctl.reduction.compare_reductions`.
    path : str, optional
        File to save to.
    """
    from aeroctl.reduction import balanced_truncation, io_system

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    hsv = np.asarray(comparison["hankel_values"])
    ax[0].semilogy(np.arange(1, len(hsv) + 1), hsv, "o-")
    ax[0].set(xlabel="index", ylabel="Hankel singular value (stable part)", title=f"U = {U:g} m/s")
    rows = comparison["rows"]
    r = [row["order"] for row in rows]
    ax[1].semilogy(r, [row["bt_error"] for row in rows], "o-", label="balanced truncation")
    ax[1].semilogy(r, [max(row["bt_bound"], 1e-16) for row in rows], "k--", label="2 sum discarded HSV")
    for key, lab in (("rom_error", "eigenmode ROM"), ("rom_sc_error", "ROM + static corr.")):
        pts = [(row["order"], row[key]) for row in rows if row[key] is not None]
        if pts:
            ax[1].semilogy(*zip(*pts), "s-", label=lab)
    ax[1].set(xlabel="number of states", ylabel="||G - G_r||_inf", title="error norm")
    ax[1].legend(fontsize=8)
    G = io_system(model, U)
    w = np.logspace(0, 3.5, 400)
    mag = lambda S: np.abs(S(1j * w)[1, 0])  # noqa: E731 - hinge_moment -> alpha
    ax[2].loglog(w, mag(G), "k", lw=2, label="Peters N=10")
    r_mid = next((o for o in (8, 10) if o in r), r[len(r) // 2])
    ax[2].loglog(w, mag(balanced_truncation(G, r_mid).system), "--", label=f"BT r={r_mid}")
    if r_mid - 6 in model.valid_M:
        ax[2].loglog(w, mag(io_system(model.with_(kind="rom", M=r_mid - 6), U)), ":", label=f"ROM M={r_mid - 6}")
    ax[2].set(xlabel="omega [rad/s]", ylabel="|alpha / hinge moment| [rad/(N m/m)]")
    ax[2].legend(fontsize=8)
    return _finish(fig, path)


def plot_freeplay_run(run, path=None, title=""):
    """Time histories of a :class:`aeroctl.closedloop.FreeplayRun`: beta, alpha, h, hinge moment."""
    fig, ax = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for a, y, lab in ((ax[0], run.beta_deg, "beta [deg]"), (ax[1], run.alpha_deg, "alpha [deg]"),
                      (ax[2], run.x[0] * 1e3, "h [mm]"), (ax[3], run.u, "hinge moment [N m/m]")):
        a.plot(run.t, y, lw=0.8)
        a.axvline(run.t_on, color="r", ls="--", lw=0.8)
        a.set_ylabel(lab)
    ax[3].plot(run.t, run.u_cmd, lw=0.5, alpha=0.5, label="command")
    ax[3].legend(fontsize=8)
    ax[3].set_xlabel("t [s]")
    m = run.metrics
    ax[0].set_title(f"{title}  RMS beta {m['rms_beta_deg_before']:.2f} -> {m['rms_beta_deg_after']:.3f} deg")
    return _finish(fig, path)


def plot_root_locus(model, U: float, signal: str = "beta", gains=None, path=None):
    """SISO root locus of ``hinge_moment = -k * signal`` at ``U`` [m/s] (``control.root_locus_map``).

    ``k`` in [N m/m per unit of ``signal``]; the gain range is ``gains``
    (default 0 .. 50).
    """
    G = to_statespace(model, U, name="plant")[signal, "hinge_moment"]
    gains = np.linspace(0, 50, 400) if gains is None else gains
    rl = control.root_locus_map(G, gains=gains)
    fig, ax = plt.subplots(figsize=(6, 5))
    loci = rl.loci
    for j in range(loci.shape[1]):
        ax.plot(loci[:, j].real, loci[:, j].imag, lw=1.2, color="C0")
    poles, zeros = G.poles(), G.zeros()
    ax.plot(poles.real, poles.imag, "x", color="C3", ms=8, label="open-loop poles")
    ax.plot(zeros.real, zeros.imag, "o", mfc="none", color="k", ms=7, label="zeros")
    ax.axvline(0, color="k", lw=0.5)
    ax.set(xlim=(-60, 20), ylim=(-5, 160), xlabel="Re s [1/s]", ylabel="Im s [rad/s]",
           title=f"root locus: hinge moment = -k {signal}, U = {U:g} m/s, k in [{gains[0]:g}, {gains[-1]:g}]")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_airspeed_locus(model, speeds, controller=None, path=None):
    """Poles vs airspeed, open loop and (if given) closed loop with a fixed controller."""
    from aeroctl.closedloop import closed_loop_poles

    fig, ax = plt.subplots(figsize=(6, 5))
    speeds = np.asarray(speeds, dtype=float)
    ol = np.array([model.eigenvalues(U) for U in speeds])
    sc = ax.scatter(ol.real.ravel(), ol.imag.ravel(), c=np.repeat(speeds, ol.shape[1]), s=3, marker=".",
                    cmap="Greys", label="open loop")
    if controller is not None:
        cl = [closed_loop_poles(controller, U, model) for U in speeds]
        n = len(cl[0])
        ax.scatter(np.concatenate(cl).real, np.concatenate(cl).imag, c=np.repeat(speeds, n), s=3, cmap="viridis",
                   label="closed loop")
    ax.axvline(0, color="k", lw=0.5)
    ax.set(xlim=(-60, 20), ylim=(0, 160), xlabel="Re s [1/s]", ylabel="Im s [rad/s]", title="airspeed root locus")
    fig.colorbar(sc, ax=ax, label="U [m/s]")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_stiffness_map(abscissa, speeds, nus, path=None):
    """Closed-loop spectral abscissa over effective flap stiffness x airspeed (from ``stiffness_map``)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    im = ax.pcolormesh(speeds, nus, np.sign(abscissa), cmap="RdYlGn_r", shading="nearest", vmin=-1, vmax=1)
    ax.set(xlabel="U [m/s]", ylabel="flap stiffness factor nu", title="closed loop stable (green) / unstable (red)")
    fig.colorbar(im, ax=ax)
    return _finish(fig, path)
