"""The validation table in designs/model.md is generated, and current."""

import math
import pathlib
import re

import numpy as np
import pytest
import scipy.linalg

import aeroctl.validation as validation
from aeroctl.model import AeroelasticModel
from aeroctl.section import TypicalSection
from aeroctl.validation import validation_markdown, validation_record

DESIGN = pathlib.Path(__file__).resolve().parents[1] / "designs" / "model.md"


@pytest.fixture(scope="module")
def record():
    return validation_record()


def test_design_note_table_is_current(record):
    text = DESIGN.read_text()
    table = text.split("<!-- validation:begin -->\n", 1)[1].split("<!-- validation:end -->", 1)[0]
    assert table == validation_markdown(record), (
        "designs/model.md is stale: run `aeroctl validate --update designs/model.md`")


def test_record_agrees_with_exact_theory(record):
    fs, exact = record["flutter_peters_N10_exact_flap"], record["theodorsen_exact_flap"]
    assert fs["speed_m_s"] == pytest.approx(exact[0], rel=0.003)
    assert fs["frequency_rad_s"] == pytest.approx(exact[1], rel=0.005)


def test_record_classical_2dof_agrees_with_exact_theory(record):
    peters, exact = record["classical_2dof"]["peters_N10"], record["classical_2dof"]["theodorsen"]
    assert exact[0] == pytest.approx(2.1839, abs=2e-4)  # the independent determinant of tests/test_flutter.py
    assert peters[0] == pytest.approx(exact[0], rel=0.003)


def test_record_inflow_states_show_the_closed_form_optimum_near_N_10(record):
    err = {N: d["max_abs_C_error"] for N, d in record["inflow_states"].items()}
    assert min(err, key=err.get) == 10


def test_frequencies_are_labelled_by_mode_not_by_rank():
    """With a plunge spring 5x stiffer the uncoupled plunge frequency (sqrt(K_h/m_h)) lies above the pitch
    one: the record's f_h is the coupled frequency nearest it, above f_alpha (not the lowest frequency)."""
    s = TypicalSection()
    stiff = s.replace(K_h=5.0 * s.K_h)
    f = validation_record(stiff)["frequencies_hz"]
    uncoupled_h = math.sqrt(stiff.K_h / stiff.m_h) / (2 * math.pi)
    coupled = stiff.frequencies_hz()
    assert f["h"] == coupled[np.argmin(np.abs(coupled - uncoupled_h))] and f["h"] > f["alpha"]


def _search_limit(section):
    """``max(100 m/s, 10 b omega_max)``, ``omega_max`` the highest in-vacuo frequency from ``K y = omega^2 M y``."""
    model = AeroelasticModel(section=section)
    w2 = scipy.linalg.eigh(section.stiffness_matrix(model.flap_stiffness), section.mass_matrix, eigvals_only=True)
    return max(100.0, 10.0 * section.b * math.sqrt(w2.max()))


@pytest.fixture
def flutter_calls(monkeypatch):
    """Count the flutter searches of validation_record; no Theodorsen solve may start."""
    calls, real = [], validation.flutter_speed

    def counted(model, *args, **kwargs):
        calls.append(model)
        return real(model, *args, **kwargs)

    def refused(*args, **kwargs):
        raise AssertionError("validation_record went on to the Theodorsen solution")

    monkeypatch.setattr(validation, "flutter_speed", counted)
    monkeypatch.setattr(validation, "theodorsen_flutter", refused)
    return calls


def test_a_wing_that_diverges_before_it_flutters_is_refused_at_once(flutter_calls):
    """Plunge spring 30x stiffer: the first instability is static divergence. Its speed is checked against the
    quasi-steady static problem ``det(K_s + U^2 K2) = 0`` (a steady state has no inflow, lambda = 0), solved
    here as a generalised eigenvalue problem; the limit against the in-vacuo frequencies."""
    s = TypicalSection()
    stiff = s.replace(K_h=30.0 * s.K_h)
    with pytest.raises(ValueError, match=r"no flutter found.*static divergence.*not flutter") as info:
        validation_record(stiff)
    msg = str(info.value)
    assert len(flutter_calls) == 1  # failed on the first flutter search
    model = AeroelasticModel(section=stiff)
    lam = scipy.linalg.eigvals(stiff.stiffness_matrix(model.flap_stiffness), -model.loads.K2)
    lam = lam[np.isfinite(lam) & (np.abs(lam.imag) < 1e-9 * np.abs(lam)) & (lam.real > 0)].real
    U_D = math.sqrt(lam.min())
    assert float(re.search(r"divergence at ([0-9.]+) m/s", msg).group(1)) == pytest.approx(U_D, abs=0.006)
    limit = _search_limit(stiff)
    assert limit > 2 * U_D  # the divergence lies well inside the search range
    assert float(re.search(r"= ([0-9.]+) m/s", msg).group(1)) == pytest.approx(limit, abs=0.06)
    assert "needs a wing whose first instability below that limit is flutter" in msg and "eigen_sweep" in msg


def test_a_wing_stable_up_to_the_search_limit_is_refused_at_once(flutter_calls):
    """Locked flap, centre of mass ahead of the elastic axis at the quarter chord (x_alpha < 0): the classical
    mass-balanced section, which neither flutters nor diverges."""
    balanced = TypicalSection().replace(flap_locked=True, x_alpha=-0.1)
    limit = _search_limit(balanced)
    with pytest.raises(ValueError, match=r"no flutter found up to U_max=") as info:
        validation_record(balanced)
    msg = str(info.value)
    assert len(flutter_calls) == 1
    assert float(re.search(r"= ([0-9.]+) m/s\)", msg).group(1)) == pytest.approx(limit, abs=0.06)
    assert "flutter_speed(model, U_max=...)" in msg and isinstance(info.value.__cause__, ValueError)
