"""The validation table in designs/model.md is generated, and current."""

import math
import pathlib

import numpy as np
import pytest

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
