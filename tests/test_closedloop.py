"""Closed loops: interconnect vs matrices, stability sweeps, freeplay LCO suppression."""

import control
import numpy as np
import pytest

from aeroctl.closedloop import (
    closed_loop,
    closed_loop_poles,
    first_loss_speed,
    pitch_response,
    simulate_freeplay,
    stable_ranges,
    stiffness_map,
    suppression_metrics,
)
from aeroctl.controllers import FlapController, design_lqg, design_lqr
from aeroctl.controllers.lqr import LQR_DESIGN_RATIO
from aeroctl.flutter import flutter_speed
from aeroctl.model import AeroelasticModel

MODEL = AeroelasticModel()
UF = flutter_speed(MODEL).speed_m_s  # open-loop flutter speed of the plant [m/s]


@pytest.fixture(scope="module")
def lqr():
    return design_lqr(MODEL, LQR_DESIGN_RATIO * UF)


def _zero_controller():
    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)), np.zeros((1, 3)),
                     inputs=["h", "alpha", "beta"], outputs=["hinge_moment"])
    return FlapController(sys=sys, kind="lqg", design_speed_m_s=1.0, model=MODEL)


def test_interconnect_matches_closed_loop_matrix(lqr):
    cl = closed_loop(lqr, 30.0)
    assert "hinge_moment" in cl.output_labels and cl.input_labels == ["hinge_disturbance", "gust"]
    a = np.sort_complex(np.linalg.eigvals(cl.A))
    b = np.sort_complex(closed_loop_poles(lqr, 30.0))
    assert np.allclose(a, b, rtol=1e-6, atol=1e-6)


def test_zero_controller_recovers_the_open_loop_flutter_speed():
    Uf = first_loss_speed(_zero_controller(), U_max=40.0, dU=0.1)
    assert Uf == pytest.approx(flutter_speed(MODEL).speed_m_s, abs=1e-5)


def test_stable_ranges_report_an_unstable_start():
    model0 = MODEL.with_(flap_stiffness=0.0)  # no flap spring: open loop unstable from 6.3 m/s
    r = stable_ranges(_zero_controller(), model0, U_min=1.0, U_max=10.0, dU=0.05)
    assert r[0][0] == 1.0 and r[0][1] == pytest.approx(flutter_speed(model0).speed_m_s, abs=1e-4)


def test_pitch_response_decays_and_starts_with_the_gain(lqr):
    r = pitch_response(lqr, 20.0, t_end=3.0)
    u = r.outputs[r.output_labels.index("hinge_moment")]
    alpha = r.outputs[r.output_labels.index("alpha")]
    assert u[0] == pytest.approx(lqr.sys.D[0, 1] * np.radians(1.0))
    assert abs(alpha[-1]) < 1e-3 * abs(alpha[0])


def test_stiffness_map_shape_and_sign(lqr):
    m = stiffness_map(lqr, [10.0, 20.0], [0.0, 1.0])
    assert m.shape == (2, 2) and np.all(m < 0)


def test_suppression_metrics_on_a_synthetic_signal():
    t = np.arange(0, 6, 1e-3)
    beta = np.where(t < 2, 2 * np.sin(2 * np.pi * 5 * t), 0.0)
    m = suppression_metrics(t, beta, np.zeros_like(t), t_on=2.0)
    assert m["rms_beta_deg_before"] == pytest.approx(np.sqrt(2), rel=1e-2)
    assert m["rms_beta_deg_after"] == 0.0
    assert 0.0 <= m["time_to_suppress_s"] < 0.5


@pytest.fixture(scope="module")
def lqg():
    return design_lqg(MODEL, LQR_DESIGN_RATIO * UF, U_observer=UF)


def test_lco_suppression_on_the_freeplay_plant(lqg):
    """At 0.49 U_f with a +/-2.12 deg gap the LCO (RMS beta > 1 deg) drops below 0.1 deg RMS
    within 3 s, with |hinge moment| <= 0.1 N m/m (LQG sampled at 1 kHz, saturated): a 20-fold reduction."""
    run = simulate_freeplay(lqg, 0.49 * UF, gap_deg=2.12, t_settle=10.0, t_on=2.0, t_end=5.5)
    m = run.metrics
    assert m["rms_beta_deg_before"] > 1.0
    assert m["rms_beta_deg_after"] < 0.1
    assert m["rms_beta_deg_after"] < m["rms_beta_deg_before"] / 20
    assert m["time_to_suppress_s"] is not None and m["time_to_suppress_s"] < 3.0
    assert m["peak_hinge_moment_Nm_per_m"] <= 0.1 + 1e-12


def test_open_loop_lco_persists_without_control():
    run = simulate_freeplay(_zero_controller(), 0.49 * UF, t_settle=10.0, t_on=2.0, t_end=4.0)
    m = run.metrics
    assert m["rms_beta_deg_after"] > 1.0 and m["time_to_suppress_s"] is None


def test_bad_input(lqr):
    with pytest.raises(ValueError, match="t_on"):
        simulate_freeplay(lqr, 10.0, t_on=5.0, t_end=4.0)
    with pytest.raises(ValueError):
        simulate_freeplay(lqr, 10.0, hinge_limit=0.0)
    with pytest.raises(ValueError, match="no signal"):
        closed_loop_poles(lqr, 10.0, MODEL.with_(kind="rom", M=4))
    with pytest.raises(TypeError):
        closed_loop_poles("K", 10.0)
    with pytest.raises(ValueError):
        stable_ranges(lqr, U_min=5.0, U_max=4.0)
