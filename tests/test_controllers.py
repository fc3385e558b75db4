"""LQR / LQG / H-infinity designs: closed-loop poles at the claimed speeds, verified Hinf norm, I/O."""

import json
import math
import pathlib

import numpy as np
import pytest
from conftest import U_F_PETERS

from aeroctl.controllers import FlapController, design_hinf, design_lqg, design_lqr, generalized_plant
from aeroctl.controllers.hinf import HINF_DESIGN_RATIO
from aeroctl.controllers.hinf_loop import design_hinf_digital
from aeroctl.controllers.lqr import LQR_DESIGN_RATIO
from aeroctl.feedback import closed_loop_poles, stable_ranges
from aeroctl.model import AeroelasticModel
from aeroctl.norms import hinf_norm

MODEL = AeroelasticModel()
UF = U_F_PETERS  # open-loop flutter speed of the plant [m/s] (pinned, measured; checked in test_flutter)


@pytest.fixture(scope="module")
def lqr():
    return design_lqr(MODEL, LQR_DESIGN_RATIO * UF)


@pytest.fixture(scope="module")
def hinf():
    return design_hinf(MODEL, HINF_DESIGN_RATIO * UF)


def _max_re(ctrl, U, model=MODEL):
    return float(np.max(closed_loop_poles(ctrl, U, model).real))


def test_lqr_is_stable_at_its_design_speed_and_reads_every_state(lqr):
    assert lqr.inputs == MODEL.state_names
    assert _max_re(lqr, lqr.design_speed_m_s) < 0
    assert np.max(MODEL.eigenvalues(lqr.design_speed_m_s).real) > 0  # the plant alone flutters there


def test_claimed_stable_ranges_hold_from_the_poles(lqr):
    """Every claimed interval is stable at 40 interior speeds; each claimed edge is a real crossing."""
    ranges = stable_ranges(lqr, U_max=45.0, dU=0.05)
    assert ranges and ranges[0][0] == pytest.approx(1.0)
    for lo, hi in ranges:
        for U in np.linspace(lo, hi, 42)[1:-1]:
            assert _max_re(lqr, U) < 0
        if hi < 45.0:
            assert _max_re(lqr, hi + 1e-3) > 0 > _max_re(lqr, hi - 1e-3)
    assert ranges[-1][1] > 1.35 * UF  # the fixed gain holds the flutter mode beyond 1.35 U_f


def test_lqg_reads_only_the_measured_signals_and_stabilizes_at_design():
    c = design_lqg(MODEL, LQR_DESIGN_RATIO * UF, U_observer=UF)
    assert c.inputs == ["h", "alpha", "beta"]
    assert c.sys.nstates == len(MODEL.state_names)
    assert _max_re(c, c.design_speed_m_s) < 0
    assert _max_re(c, UF * 1.2) < 0


def test_hinf_achieved_norm_equals_what_is_reported(hinf):
    """Rebuild the closed loop from the saved controller and measure its norm independently."""
    info = hinf.info
    P = generalized_plant(MODEL, hinf.design_speed_m_s, info["weights"])
    CL = P.lft(hinf.sys, nu=1, ny=3)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    w = np.linspace(0.5, 2.0, 3001) * info["omega_peak_rad_s"]
    peak = max(np.linalg.svd(CL.C @ np.linalg.solve(1j * x * np.eye(CL.nstates) - CL.A, CL.B) + CL.D,
                             compute_uv=False)[0] for x in w)
    assert peak == pytest.approx(info["gamma_achieved"], rel=1e-4)
    assert hinf_norm(CL).system_norm == pytest.approx(info["gamma_achieved"], rel=1e-3)
    assert info["gamma_achieved"] <= info["gamma_reported"] * (1 + 1e-3)
    assert info["gamma_reported"] >= info["gamma_opt"]


def test_hinf_stable_at_design_speed(hinf):
    assert _max_re(hinf, hinf.design_speed_m_s) < 0


def test_save_load_round_trip(tmp_path, hinf):
    path = tmp_path / "k.npz"
    hinf.save(path)
    back = FlapController.load(path)
    assert back.kind == "hinf" and back.inputs == hinf.inputs
    assert back.model == hinf.model
    assert np.allclose(back.sys.A, hinf.sys.A) and back.info["gamma_achieved"] == hinf.info["gamma_achieved"]


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="unknown weight"):
        design_lqr(MODEL, 30.0, {"gamma": 1.0})
    with pytest.raises(ValueError):
        design_lqr(MODEL, 30.0, {"alpha": -1.0})
    with pytest.raises(TypeError):
        design_lqr("wing", 30.0)
    with pytest.raises(ValueError):
        design_lqr(MODEL, 0.0)
    with pytest.raises(ValueError, match="unknown H-infinity weight"):
        design_hinf(MODEL, 30.0, {"foo": 1.0})
    with pytest.raises(ValueError, match="back-off"):
        design_hinf(MODEL, 30.0, factors=(0.5,))
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(2))
    with pytest.raises(ValueError, match="not a controller"):
        FlapController.load(bad)
    assert math.isfinite(UF)


def test_a_controller_file_missing_a_field_is_refused_in_one_line(tmp_path, lqr):
    path = pathlib.Path(lqr.save(tmp_path / "k.npz"))
    with np.load(path) as f:
        parts = {k: f[k] for k in f.files}
    meta = json.loads(str(parts["meta"]))
    del meta["design_speed_m_s"]
    parts["meta"] = np.array(json.dumps(meta))
    np.savez(path, **parts)
    with pytest.raises(ValueError, match="not a controller file"):
        FlapController.load(path)


def test_hinf_digital_refuses_a_bad_band_or_backoff_before_designing():
    with pytest.raises(ValueError, match="stable_band"):
        design_hinf_digital(MODEL, 20.0, stable_band=(10.0,))
    with pytest.raises(ValueError, match="stable_band"):
        design_hinf_digital(MODEL, 20.0, stable_band=None)
    with pytest.raises(ValueError, match="back-off"):
        design_hinf_digital(MODEL, 20.0, factors=(1.0, 1.2))
