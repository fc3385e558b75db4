"""Aerodynamics against independent facts: Theodorsen's C(k) and T-functions,
Peters' finite-state C(k), and the deformable-airfoil loads."""

import numpy as np
import numpy.polynomial.chebyshev as cheb
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroctl.aero.loads import chebyshev_map, deformable_loads, theodorsen_loads
from aeroctl.aero.peters import finite_state_C, peters_inflow
from aeroctl.aero.theodorsen import flap_functions, theodorsen_C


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


def test_flap_functions_identities():
    T = flap_functions(0.5, -0.5)
    assert T[6] == T[2]
    assert T[13] == pytest.approx(-(T[7] + (0.5 + 0.5) * T[1]) / 2)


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
