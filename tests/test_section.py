"""Typical section: the paper's Table 1, mass/stiffness/damping properties, bad input."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from aeroctl.section import TypicalSection

TABLE1_HZ = {"h": 4.455, "alpha": 9.218, "beta": 19.442}  # paper Table 1, numerical


def test_table1_coupled_frequencies_within_0p1_percent(wing):
    f = wing.frequencies_hz()
    assert wing.mode_labels() == ["h", "alpha", "beta"]
    for value, ref in zip(f, TABLE1_HZ.values()):
        assert value == pytest.approx(ref, rel=1e-3)


def test_printed_inertias_and_mass_ratio(wing):
    # the paper prints S_alpha, S_beta, I_alpha, I_beta and kappa computed from x, r, m
    assert wing.S_alpha == pytest.approx(0.08587, rel=2e-3)
    assert wing.S_beta == pytest.approx(0.00395, rel=2e-3)
    assert wing.I_alpha == pytest.approx(0.01347, rel=2e-3)
    assert wing.I_beta == pytest.approx(0.0003264, rel=2e-3)
    assert wing.kappa == pytest.approx(0.03984, rel=1e-3)


def test_mass_matrix_symmetric_positive_definite(wing):
    M = wing.mass_matrix
    np.testing.assert_allclose(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_modal_damping_reproduces_the_three_ratios(wing):
    M, C, K = wing.mass_matrix, wing.damping_matrix, wing.stiffness_matrix()
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    s = np.linalg.eigvals(A)
    s = s[s.imag > 0]
    s = s[np.argsort(np.abs(s))]
    zeta = -s.real / np.abs(s)
    np.testing.assert_allclose(zeta, [wing.zeta_h, wing.zeta_alpha, wing.zeta_beta], rtol=1e-10)
    np.testing.assert_allclose(np.abs(s), wing.in_vacuo_modes()[0], rtol=1e-10)


def test_flap_stiffness_switch(wing):
    assert wing.stiffness_matrix(0.0)[2, 2] == 0.0
    assert wing.stiffness_matrix(0.5)[2, 2] == pytest.approx(0.5 * wing.K_beta)
    w, _ = scipy.linalg.eigh(wing.stiffness_matrix(0.0), wing.mass_matrix)
    assert abs(w[0]) < 1e-9  # a free flap: rigid-body mode


def test_immutable(wing):
    with pytest.raises(dataclasses.FrozenInstanceError):
        wing.b = 1.0


BAD = [
    ("b", 0.0), ("b", -1.0), ("b", math.nan), ("m", 0.0), ("m_h", 1.0), ("a", 1.0), ("a", -1.5),
    ("c", 1.0), ("c", -0.6), ("r_alpha", 0.0), ("r_beta", -0.1), ("K_h", 0.0), ("K_alpha", -1.0),
    ("K_beta", 0.0), ("zeta_h", -0.1), ("zeta_alpha", 1.0), ("zeta_beta", math.inf),
    ("x_alpha", 5.0), ("x_alpha", math.nan),
]


@pytest.mark.parametrize("name,value", BAD, ids=[f"{n}={v}" for n, v in BAD])
def test_bad_parameters_are_refused(name, value):
    with pytest.raises(ValueError, match=name if name != "x_alpha" or value != 5.0 else "positive definite"):
        TypicalSection(**{name: value})


def test_non_number_is_a_type_error():
    with pytest.raises(TypeError, match="b must be a real number"):
        TypicalSection(b="0.1")
    with pytest.raises(ValueError, match="flap_stiffness"):
        TypicalSection().stiffness_matrix(-1)
