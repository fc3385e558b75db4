"""A periodic orbit's flow as a composition of affine region flows along a known switching sequence.

In region ``r`` of the hinge law (Eq. 2, ``M_fp = k_r beta + m_r``) the free
plant is affine, ``x' = A_r(U) x + g_r`` with ``A_r = A_free(U) - k_r b_h
e_beta^T`` and ``g_r = -m_r b_h``; on ``y = (x, 1)`` its flow over ``tau`` is
``expm(Z_r tau) y``, ``Z_r = [[A_r, g_r], [0, 0]]``. ``A_free(U)`` comes from
``model.state_matrices(U)``, so any airspeed costs three small matrices, not
a new plant.

Along an orbit whose regions ``r_1 .. r_m`` are known, the time of flight
``tau`` splits into segment durations ``tau_1 .. tau_m``; ``tau_1 ..
tau_{m-1}`` are fixed by the switching conditions ``beta(t_i) = edge_i``
(solved in turn by scalar Newton on ``beta(expm(Z tau_i) y_{i-1})``) and
``tau_m = tau - sum``. The end state and its derivative with respect to the
start are

.. math::  y(\\tau) = E_m \\cdots E_1 y_0, \\qquad
           \\frac{\\partial x(\\tau)}{\\partial x_0} = [E_m \\cdots E_1]_{xx},
           \\quad E_i = e^{Z_{r_i} \\tau_i},

the moving switching times contributing nothing because the vector field is
continuous across the edges (the saltation matrices are the identity). This
is a boundary-value description of the same exact flow, not an event
propagator: the sequence comes from the switches of
:class:`aeroctl.freeplay.FreeplayPlant`, and :meth:`SegmentFlow.samples`
reports when the composed flow leaves a region its segment assumes (the
sequence has changed: back to the exact plant).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from aeroctl.freeplay import IB, IBD, FreeplayHinge
from aeroctl.lco._modal import affine_form, divided, modal_form
from aeroctl.lco.signals import turning_points
from aeroctl.model import AeroelasticModel

__all__ = ["SegmentFlow", "SequenceError"]

_INNER_MAX = 12  # scalar Newton iterations per switching time
_INNER_TOL = 1e-7  # switching-time step below which the next is at rounding (quadratic), over the flight [-]
_MODAL_COND = 1e3  # largest cond(V) of a region's eigenvectors for the modal form of its flow
_INSTANT = 1e-9  # a segment this short (over the time of flight) at a flight's start or end is its edge
_REGION_TOL = 1e-9  # a sample this far (over the half gap) on the wrong side of an edge breaks the sequence


class SequenceError(ValueError):
    """The switching sequence does not hold for this orbit (a switch lost, gained or reordered)."""


class SegmentFlow:
    """Affine region flows of the free plant at any airspeed, composed along switching sequences.

    Parameters
    ----------
    model : AeroelasticModel
        The aeroelastic model (its flap spring is replaced by the hinge law).
    hinge : FreeplayHinge
        The gap (Eq. 2), with a nonzero width.
    """

    def __init__(self, model: AeroelasticModel, hinge: FreeplayHinge):
        if not isinstance(model, AeroelasticModel):
            raise TypeError(f"model must be an AeroelasticModel, got {type(model).__name__}")
        if not isinstance(hinge, FreeplayHinge) or hinge.is_linear:
            raise ValueError("hinge must be a FreeplayHinge with a nonzero gap")
        self.model = model.with_(flap_stiffness=0.0)
        self.hinge = hinge
        self.K_beta = float(model.section.K_beta)
        self.pieces = hinge.pieces(self.K_beta)
        self.n = len(self.model.state_names)
        self._Z: dict = {}
        self._forms: dict = {}
        self._dforms: dict = {}
        self._balance = None
        self._rows: dict = {}
        self._tol = _REGION_TOL * hinge.half_width

    def matrices(self, U: float) -> list:
        """``Z_r = [[A_r, g_r], [0, 0]]`` (n+1, n+1) of the three regions (below, inside, above) [1/s].

        Parameters
        ----------
        U : float
            Airspeed [m/s].
        """
        Z = self._Z.get(U)
        if Z is None:
            n = self.n
            Z = self._region_matrices(*self.model.state_matrices(U))
            if len(self._Z) > 16:
                self._Z.clear()
                self._forms.clear()
            self._Z[U] = Z
            if self._balance is None:  # one diagonal scaling serves every airspeed
                self._balance = scipy.linalg.matrix_balance(Z[1][:n, :n], permute=False, separate=True)[1][0]
            forms = {}
            for (k, _), Zr in zip(self.pieces, Z):  # the two stops share A_r
                if k not in forms:
                    forms[k] = modal_form(Zr[:n, :n], self._balance, _MODAL_COND)
            self._forms[U] = [affine_form(forms[k], Zr[:n, n]) for (k, _), Zr in zip(self.pieces, Z)]
        return Z

    def _region_matrices(self, A, B):
        """``Z_r`` of the three regions from the free plant's ``A``, ``B``."""
        n, b_h = self.n, B[:, 0]
        Z = []
        for k, m in self.pieces:
            Zr = np.zeros((n + 1, n + 1))
            Zr[:n, :n] = A
            Zr[:n, IB] -= k * b_h
            Zr[:n, n] = -m * b_h
            Z.append(Zr)
        return Z

    def _derivative_forms(self, U):
        """Per region ``(G, h)``: ``dA_r/dU`` in the modal basis, ``V^-1 dA_r/dU V``, and ``dA_r/dU x_eq + dg_r/dU``.

        ``A(U)`` and ``B(U)`` are polynomials of degree two and one in ``U``
        (Eqs. 6, 15, 20), so the central difference over ``+/- U/2`` is their
        exact derivative (to rounding).
        """
        if U not in self._dforms:
            hi, lo = (self._region_matrices(*self.model.state_matrices(c * U)) for c in (1.5, 0.5))
            dZ = [(Zh - Zl)[:self.n] / U for Zh, Zl in zip(hi, lo)]
            if len(self._dforms) > 16:
                self._dforms.clear()
            self._dforms[U] = [(Vi @ d[:, :-1] @ V, d[:, :-1] @ x_eq + d[:, -1])
                               for (_, V, Vi, x_eq), d in zip(self._forms[U], dZ)]
        return self._dforms[U]

    def _region_flow(self, U, r, tau, y):
        """``(expm(Z_r tau) y, expm(A_r tau))``, in modal form where well conditioned."""
        form = self._forms[U][r]
        n = self.n
        if form is None:
            E = scipy.linalg.expm(self.matrices(U)[r] * tau)
            return E @ y, E[:n, :n]
        lam, V, Vi, x_eq = form
        E = ((V * np.exp(lam * tau)) @ Vi).real
        y_end = np.ones(n + 1)
        y_end[:n] = x_eq + E @ (y[:n] - x_eq)
        return y_end, E

    def _switch_time(self, U, r, y, edge, s, tau):
        """Duration ``s`` [s] from ``y`` in region ``r`` to ``beta = edge`` (scalar Newton on ``expm``), and
        ``beta_dot`` there (regions without a modal form; else :meth:`_modal_switch`)."""
        Zr = self.matrices(U)[r]
        for _ in range(_INNER_MAX):
            ye = scipy.linalg.expm(Zr * s) @ y
            g, gd = ye[IB] - edge, float(Zr[IB] @ ye)
            if gd == 0.0:
                raise SequenceError("tangential switch (grazing)")
            d = -g / gd
            s += d
            if not 0.0 < s < tau:
                raise SequenceError("a segment vanished or outlasts the flight")
            if abs(d) <= _INNER_TOL * tau:  # quadratic convergence: the step taken leaves an error ~ d^2 / tau
                return s, gd
        raise SequenceError("switching time did not converge")

    def rhs(self, U: float, x) -> np.ndarray:
        """Vector field ``A_r x + g_r`` [SI/s] in the region of ``beta`` (continuous across the edges).

        Parameters
        ----------
        U : float
            Airspeed [m/s].
        x : array_like (n,)
            State [SI].
        """
        Zr = self.matrices(U)[self.hinge.region(float(x[IB]))]
        return Zr[:self.n, :self.n] @ x + Zr[:self.n, self.n]

    def _edge(self, r_from: int, r_to: int) -> float:
        """The gap edge between two adjacent regions [rad]."""
        if {r_from, r_to} == {0, 1}:
            return self.hinge.delta_lo
        if {r_from, r_to} == {1, 2}:
            return self.hinge.delta_hi
        raise SequenceError(f"regions {r_from} and {r_to} are not adjacent")

    @staticmethod
    def from_switches(regions, times, tau: float) -> tuple:
        """``(regions, durations)`` of a flight from the exact plant's switches
        (:meth:`aeroctl.freeplay.FreeplayPlant.switching_sequence`), less a segment shorter than
        ``1e-9 tau`` at the start or the end (the flight starts or ends on an edge: the section).

        Parameters
        ----------
        regions : sequence of int
            Regions in order (one more than ``times``).
        times : array_like
            Switching times [s], increasing, inside ``[0, tau]``.
        tau : float
            Time of flight [s].

        Raises
        ------
        ValueError
            ``regions`` is not one longer than ``times``.
        SequenceError
            No segment is left.
        """
        if len(regions) != len(times) + 1:
            raise ValueError(f"regions must hold one more entry than times, got {len(regions)} and {len(times)}")
        durations = np.diff(np.r_[0.0, np.asarray(times, dtype=float), tau])
        keep = np.ones(len(regions), dtype=bool)
        keep[0] &= durations[0] > _INSTANT * tau
        keep[-1] &= durations[-1] > _INSTANT * tau
        if not keep.any():
            raise SequenceError("the flight has no segment")
        return tuple(int(r) for r, k in zip(regions, keep) if k), durations[keep]

    def flow(self, U: float, x0, tau: float, regions, durations, with_dU: bool = False):
        """End state, transition matrix and segment durations of a flight along ``regions``.

        With ``with_dU`` also ``dx_end/dU`` at fixed start and time of flight:
        the sum over the segments of each region flow's airspeed derivative
        (:meth:`_modal_flow`) carried to the end by the later segments'
        exponentials; the switching times' own dependence on ``U`` adds
        nothing (the vector field is continuous across the edges). None
        where a region has no modal form.

        Parameters
        ----------
        U : float
            Airspeed [m/s].
        x0 : array_like (n,)
            Start [SI].
        tau : float
            Time of flight [s].
        regions : sequence of int
            Regions in order.
        durations : array_like
            Guesses of the segment durations [s] (the last is ``tau`` minus the others).
        with_dU : bool
            Also return ``dx_end/dU`` [SI per m/s].

        Returns
        -------
        (x_end, Phi, durations), or (x_end, Phi, durations, dx_dU) with ``with_dU``

        Raises
        ------
        SequenceError
            A switching condition has no nearby root, a duration is not
            positive, or the crossing runs the wrong way.
        """
        self.matrices(U)
        forms = self._forms[U]
        if all(f is not None for f in forms):
            return self._modal_flow(U, forms, np.asarray(x0, dtype=float), tau, regions, durations, with_dU)
        n = self.n
        y = np.append(np.asarray(x0, dtype=float), 1.0)
        Phi = np.eye(n)
        out = []
        for i, r in enumerate(regions):
            if i < len(regions) - 1:
                s, gd = self._switch_time(U, r, y, self._edge(r, regions[i + 1]), float(durations[i]), tau)
                sign = 1.0 if regions[i + 1] > r else -1.0  # into a higher region: beta rising
                if not s > 0 or sign * gd <= 0:
                    raise SequenceError("a segment vanished or a crossing runs the wrong way")
            else:
                s = tau - sum(out)
                if not s > 0:
                    raise SequenceError("the last segment vanished")
            y, E = self._region_flow(U, r, s, y)
            Phi = E @ Phi
            out.append(s)
        return (y[:n], Phi, np.array(out)) + ((None,) if with_dU else ())

    def _modal_flow(self, U, forms, x, tau, regions, durations, with_dU):
        """:meth:`flow` where every region has a modal form (each segment's modes computed once).

        With ``x(s) = x_eq + V e^{Lambda s} c``, ``c = V^-1 (x - x_eq)``, a segment's airspeed derivative is
        ``int_0^tau e^{A (tau - s)} (A' x(s) + g') ds = V [phi o (V^-1 (A' x_eq + g')) + (H o G) c]``,
        ``G = V^-1 A' V``, ``H_jk = (e^{lam_j tau} - e^{lam_k tau}) / (lam_j - lam_k)``,
        ``phi_j = (e^{lam_j tau} - 1) / lam_j``.
        """
        Phi, dx, out, last = None, np.zeros(self.n) if with_dU else None, [], len(regions) - 1
        for i, r in enumerate(regions):
            lam, V, Vi, x_eq = forms[r]
            c = Vi @ (x - x_eq)
            if i < last:
                s = self._modal_switch(lam, V[IB] * c, self._edge(r, regions[i + 1]) - x_eq[IB],
                                       float(durations[i]), tau, 1.0 if regions[i + 1] > r else -1.0)
            else:
                s = tau - sum(out)
                if not s > 0:
                    raise SequenceError("the last segment vanished")
            ex = np.exp(lam * s)
            E = ((V * ex) @ Vi).real
            if dx is not None:
                G, h = self._derivative_forms(U)[r]
                H = divided(lam[:, None], lam[None, :], ex[:, None], ex[None, :], s)
                dx = E @ dx + (V @ (divided(lam, 0.0, ex, 1.0, s) * (Vi @ h) + (H * G) @ c)).real
            x = x_eq + (V @ (ex * c)).real
            Phi = E if Phi is None else E @ Phi
            out.append(s)
        return (x, Phi, np.array(out)) + ((dx,) if with_dU else ())

    @staticmethod
    def _modal_switch(lam, w, edge, s, tau, sign):
        """Root ``s`` [s] of ``Re sum w exp(lam s) = edge`` near the guess ``s`` (scalar Newton), crossed
        upward (``sign`` +1) or downward (-1)."""
        W = np.empty((2, w.size), dtype=complex)  # beta - beta_eq and beta_dot
        W[0], W[1] = w, w * lam
        for _ in range(_INNER_MAX):
            g, gd = (W @ np.exp(lam * s)).real
            if gd == 0.0:
                raise SequenceError("tangential switch (grazing)")
            d = (edge - g) / gd
            s += d
            if not 0.0 < s < tau:
                raise SequenceError("a segment vanished or outlasts the flight")
            if abs(d) <= _INNER_TOL * tau:  # quadratic convergence: the step taken leaves an error ~ d^2 / tau
                if sign * gd <= 0:
                    raise SequenceError("a crossing runs the wrong way")
                return s
        raise SequenceError("switching time did not converge")

    def samples(self, U: float, x0, regions, durations, dt: float, count: int, rows: int | None = None):
        """States and ``beta_ddot`` at ``k dt``, ``k = 0..count``, along the segments (one product per
        segment in modal form: ``x = x_eq + V e^{Lambda t} c``, ``beta_ddot = V_{beta_dot} Lambda e^{Lambda t} c``).

        Parameters
        ----------
        U : float
            Airspeed [m/s].
        x0 : array_like (n,)
            Start [SI].
        regions : sequence of int
            Regions in order.
        durations : array_like
            Converged segment durations [s] (:meth:`flow`).
        dt : float
            Sample interval [s].
        count : int
            Last sample index (``count dt`` = the time of flight).
        rows : int, optional
            Return only the leading ``rows`` states (at least 6: h, alpha,
            beta and their rates); default all.

        Returns
        -------
        (t, X, acc) : ndarray (count+1,), ndarray (rows, count+1), ndarray (count+1,)

        Raises
        ------
        SequenceError
            A sample, or a turning point of beta between two samples of one segment (cubic Hermite,
            :func:`aeroctl.lco.signals.turning_points`), lies outside its segment's region (a new sequence).
        """
        Z = self.matrices(U)
        n = self.n
        rows = n if rows is None else int(rows)
        if not IBD < rows <= n:
            raise ValueError(f"rows must lie in [{IBD + 1}, {n}], got {rows}")
        t = np.arange(count + 1) * dt
        Y = np.empty((count + 1, rows + 1))  # the leading states, then beta_ddot
        y, t0, k = np.append(np.asarray(x0, dtype=float), 1.0), 0.0, 0
        bounds = np.cumsum(durations)
        bounds[-1] = t[-1] + dt  # the end sample belongs to the last segment
        lo, hi = self.hinge.delta_lo - self._tol, self.hinge.delta_hi + self._tol
        region = np.empty(count + 1, dtype=int)  # the region each sample's segment assumes
        for r, t1 in zip(regions, bounds):
            k_end = min(int(np.searchsorted(t, t1, side="left")), count + 1)
            if k_end > k:
                region[k:k_end] = r
                form = self._forms[U][r]
                if form is None:
                    Zr = Z[r]
                    block = np.empty((k_end - k, n + 1))
                    block[0] = scipy.linalg.expm(Zr * (t[k] - t0)) @ y
                    E = scipy.linalg.expm(Zr * dt)
                    for j in range(1, k_end - k):
                        block[j] = E @ block[j - 1]
                    Y[k:k_end, :rows] = block[:, :rows]
                    Y[k:k_end, rows] = block @ Zr[IBD]
                else:
                    lam, V, Vi, x_eq = form
                    P = np.empty((k_end - k, n), dtype=complex)  # c e^{lam (t_j - t0)}, one step dt apart:
                    P[0], P[1:] = np.exp(lam * (t[k] - t0)) * (Vi @ (y[:n] - x_eq)), np.exp(lam * dt)
                    Y[k:k_end] = (np.cumprod(P, axis=0) @ self._sample_rows(U, r, rows)).real  # (rounding ~ j eps)
                    Y[k:k_end, :rows] += x_eq[:rows]
                b = Y[k:k_end, IB]
                if (r != 2 and b.max() > (hi if r == 1 else self.hinge.delta_lo + self._tol)) or \
                        (r != 0 and b.min() < (lo if r == 1 else self.hinge.delta_hi - self._tol)):
                    raise SequenceError("the flow leaves a segment's region: the switching sequence has changed")
            y = self._region_flow(U, r, t1 - t0, y)[0] if t1 <= t[-1] else y
            t0, k = t1, max(k, k_end)
        self._check_turns(t, Y[:, IB], Y[:, IBD], Y[:, rows], region, dt)
        return t, Y[:, :rows].T, Y[:, rows]

    def _check_turns(self, t, b, rate, acc, region, dt):
        """SequenceError where a turning point of beta between two samples of one segment leaves its region (an
        excursion shorter than a sample interval); only turns within ``dt`` x rate of an edge are interpolated."""
        i = np.flatnonzero((((rate[:-1] > 0) & (rate[1:] <= 0)) | ((rate[:-1] < 0) & (rate[1:] >= 0))) &
                           (region[:-1] == region[1:]))  # turns (as turning_points) inside one segment
        r, reach = region[i], dt * np.maximum(np.abs(rate[i]), np.abs(rate[i + 1]))
        top = np.where(r == 1, self.hinge.delta_hi + self._tol, self.hinge.delta_lo + self._tol)  # r != 2
        bottom = np.where(r == 1, self.hinge.delta_lo - self._tol, self.hinge.delta_hi - self._tol)  # r != 0
        near = ((r != 2) & (np.maximum(b[i], b[i + 1]) + reach > top)) | \
            ((r != 0) & (np.minimum(b[i], b[i + 1]) - reach < bottom))
        i, r, top, bottom = i[near], r[near], top[near], bottom[near]
        beta_turn = turning_points(t, b, rate, acc, i)[2]  # (none near: empty)
        if np.any((r != 2) & (beta_turn > top)) or np.any((r != 0) & (beta_turn < bottom)):
            raise SequenceError("a turning point between two samples leaves its segment's region")

    def _sample_rows(self, U, r, rows):
        """``[V[:rows], V[beta_dot] lam]^T`` (n, rows+1) of region ``r``'s modal form: states and beta_ddot."""
        if (U, r, rows) not in self._rows:
            lam, V, _, _ = self._forms[U][r]
            if len(self._rows) > 48:
                self._rows.clear()
            self._rows[U, r, rows] = np.vstack([V[:rows], V[IBD] * lam]).T.copy()
        return self._rows[U, r, rows]
