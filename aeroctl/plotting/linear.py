"""Figures of the linear analysis: paper Figs. 3 and 4, and C(k) comparisons."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_STYLE = {"plunge": "C0", "torsion": "C1", "flap": "C2"}


def _save(fig, path):
    if path:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return fig


def plot_eigen_sweep(sweep, flutter=None, path=None, title=None):
    """Paper Fig. 4: a) real part vs airspeed, b) root locus, branches labelled.

    Only the upper half-plane member of each structural pair is drawn
    (branches ending in ``*`` are conjugates).
    """
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for j, label in enumerate(sweep.labels):
        if label.endswith("*"):
            continue
        s = sweep.eigenvalues[:, j]
        color = _STYLE.get(label, "0.55")
        lw = 1.8 if label in _STYLE else 0.9
        ax1.plot(sweep.U, s.real, color=color, lw=lw, label=label if label in _STYLE or label == "aero_1" else None)
        ax2.plot(s.real, s.imag, color=color, lw=lw)
        ax2.annotate("", xy=(s.real[-1], s.imag[-1]), xytext=(s.real[-2], s.imag[-2]),
                     arrowprops=dict(arrowstyle="->", color=color))
    ax1.axhline(0, color="k", lw=0.6)
    if flutter is not None:
        ax1.axvline(flutter.speed_m_s, color="k", ls=":", lw=0.8)
        ax1.annotate(f"U_f = {flutter.speed_m_s:.2f} m/s", (flutter.speed_m_s, 0),
                     xytext=(5, 10), textcoords="offset points")
    ax1.set_xlabel("U [m/s]")
    ax1.set_ylabel("Re s [1/s]")
    ax1.set_ylim(max(ax1.get_ylim()[0], -40), ax1.get_ylim()[1])
    ax1.legend(title="aero: grey")
    ax2.axvline(0, color="k", lw=0.6)
    ax2.set_xlabel("Re s [1/s]")
    ax2.set_ylabel("Im s [rad/s]")
    ax2.set_xlim(max(ax2.get_xlim()[0], -40), ax2.get_xlim()[1])
    ax2.set_ylim(-5, ax2.get_ylim()[1])
    fig.suptitle(title or "Eigenvalues vs airspeed (paper Fig. 4)")
    return _save(fig, path)


def plot_convergence(study, path=None):
    """Paper Fig. 3: U_f(M)/U_f(N=10) for ROM, ROM + static correction and Peters N = M."""
    fig, ax = plt.subplots(figsize=(6, 4.5))
    marks = {"rom": ("+", "reduced-order model"), "rom-sc": ("x", "ROM + static correction"),
             "peters": ("^", "Peters' model, N = M")}
    for key, (marker, name) in marks.items():
        data = study[key]
        M = np.array(sorted(int(k) for k in data))
        r = np.array([data[k] if k in data else data[str(k)] for k in M])
        ax.plot(M, r, marker=marker, ls="-", lw=0.8, ms=8, label=name)
        for Mi, ri in zip(M, r):
            if ri < 0.8:  # off the scale: say where it is
                ax.annotate(f"{ri:.2f}", (Mi, 0.8), xytext=(4, 6), textcoords="offset points", fontsize=8)
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xlabel("M (or N for Peters' model)")
    ax.set_ylabel("U_f / U_f(Peters, N = 10)")
    ax.set_ylim(0.8, 1.1)
    ax.legend()
    ax.set_title("Flutter-speed convergence (paper Fig. 3)")
    return _save(fig, path)


def plot_lift_deficiency(k, finite_state: dict, exact, path=None):
    """Finite-state C(k) for several N against Theodorsen's exact function."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax1.plot(k, exact.real, "k", lw=2, label="Theodorsen")
    ax2.plot(exact.real, exact.imag, "k", lw=2)
    for N, C in finite_state.items():
        ax1.plot(k, C.real, lw=1, label=f"N = {N}")
        ax2.plot(C.real, C.imag, lw=1)
    ax1.set_xscale("log")
    ax1.set_xlabel("k")
    ax1.set_ylabel("Re C(k)")
    ax1.legend()
    ax2.set_xlabel("Re C")
    ax2.set_ylabel("Im C")
    fig.suptitle("Lift-deficiency function")
    return _save(fig, path)
