"""Aerodynamics against independent facts: Theodorsen's C(k) and T-functions,
Peters' finite-state C(k), and the deformable-airfoil loads."""

import math
import warnings

import numpy as np
import numpy.polynomial.chebyshev as cheb
import pytest
from exact_peters import exact_C, peters_exact, unstable_wake_modes
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroctl.aero.eigenmodes import aero_eigenmodes
from aeroctl.aero.loads import aero_loads, chebyshev_map, deformable_loads, theodorsen_loads
from aeroctl.aero.peters import finite_state_C, peters_inflow
from aeroctl.aero.theodorsen import flap_functions, theodorsen_C
from aeroctl.model import AeroelasticModel


def test_theodorsen_C_tabulated_values_and_limits():
    # classical tabulated values F + iG (e.g. Bisplinghoff, Ashley & Halfman)
    np.testing.assert_allclose(theodorsen_C(0.1), 0.8319 - 0.1723j, atol=1e-4)
    np.testing.assert_allclose(theodorsen_C(0.5), 0.5979 - 0.1507j, atol=1e-4)
    np.testing.assert_allclose(theodorsen_C(1e-6), 1.0, atol=1e-4)
    np.testing.assert_allclose(theodorsen_C(1e4), 0.5, atol=1e-4)
    with pytest.raises(ValueError):
        theodorsen_C(0.0)


