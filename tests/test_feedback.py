"""Linear loop algebra: interconnect vs matrices, stability sweeps, the controller container."""

import math

import control
import numpy as np
import pytest
from conftest import U_F_PIN_RTOL

from aeroctl._ranges import speed_ranges
from aeroctl.controllers import design_lqr
from aeroctl.controllers.lqr import LQR_DESIGN_RATIO
from aeroctl.feedback import (
    FlapController,
    closed_loop,
    closed_loop_poles,
    first_loss_speed,
    pitch_response,
    siso_root_locus,
    stable_ranges,
    stiffness_map,
)
from aeroctl.flutter import flutter_speed
from aeroctl.loop import DigitalLoop, Servo
from aeroctl.model import AeroelasticModel
from aeroctl.section import TypicalSection

MODEL = AeroelasticModel()


@pytest.fixture(scope="module")
def lqr(U_f_peters):
    return design_lqr(MODEL, LQR_DESIGN_RATIO * U_f_peters)


def _zero_controller(model=MODEL):
    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)), np.zeros((1, 3)),
                     inputs=["h", "alpha", "beta"], outputs=["hinge_moment"])
    return FlapController(sys=sys, kind="custom", design_speed_m_s=1.0, model=model)


def test_interconnect_matches_closed_loop_matrix(lqr):
    """Two constructions of the same loop (named-signal interconnect, block matrix) have the same poles."""
    cl = closed_loop(lqr, 30.0)
    assert "hinge_moment" in cl.output_labels and cl.input_labels == ["hinge_disturbance", "gust"]
    a = np.sort_complex(np.linalg.eigvals(cl.A))
    b = np.sort_complex(closed_loop_poles(lqr, 30.0))
    assert np.allclose(a, b, rtol=1e-6, atol=1e-7 * np.abs(b).max())  # poles up to 4e3 1/s, ill-conditioned


def test_zero_controller_recovers_the_open_loop_flutter_speed(U_f_peters):
    assert first_loss_speed(_zero_controller(), U_max=40.0, dU=0.1) == pytest.approx(U_f_peters, rel=U_F_PIN_RTOL)


def test_stable_ranges_report_an_unstable_start():
    model0 = MODEL.with_(flap_stiffness=0.0)  # no flap spring: the open loop is unstable at low speed
    r = stable_ranges(_zero_controller(model0), U_min=1.0, U_max=10.0, dU=0.05)
    assert r[0][0] == 1.0 and r[0][1] == pytest.approx(flutter_speed(model0).speed_m_s, abs=1e-4)


def test_the_shared_sweep_finds_the_known_edges_of_a_sine():
    """sin >= 0 on [1, pi] and [2 pi, 3 pi], < 0 on [pi, 2 pi] and [3 pi, 10]: edges to xtol, ends as given."""
    up = speed_ranges(math.sin, lambda v: v >= 0, 1.0, 10.0, 0.1, xtol=1e-9)
    down = speed_ranges(math.sin, lambda v: v < 0, 1.0, 10.0, 0.1, xtol=1e-9)
    assert len(up) == 2 and len(down) == 2
    assert up[0][0] == 1.0 and down[1][1] == 10.0
    edges = [up[0][1], up[1][0], up[1][1]]
    assert edges == pytest.approx([math.pi, 2 * math.pi, 3 * math.pi], abs=1e-8)
    assert [down[0][0], down[0][1], down[1][0]] == pytest.approx(edges, abs=1e-8)
    assert speed_ranges(math.sin, lambda v: v >= 0, 3.5, 6.0, 0.1, xtol=1e-9) == []  # never holds
    with pytest.raises(ValueError, match="must exceed"):
        speed_ranges(math.sin, lambda v: v >= 0, 2.0, 2.0, 0.1, xtol=1e-9)
    with pytest.raises(ValueError, match="dU"):
        speed_ranges(math.sin, lambda v: v >= 0, 1.0, 2.0, 0.0, xtol=1e-9)


