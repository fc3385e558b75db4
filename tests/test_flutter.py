"""Linear flutter against the paper (Figs. 3, 4 and the text) with stated tolerances."""

import numpy as np
import pytest

from aeroctl.flutter import convergence_study, eigen_sweep, flutter_speed, spectral_abscissa
from aeroctl.model import AeroelasticModel

PAPER_U_F = 23.81  # m/s, Peters N = 10, n = 10
PAPER_OMEGA_F = 38.5  # rad/s
PAPER_RATIO_N2 = 0.915  # Fig. 3


@pytest.fixture(scope="module")
def flutter10(peters10):
    return flutter_speed(peters10)


def test_flutter_speed_and_frequency_match_the_paper(flutter10):
    assert flutter10.speed_m_s == pytest.approx(PAPER_U_F, rel=0.02)
    assert flutter10.frequency_rad_s == pytest.approx(PAPER_OMEGA_F, rel=0.015)
    assert flutter10.frequency_hz == pytest.approx(flutter10.frequency_rad_s / (2 * np.pi))


def test_flutter_branch_is_plunge_dominated(flutter10):
    assert flutter10.branch == "plunge"
    content = flutter10.modal_content
    assert max(content, key=content.get) == "h"
    assert sum(content.values()) == pytest.approx(1.0)


def test_flutter_speed_is_a_root_not_a_grid_point(peters10, flutter10):
    U = flutter10.speed_m_s
    assert abs(spectral_abscissa(peters10, U)) < 1e-6  # eigenvalue noise of an ill-conditioned A
    assert spectral_abscissa(peters10, U * (1 - 1e-4)) < 0 < spectral_abscissa(peters10, U * (1 + 1e-4))
    other = flutter_speed(peters10, dU=0.37, U_min=0.9)
    assert other.speed_m_s == pytest.approx(U, rel=1e-6)  # limited by eigenvalue round-off


def test_peters_N2_ratio_matches_fig3(flutter10):
    r = flutter_speed(AeroelasticModel(N=2)).speed_m_s / flutter10.speed_m_s
    assert r == pytest.approx(PAPER_RATIO_N2, abs=0.01)


def test_static_correction_at_M2_within_one_percent(flutter10):
    u = flutter_speed(AeroelasticModel(kind="rom-sc", M=2)).speed_m_s
    assert u == pytest.approx(flutter10.speed_m_s, rel=0.01)


def test_rom_M4_agrees_with_full_model(flutter10):
    f = flutter_speed(AeroelasticModel(kind="rom", M=4))
    assert f.speed_m_s == pytest.approx(flutter10.speed_m_s, rel=1e-3)
    assert f.branch == "plunge"


def test_static_correction_improves_on_plain_rom_at_M2(flutter10):
    ref = flutter10.speed_m_s
    plain = flutter_speed(AeroelasticModel(kind="rom", M=2)).speed_m_s
    sc = flutter_speed(AeroelasticModel(kind="rom-sc", M=2)).speed_m_s
    assert abs(sc / ref - 1) < abs(plain / ref - 1)


def test_convergence_study_shape():
    study = convergence_study(orders=range(2, 5))
    assert set(study["rom"]) == {2, 3, 4}
    assert study["peters"][4] == pytest.approx(
        flutter_speed(AeroelasticModel(N=4)).speed_m_s / study["reference_speed_m_s"])


def test_eigen_sweep_labels_and_continuity():
    m = AeroelasticModel(kind="rom", M=4)
    sweep = eigen_sweep(m, np.linspace(1, 30, 120))
    assert sorted(l for l in sweep.labels if not l.startswith("aero")) == sorted(
        ["plunge", "plunge*", "torsion", "torsion*", "flap", "flap*"])
    assert sum(l.startswith("aero") for l in sweep.labels) == 4  # d1..d4 of Fig. 4
    j = sweep.labels.index("plunge")
    crossing = sweep.U[np.argmax(sweep.eigenvalues[:, j].real > 0)]
    assert crossing == pytest.approx(flutter_speed(m).speed_m_s, abs=0.3)
    steps = np.abs(np.diff(sweep.eigenvalues, axis=0))
    assert steps.max() < 5.0  # no branch jumps


def test_flutter_bad_input(peters10):
    with pytest.raises(ValueError, match="U_max"):
        flutter_speed(peters10, U_max=0.1, U_min=0.5)
    with pytest.raises(ValueError, match="no flutter"):
        flutter_speed(peters10, U_max=10.0)
    with pytest.raises(ValueError, match="increasing"):
        eigen_sweep(peters10, [3.0, 2.0])