def test_flap_functions_hinge_at_leading_edge_is_a_pitching_airfoil():
    """With c -> -1 and a -> -1 the flap mode is a rigid pitch about the leading edge."""
    a, c = -1 + 1e-7, -1 + 2e-7
    L = theodorsen_loads(0.2, a, c)
    for name in ("M", "C1", "K2"):
        X = getattr(L, name)
        np.testing.assert_allclose(X[:, 2], X[:, 1], rtol=1e-3, atol=1e-9)
        np.testing.assert_allclose(X[2, :], X[1, :], rtol=1e-3, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(a=st.floats(-0.8, 0.6), c=st.floats(-0.6, 0.9), method=st.sampled_from(["chebyshev", "exact"]))
def test_quasi_steady_lift_slope_is_two_pi_and_lift_is_up_for_positive_alpha(a, c, method):
    """Steady loads are ``-U^2 K2 y`` (the wake inflow vanishes); lift up = minus the force on h (down)."""
    rho, b = 1.1, 0.3
    L = aero_loads(b, a, max(c, a + 0.05), method, 10, rho)
    assert L.K2[0, 1] / (rho * b) == pytest.approx(2 * np.pi, rel=1e-12)  # dC_L/dalpha = 2 pi
    # moment about the elastic axis from lift at the quarter chord: nose up if the axis is aft of it
    assert -L.K2[1, 1] == pytest.approx(rho * b * b * 2 * np.pi * (a + 0.5), rel=1e-12, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(a=st.floats(-0.8, 0.3), dc=st.floats(0.05, 0.7))
def test_flap_down_gives_lift_up_and_nose_down_moment_as_thin_airfoil_theory(a, dc):
    """Glauert: C_L,beta = 2 (pi - th + sin th), C_m,c/4,beta = -sin th (1 - cos th)/2, cos th = -c."""
    c = min(a + dc, 0.95)
    rho, b = 1.225, 0.2
    th = np.arccos(-c)
    CL = 2 * (np.pi - th + np.sin(th))
    Cm_qc = -np.sin(th) * (1 - np.cos(th)) / 2
    L = theodorsen_loads(b, a, c, rho)
    assert L.K2[0, 2] / (rho * b) == pytest.approx(CL, rel=1e-12)  # lift up per flap down
    assert L.K2[0, 2] > 0
    # moment about the quarter chord (a = -1/2) from the generalized force on alpha
    M_ea = -L.K2[1, 2]  # per rho U^2 beta
    M_qc = M_ea - (a + 0.5) * b * L.K2[0, 2]
    assert M_qc / (2 * rho * b * b) == pytest.approx(Cm_qc, rel=1e-12)
    assert M_qc < 0  # nose down
    series = deformable_loads(b, a, c, 10, rho)
    assert series.K2[0, 2] > 0 and -series.K2[1, 2] - (a + 0.5) * b * series.K2[0, 2] < 0


def test_flap_function_T13_is_the_hinge_pitch_coupling():
    """T13 enters the apparent mass twice (rows alpha and beta): the matrix is symmetric only if it is right."""
    L = theodorsen_loads(0.127, -0.5, 0.5)
    assert L.M[2, 1] == pytest.approx(L.M[1, 2], rel=1e-12)


def test_peters_coefficients():
    inflow = peters_inflow(10)
    assert inflow.b_coef[-1] == 1 * (-1) ** 11
    assert inflow.b_coef[0] == pytest.approx(90.0)  # (N)! / (N-2)! for n = 1
    np.testing.assert_allclose(inflow.c_coef, 2 / np.arange(1, 11))
    assert finite_state_C(0.0, 10)[0] == pytest.approx(1.0)


@pytest.mark.parametrize("N,tol", [(4, 0.04), (8, 0.012), (10, 0.01)])
def test_finite_state_C_approaches_theodorsen(N, tol):
    k = np.logspace(np.log10(0.02), np.log10(2.0), 60)
    err = np.abs(finite_state_C(k, N) - theodorsen_C(k))
    assert err.max() < tol


def test_more_inflow_states_help_at_low_frequency():
    k = np.logspace(-2, -0.5, 30)
    e = [np.abs(finite_state_C(k, N) - theodorsen_C(k)).max() for N in (2, 4, 8)]
    assert e[0] > e[1] > e[2]


def test_chebyshev_map_reproduces_the_displacement():
    b, a, c = 0.127, -0.5, 0.5
    T = chebyshev_map(b, a, c, 400)
    x = np.linspace(-1, 1, 101)
    y = np.array([0.01, 0.02, 0.03])
    z_exact = y[0] + b * (x - a) * y[1] + b * (x - c) * (x > c) * y[2]
    assert np.max(np.abs(cheb.chebval(x, T @ y) - z_exact)) < 1e-5  # O(1/n) at the kink
    # and agrees with numpy's Chebyshev interpolant of the kinked flap shape
    ref = cheb.chebinterpolate(lambda x: np.maximum(x - c, 0.0), 2000)[:20]
    np.testing.assert_allclose(T[:20, 2] / b, ref, atol=2e-6)


@settings(max_examples=30, deadline=None)
@given(a=st.floats(-0.8, 0.4), dc=st.floats(0.1, 0.5), n=st.integers(3, 30), b=st.floats(0.05, 1.0))
def test_rigid_columns_equal_theodorsen_exactly(a, dc, n, b):
    c = min(a + dc, 0.95)
    cheb_l, exact = deformable_loads(b, a, c, n), theodorsen_loads(b, a, c)
    for name in ("M", "C1", "K2"):
        X, Y = getattr(cheb_l, name), getattr(exact, name)
        scale = np.abs(Y).max()
        np.testing.assert_allclose(X[:2, :2], Y[:2, :2], atol=1e-12 * scale)
    np.testing.assert_allclose(cheb_l.f1[:2], exact.f1[:2], atol=1e-12 * np.abs(exact.f1).max())
    np.testing.assert_allclose(cheb_l.qv[:2], exact.qv[:2], atol=1e-14)
    np.testing.assert_allclose(cheb_l.qd[:2], exact.qd[:2], atol=1e-14)


def test_flap_loads_converge_to_theodorsen_T_functions():
    b, a, c = 0.127, -0.5, 0.5
    exact = theodorsen_loads(b, a, c)
    errs = []
    for n in (10, 40, 160):
        L = deformable_loads(b, a, c, n)
        errs.append(max(np.abs(getattr(L, k) - getattr(exact, k)).max() / np.abs(getattr(exact, k)).max()
                        for k in ("M", "C1", "K2")))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.01
    assert errs[0] / errs[1] == pytest.approx(4, rel=0.2)  # O(1/n) from the kink


def test_truncated_series_overstates_flap_effectiveness():
    L10, ex = deformable_loads(0.127, -0.5, 0.5, 10), theodorsen_loads(0.127, -0.5, 0.5)
    assert 1.01 < L10.K2[1, 2] / ex.K2[1, 2] < 1.10  # pitching moment per flap angle


@pytest.mark.parametrize("method", ["chebyshev", "exact"])
def test_apparent_mass_symmetric_positive_definite(method):
    L = deformable_loads(0.127, -0.5, 0.5, 40) if method == "chebyshev" else theodorsen_loads(0.127, -0.5, 0.5)
    np.testing.assert_allclose(L.M, L.M.T, rtol=1e-10, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(L.M) > 0)


def test_bad_inputs():
    with pytest.raises(ValueError, match="n must be"):
        deformable_loads(0.1, -0.5, 0.5, n=1)
    with pytest.raises(ValueError, match="N must be"):
        peters_inflow(0)
    with pytest.raises(TypeError, match="N must be an integer"):
        peters_inflow(2.5)
    with pytest.raises(ValueError, match="hinge"):
        flap_functions(1.0, 0.0)
    with pytest.raises(ValueError, match="rho"):
        theodorsen_loads(0.1, -0.5, 0.5, rho=-1)


# -- many inflow states: exact rational arithmetic (tests/exact_peters.py), independent of the library --
@pytest.mark.parametrize("N", range(12, 21))
def test_many_inflow_states_build_with_exact_coefficients(N):
    """N >= 12 used to overflow (numpy int64 times a big factorial); b_n are exact integers."""
    inflow = peters_inflow(N)
    _, b, c = peters_exact(N)
    np.testing.assert_array_equal(inflow.b_coef, np.array(b, dtype=float))
    np.testing.assert_allclose(inflow.c_coef, np.array(c, dtype=float), rtol=1e-15)
    # A^-1 is moderate (entries of order N) although cond(A) is huge: A A^-1 = I to round-off of A
    assert np.abs(inflow.A_inv).max() < 3 * N
    resid = inflow.A_inv @ inflow.A - np.eye(N)
    assert np.abs(resid).max() < 1e-14 * np.abs(inflow.A).max() * N


@pytest.mark.parametrize("N,tol", [(12, 1e-7), (13, 1e-6), (14, 1e-5), (15, 1e-5)])
def test_finite_state_C_for_many_states_equals_exact_rational_evaluation(N, tol):
    for k in (0.05, 0.2, 0.5, 2.0):
        assert abs(finite_state_C(k, N)[0] - exact_C(k, N)) < tol


def test_closed_form_coefficients_stop_converging_beyond_N_10():
    """In exact arithmetic C_N(k) approaches Theodorsen up to N ~ 10, then departs (the paper uses N = 10)."""
    ks = (0.1, 0.2, 0.5)
    err = {N: max(abs(exact_C(k, N) - theodorsen_C(k)) for k in ks) for N in (8, 10, 12, 14)}
    assert err[10] < 0.01
    assert err[14] > 5 * err[10] and err[12] > err[10]


def test_wake_has_unstable_modes_from_N_16_exactly():
    """Exact Routh-Hurwitz count: stable wake up to N = 15, unstable eigenvalues from N = 16 on."""
    assert [unstable_wake_modes(N) for N in (10, 15)] == [0, 0]
    assert unstable_wake_modes(16) == 2


def test_model_refuses_N_with_an_unstable_or_ill_conditioned_wake():
    with pytest.raises(ValueError, match="unstable modes for N > 15"):
        AeroelasticModel(kind="rom", N=16, M=16)
    with pytest.raises(ValueError, match="kind='rom' with M=13"):
        AeroelasticModel(N=13)
    assert np.all(np.real(aero_eigenmodes(peters_inflow(15)).p) < 0)


@pytest.mark.parametrize("a, c, match", [(-0.5, 1.5, "inside the chord"), (math.nan, 0.5, "a must be finite"),
                                         (-0.5, -1.0, "inside the chord")])
def test_loads_refuse_a_hinge_outside_the_chord_or_a_non_finite_axis(a, c, match):
    for build in (lambda: deformable_loads(0.1, a, c), lambda: theodorsen_loads(0.1, a, c)):
        with pytest.raises(ValueError, match=match):
            build()
    with pytest.raises(ValueError, match="n must be"):
        chebyshev_map(0.1, -0.5, 0.5, 0)


def test_theodorsen_c_at_large_reduced_frequency_is_its_expansion():
    """k beyond where the Hankel functions overflow (scipy returns NaN from about 1e15): the large-k expansion
    1/2 + 1/(16 k^2) - i/(8 k), continuous with the exact form at the switch-over (k = 1e5)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        C = theodorsen_C(np.array([99999.0, 1e5, 1e16, 1e300]))
    assert np.all(np.isfinite(C))
    assert abs(C[0] - C[1]) < 1e-9
    k = np.array([1e3, 1e4])  # still the Hankel form in the code: the textbook expansion, to O(k^-3)
    np.testing.assert_allclose(theodorsen_C(k), 0.5 + 1 / (16 * k**2) - 1j / (8 * k), rtol=0, atol=1e-9)
    assert C[2] == pytest.approx(0.5 - 1.25e-17j, abs=1e-18) and C[3].real == 0.5 and abs(C[3].imag) < 1e-300
