"""Linear flutter analysis: flutter speed search, eigenvalue sweeps with branch
tracking (paper Fig. 4) and the reduced-order convergence study (paper Fig. 3).

The solutions are ``x = v exp(s t)``; the system is unstable when any
eigenvalue of ``A(U)`` has a positive real part (paper, "Stability of the
Linear Aeroelastic Model").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from aeroctl._validate import check_positive
from aeroctl.aero.theodorsen import theodorsen_C
from aeroctl.model import AeroelasticModel

__all__ = ["FlutterResult", "EigenSweep", "spectral_abscissa", "flutter_speed", "default_search_limit", "eigen_sweep",
           "convergence_study", "modal_content", "flutter_matrix", "theodorsen_flutter"]

DOF = ("h", "alpha", "beta")
_BRANCH_NAMES = {"h": "plunge", "alpha": "torsion", "beta": "flap"}
_MAX_GRID = 1e6  # most bracketing steps of a flutter search


@dataclass(frozen=True)
class FlutterResult:
    """Linear flutter point of a model.

    Attributes
    ----------
    speed_m_s : float  Flutter speed ``U_f`` [m/s].
    frequency_rad_s : float  Flutter frequency ``omega_f`` [rad/s].
    eigenvalue : complex  Critical eigenvalue at ``U_f`` [1/s].
    modal_content : dict  Share of the critical mode's kinetic energy in h, alpha, beta [-].
    branch : str  Tracked branch that goes unstable ("plunge", "torsion", "flap", "aero_k").
    """

    speed_m_s: float
    frequency_rad_s: float
    eigenvalue: complex
    modal_content: dict
    branch: str

    @property
    def frequency_hz(self) -> float:
        """Flutter frequency [Hz]."""
        return self.frequency_rad_s / (2 * np.pi)

    def is_divergence(self, b: float) -> bool:
        """Whether the instability is static divergence: a real eigenvalue through zero, reduced frequency
        ``omega b / U`` below 1e-6 (no oscillation), rather than flutter.

        Parameters
        ----------
        b : float
            Semichord [m].
        """
        return bool(self.frequency_rad_s * b < 1e-6 * self.speed_m_s)

    def as_dict(self) -> dict:
        """JSON-friendly summary."""
        return {"speed_m_s": self.speed_m_s, "frequency_rad_s": self.frequency_rad_s,
                "frequency_hz": self.frequency_hz, "branch": self.branch,
                "modal_content": self.modal_content,
                "dominant_dof": max(self.modal_content, key=self.modal_content.get)}


def spectral_abscissa(model: AeroelasticModel, U: float) -> float:
    """Largest real part of the eigenvalues of ``A(U)`` [1/s].

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U : float
        Airspeed [m/s].
    """
    return float(np.max(model.eigenvalues(U).real))


def modal_content(model: AeroelasticModel, U: float, eigenvalue: complex) -> dict:
    """Kinetic-energy shares of h, alpha, beta in the eigenvector nearest ``eigenvalue``.

    ``share_i = M_ii |v_i|^2 / sum_j M_jj |v_j|^2`` with the structural mass
    diagonal and the displacement part ``v`` of the eigenvector.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U : float
        Airspeed [m/s].
    eigenvalue : complex
        Approximate eigenvalue of ``A(U)`` whose mode is wanted [1/s].
    """
    A, _ = model.state_matrices(U)
    w, V = np.linalg.eig(A)
    dofs = model.section.dofs
    v = V[:len(dofs), np.argmin(np.abs(w - eigenvalue))]
    e = np.diag(model.section.mass_matrix) * np.abs(v) ** 2
    e = e / e.sum()
    return {d: float(x) for d, x in zip(dofs, e)}


def default_search_limit(model: AeroelasticModel) -> float:
    """Upper end of the default flutter search [m/s]: 100 m/s, or ``10 b omega_max`` for a stiffer wing.

    ``omega_max`` is the highest coupled in-vacuo frequency [rad/s] and ``b``
    the semichord [m]; flutter of a typical section sets in at reduced
    velocities ``U / (b omega_alpha)`` of order one to a few, well inside.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    """
    w_max = 2 * np.pi * float(np.max(model.section.frequencies_hz()))
    return max(100.0, 10.0 * model.section.b * w_max)


def flutter_speed(model: AeroelasticModel, U_max: float | None = None, U_min: float = 0.5,
                  dU: float = 0.25) -> FlutterResult:
    """Flutter speed and frequency by a bracketing root search (brentq).

    The spectral abscissa ``max Re s(U)`` is scanned on a grid of step ``dU``
    [m/s] from ``U_min`` only to bracket its first zero crossing; the crossing
    itself is found by Brent's method to 1e-10 relative accuracy. Raises
    ``ValueError`` if the model is unstable at ``U_min`` or stable up to ``U_max``.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U_max : float, optional
        Upper end of the search [m/s] (default :func:`default_search_limit`).
    U_min : float
        Lower end of the search [m/s]; the model must be stable there.
    dU : float
        Bracketing step [m/s].
    """
    U_max = default_search_limit(model) if U_max is None else U_max
    U_min, U_max, dU = (check_positive(n, v) for n, v in (("U_min", U_min), ("U_max", U_max), ("dU", dU)))
    if U_max <= U_min:
        raise ValueError(f"U_max={U_max} must exceed U_min={U_min}")
    f = lambda U: spectral_abscissa(model, U)  # noqa: E731
    steps = (U_max - U_min) / dU
    if not steps <= _MAX_GRID:
        raise ValueError(f"the search from U_min={U_min:g} to U_max={U_max:g} m/s in steps of dU={dU:g} m/s needs "
                         f"{steps:.3g} steps; at most {_MAX_GRID:.0e}: a larger dU or a smaller U_max")
    grid = U_min + dU * np.arange(int(np.ceil(steps + 0.5)))  # np.arange(U_min, U_max + dU / 2, dU),
    grid[-1] = min(grid[-1], U_max)  # but not beyond U_max: a root found lies inside the search
    prev = f(grid[0])
    if prev > 0:
        raise ValueError(f"model is already unstable at U_min={U_min} m/s")
    for lo, hi in zip(grid[:-1], grid[1:]):
        cur = f(hi)
        if cur > 0:
            Uf = scipy.optimize.brentq(f, lo, hi, xtol=1e-12, rtol=1e-10)
            break
        prev = cur
    else:
        raise ValueError(f"no flutter found up to U_max={U_max} m/s")
    s = model.eigenvalues(Uf)
    crit = s[np.argmax(s.real + 1e-9 * (s.imag >= 0))]  # the upper member of the pair
    crit = complex(crit.real, abs(crit.imag))
    sweep = eigen_sweep(model, np.linspace(min(1.0, Uf / 2), Uf, 60))
    j = int(np.argmin(np.abs(sweep.eigenvalues[-1] - crit)))
    return FlutterResult(speed_m_s=float(Uf), frequency_rad_s=float(abs(crit.imag)), eigenvalue=crit,
                         modal_content=modal_content(model, Uf, crit), branch=sweep.labels[j])


@dataclass(frozen=True)
class EigenSweep:
    """Eigenvalues of ``A(U)`` along a speed sweep, sorted into continuous branches.

    Attributes
    ----------
    U : ndarray (n_U,)  Airspeeds [m/s].
    eigenvalues : ndarray (n_U, n_states) complex  Column j is branch j [1/s].
    labels : list of str  Branch names: "plunge", "torsion", "flap" (upper
        half-plane member of each structural pair, conjugates end in "*"),
        and "aero_1", "aero_2", ... ordered by magnitude at the first speed.
    """

    U: np.ndarray
    eigenvalues: np.ndarray
    labels: list


def eigen_sweep(model: AeroelasticModel, U, progress: bool = False) -> EigenSweep:
    """Eigenvalues along increasing speeds ``U`` [m/s] with branch tracking (Fig. 4).

    Branches are continued from speed to speed by an optimal assignment
    (Hungarian method) to a linear prediction from the previous two speeds.
    At the first speed the structural branches are identified as the
    eigenvalues nearest ``i omega_j`` of the in-vacuo modes, so choose a low
    first speed (a few m/s).

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U : array_like
        Increasing airspeeds [m/s].
    progress : bool
        Show a progress bar (tqdm).
    """
    U = np.asarray(U, dtype=float)
    if U.ndim != 1 or len(U) < 1 or np.any(np.diff(U) <= 0):
        raise ValueError("U must be a 1-D array of increasing airspeeds")
    it = U
    if progress:
        from tqdm import tqdm
        it = tqdm(U, desc="eigen sweep", unit="speed")
    rows = []
    for u in it:
        s = model.eigenvalues(u)
        if rows:
            pred = rows[-1] if len(rows) < 2 else 2 * rows[-1] - rows[-2]
            cost = np.abs(pred[:, None] - s[None, :])
            _, col = scipy.optimize.linear_sum_assignment(cost)
            s = s[col]
        rows.append(s)
    ev = np.array(rows)
    return EigenSweep(U=U, eigenvalues=ev, labels=_label_branches(model, ev[0]))


def _label_branches(model: AeroelasticModel, s0: np.ndarray) -> list:
    omega, _ = model.section.in_vacuo_modes()
    names = [_BRANCH_NAMES[d] for d in model.section.mode_labels()]
    labels = [None] * len(s0)
    free = set(range(len(s0)))
    for w, name in zip(omega, names):
        for target, suffix in ((1j * w, ""), (-1j * w, "*")):
            j = min(free, key=lambda i: abs(s0[i] - target))
            labels[j] = name + suffix
            free.discard(j)
    for k, j in enumerate(sorted(free, key=lambda i: abs(s0[i]))):
        labels[j] = f"aero_{k + 1}"
    return labels


def convergence_study(model: AeroelasticModel | None = None, orders=range(1, 11),
                      N_ref: int = 10) -> dict:
    """Flutter-speed convergence with model size (paper Fig. 3).

    For each order ``M`` returns ``U_f(M) / U_f(Peters, N_ref)`` for the
    eigenmode ROM, the ROM with static correction (both from ``N_ref`` inflow
    states; orders that would split a complex pair are skipped) and Peters'
    model with ``N = M``.

    Parameters
    ----------
    model : AeroelasticModel, optional
        Base model (default ``AeroelasticModel()``); its wing and loads are kept.
    orders : iterable of int
        Model sizes ``M`` (and ``N`` for Peters) [-].
    N_ref : int
        Inflow states of the reference model and of the ROMs [-].
    """
    base = model if model is not None else AeroelasticModel()
    ref = flutter_speed(base.with_(kind="peters", N=N_ref, M=None)).speed_m_s
    out = {"reference_speed_m_s": ref, "N_ref": N_ref, "rom": {}, "rom-sc": {}, "peters": {}}
    valid = base.with_(kind="rom", N=N_ref, M=1).valid_M
    for M in orders:
        out["peters"][int(M)] = flutter_speed(base.with_(kind="peters", N=int(M), M=None)).speed_m_s / ref
        if M in valid:
            for kind in ("rom", "rom-sc"):
                m = base.with_(kind=kind, N=N_ref, M=int(M))
                out[kind][int(M)] = flutter_speed(m).speed_m_s / ref
    return out


def flutter_matrix(model: AeroelasticModel, U: float, omega: float) -> np.ndarray:
    """Frequency-domain aeroelastic matrix with Theodorsen's exact wake, ``D(U, omega) y = 0``.

    ``D = -omega^2 (M_s + M) + i omega (C_s + U C1_nc) + K_s + U^2 K2_nc
    + U C(k) f1 (i omega qv + U qd)^T`` with ``k = omega b / U``: the loads of
    the model (series or exact flap) with the inflow replaced by its exact
    limit ``lambda_0 = (1 - C(k)) Q``. Units as in :class:`AeroLoads`.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    U : float
        Airspeed [m/s].
    omega : float
        Circular frequency [rad/s], > 0.
    """
    s, L = model.section, model.loads
    k = omega * s.b / U
    C1_nc, K2_nc = L.C1 - np.outer(L.f1, L.qv), L.K2 - np.outer(L.f1, L.qd)
    return (-omega**2 * (s.mass_matrix + L.M) + 1j * omega * (s.damping_matrix + U * C1_nc)
            + s.stiffness_matrix(model.flap_stiffness) + U**2 * K2_nc
            + U * theodorsen_C(k) * np.outer(L.f1, 1j * omega * L.qv + U * L.qd))


def theodorsen_flutter(model: AeroelasticModel, guess: tuple[float, float] | None = None) -> tuple[float, float]:
    """Classical flutter solution with Theodorsen's exact ``C(k)``: ``(U_f [m/s], omega_f [rad/s])``.

    Solves ``det D(U, omega) = 0`` for real ``U, omega`` (neutral harmonic
    motion) by Newton iteration (scipy ``fsolve``), started from the
    finite-state flutter point unless ``guess`` is given. An independent
    check of the state-space models: it uses no inflow states at all.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model.
    guess : (float, float), optional
        Starting point ``(U [m/s], omega [rad/s])``.
    """
    if guess is None:
        fs = flutter_speed(model)
        guess = (fs.speed_m_s, fs.frequency_rad_s)
    scale = abs(np.linalg.det(flutter_matrix(model, guess[0], 0.5 * guess[1])))

    def residual(p):
        d = np.linalg.det(flutter_matrix(model, p[0], p[1])) / scale
        return [d.real, d.imag]

    sol, _, ok, msg = scipy.optimize.fsolve(residual, guess, xtol=1e-12, full_output=True)
    sv = np.linalg.svd(flutter_matrix(model, *sol), compute_uv=False)
    if ok != 1 or sv[-1] / sv[0] > 1e-8:
        raise RuntimeError(f"Theodorsen flutter solution did not converge: {msg}")
    return float(sol[0]), float(sol[1])