def test_pitch_response_starts_with_the_gain_and_decays(lqr):
    r = pitch_response(lqr, 20.0, t_end=3.0)
    u = r.outputs[r.output_labels.index("hinge_moment")]
    alpha = r.outputs[r.output_labels.index("alpha")]
    assert u[0] == pytest.approx(lqr.sys.D[0, 1] * math.radians(1.0))  # u = -K x at t = 0
    assert abs(alpha[-1]) < 1e-3 * abs(alpha[0])


def test_stiffness_map_shape_and_sign(lqr):
    m = stiffness_map(lqr, [10.0, 20.0], [0.0, 1.0])
    assert m.shape == (2, 2) and np.all(m < 0)


def test_siso_root_locus_starts_at_the_open_loop_poles(rom4):
    rl = siso_root_locus(rom4, 20.0, "alpha", np.linspace(0, 5, 20))
    assert np.sort_complex(rl["loci"][0]) == pytest.approx(np.sort_complex(rom4.eigenvalues(20.0)), abs=1e-6)
    assert rl["stable"][0] is True  # below the flutter speed the open loop is stable
    with pytest.raises(ValueError, match="signal"):
        siso_root_locus(rom4, 20.0, "lift", [0, 1])
    with pytest.raises(ValueError, match="gains"):
        siso_root_locus(rom4, 20.0, "alpha", [1, 0])


def test_save_and_load_keep_the_loop_and_name_the_file(tmp_path, lqr):
    loop = DigitalLoop(Ts=1e-3, delay_samples=1, servo=Servo.first_order(5e-3))
    c = lqr.with_(loop=loop)
    written = c.save(tmp_path / "ctrl.txt")
    assert written.endswith("ctrl.txt.npz")
    back = FlapController.load(written)
    assert back.loop == loop and back.inputs == c.inputs
    assert np.allclose(back.sys.D, c.sys.D)
    Kd = control.c2d(control.ss([[-1.0]], [[1.0, 0, 0]], [[1.0]], [[0.0, 0, 0]]), 1e-3)
    disc = FlapController(sys=control.ss(Kd.A, Kd.B, Kd.C, Kd.D, 1e-3, inputs=["h", "alpha", "beta"],
                                         outputs=["hinge_moment"]), kind="custom", design_speed_m_s=10.0,
                          model=MODEL, loop=loop)
    back = FlapController.load(disc.save(tmp_path / "d.npz"))
    assert back.is_discrete and back.sys.dt == pytest.approx(1e-3)


def test_bad_input(lqr):
    with pytest.raises(ValueError, match="no signal"):
        closed_loop_poles(lqr, 10.0, MODEL.with_(kind="rom", M=4))
    with pytest.raises(TypeError):
        closed_loop_poles("K", 10.0)
    with pytest.raises(ValueError):
        stable_ranges(lqr, U_min=5.0, U_max=4.0)
    Kd = control.ss([], [], [], [[1.0, 0, 0]], 1e-3, inputs=["h", "alpha", "beta"], outputs=["hinge_moment"])
    with pytest.raises(ValueError, match="loop"):
        FlapController(sys=Kd, kind="custom", design_speed_m_s=1.0, model=MODEL)
    with pytest.raises(ValueError, match="kind"):
        FlapController(sys=lqr.sys, kind="pid", design_speed_m_s=1.0, model=MODEL)


def test_a_locked_flap_cannot_be_controlled():
    locked = AeroelasticModel(TypicalSection(flap_locked=True))
    with pytest.raises(ValueError, match="locked"):
        design_lqr(locked, 10.0)
    sys = control.ss([], [], [], [[0.0, 0.0]], inputs=["h", "alpha"], outputs=["hinge_moment"])
    with pytest.raises(ValueError, match="locked"):
        FlapController(sys=sys, kind="custom", design_speed_m_s=1.0, model=locked)
