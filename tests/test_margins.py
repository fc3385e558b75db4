"""Clearance analysis: every margin checked by brute force on an independently built loop.

* gain margins: the controller's output scaled by the margin (a new
  controller, closed with :func:`aeroctl.sampled.closed_loop_matrix`, no
  frequency response involved) is marginally stable;
* phase margin: the broken loop closed through ``exp(+-j PM)`` has a pole
  on the unit circle;
* delay margin: the plant resampled with an extra fractional input delay
  (modified z-transform: two ZOH pieces from one matrix exponential each)
  becomes marginally stable near the margin;
* stability: the sampled analysis against a time simulation of the exact
  plant (servo in series, delay line, saturation) by ``simulate_loop``.
"""

import math

import control
import numpy as np
import pytest
import scipy.linalg
from conftest import U_F_PETERS

from aeroctl.clearance import WORST_KEYS, clearance, stable_ranges, worst_case
from aeroctl.controllers import design_lqr
from aeroctl.controllers.digital import design_clearance_lqg
from aeroctl.controllers.lqr import LQR_DESIGN_RATIO
from aeroctl.loop import DigitalLoop
from aeroctl.lti import to_statespace
from aeroctl.margins import loop_margins, min_damping
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import broken_loop, closed_loop_poles, modal_equivalent, sampled_controller
from aeroctl.simulate import LinearPolicy, loop_plant, simulate_loop

MODEL = AeroelasticModel()


@pytest.fixture(scope="module")
def dlqg():
    return design_clearance_lqg(MODEL, U_F_PETERS)


def _rho(controller, U, model=MODEL):
    return float(np.abs(closed_loop_poles(controller, U, model)).max())


def _scaled(controller, k):
    s = controller.sys
    sys = control.ss(s.A, s.B, k * s.C, k * s.D, s.dt, inputs=s.input_labels, outputs=s.output_labels)
    return controller.with_(sys=sys)


@pytest.mark.parametrize("ratio", [0.5, 1.2])
def test_gain_margins_by_scaling_the_controller(dlqg, ratio):
    U = ratio * U_F_PETERS
    m = loop_margins(dlqg, U)
    assert m["stable"]
    k_up = 10 ** (m["gain_margin_up_dB"] / 20)
    assert _rho(_scaled(dlqg, k_up * 0.99), U) < 1 < _rho(_scaled(dlqg, k_up * 1.01), U)
    if math.isfinite(m["gain_margin_down_dB"]):
        k_lo = 10 ** (-m["gain_margin_down_dB"] / 20)
        assert _rho(_scaled(dlqg, k_lo * 1.01), U) < 1 < _rho(_scaled(dlqg, k_lo * 0.99), U)
    else:  # no lower limit: the loop stays stable down to a tenth of the gain
        assert _rho(_scaled(dlqg, 0.1), U) < 1


def test_above_flutter_the_gain_margin_is_two_sided(dlqg):
    m = loop_margins(dlqg, 1.2 * U_F_PETERS)
    assert math.isfinite(m["gain_margin_down_dB"])  # without feedback the wing flutters
    assert _rho(_scaled(dlqg, 1e-3), 1.2 * U_F_PETERS) > 1


@pytest.mark.parametrize("ratio", [0.5, 1.0])
def test_phase_margin_puts_a_pole_on_the_unit_circle(dlqg, ratio):
    U = ratio * U_F_PETERS
    m = loop_margins(dlqg, U)
    L = broken_loop(dlqg, U)
    pm = math.radians(m["phase_margin_deg"])
    radius = [np.abs(np.linalg.eigvals(L.A - np.exp(1j * s * pm) * L.B @ L.C)).max() for s in (1, -1)]
    assert min(abs(r - 1) for r in radius) < 1e-6
    smaller = [np.abs(np.linalg.eigvals(L.A - np.exp(1j * s * 0.9 * pm) * L.B @ L.C)).max() for s in (1, -1)]
    assert max(smaller) < 1


def _delayed_plant(U, loop, extra_s):
    """Modal plant + servo, sampled with an extra input delay ``extra_s`` on top of the loop's whole samples."""
    P = loop.replace(Ts=0.0, delay_samples=0).discretize(to_statespace(modal_equivalent(MODEL), U))
    A, b, C = P.A, P.B[:, :1], P.C
    Ts, n = loop.Ts, A.shape[0]
    m, delta = divmod(extra_s, Ts)
    m = int(m)

    def zoh(t):  # Phi(t) and int_0^t e^{As} ds b
        E = scipy.linalg.expm(np.block([[A, b], [np.zeros((1, n + 1))]]) * t)
        return E[:n, :n], E[:n, n:]

    Phi, _ = zoh(Ts)
    Phi_a, G0 = zoh(Ts - delta)
    _, Gd = zoh(delta)
    G1 = Phi_a @ Gd
    d = loop.delay_samples + m + 1  # u_{k-1-d'} chain; the last entry is u_{k-d}
    Ad = np.zeros((n + d, n + d))
    Ad[:n, :n] = Phi
    Ad[:n, n + d - 2] += G0[:, 0]  # u_{k - loop delay - m}
    Ad[:n, n + d - 1] += G1[:, 0]  # one sample older
    for i in range(d - 1):
        Ad[n + i + 1, n + i] = 1.0  # shift: z_{i+1}+ = z_i
    Bd = np.zeros((n + d, 1))
    Bd[n, 0] = 1.0  # z_0+ = u_k
    Cd = np.hstack([C, np.zeros((C.shape[0], d))])
    return Ad, Bd, Cd


def _rho_with_delay(controller, U, extra_s):
    loop = controller.loop
    A, b, C = _delayed_plant(U, loop, extra_s)
    K = sampled_controller(controller, loop)
    By, Ba, Ck, Dy = K.B[:, :3], K.B[:, 3:], K.C, K.D[:, :3]
    Acl = np.block([[A + b @ Dy @ C, b @ Ck], [(By + Ba @ Dy) @ C, K.A + Ba @ Ck]])
    return float(np.abs(np.linalg.eigvals(Acl)).max())


def test_resampled_plant_with_zero_extra_delay_is_the_loop(dlqg):
    assert _rho_with_delay(dlqg, 0.7 * U_F_PETERS, 0.0) == pytest.approx(_rho(dlqg, 0.7 * U_F_PETERS), abs=1e-9)


@pytest.mark.parametrize("ratio", [0.5, 1.2])
def test_delay_margin_by_resampling_with_an_extra_input_delay(dlqg, ratio):
    """The reported margin is where this independent resampling loses stability (to 1 %)."""
    U = ratio * U_F_PETERS
    m = loop_margins(dlqg, U)
    dm = m["delay_margin_s"]
    assert _rho_with_delay(dlqg, U, 0.99 * dm) < 1 < _rho_with_delay(dlqg, U, 1.01 * dm)
    # the phase estimate (lag / crossover) is what a continuous loop would have; here it is optimistic
    assert m["delay_margin_phase_s"] >= dm


def test_continuous_lqr_sampled_at_1kHz_is_unstable_and_the_simulation_agrees():
    """Today's failure, caught: the continuous LQR in the default loop; growth rate from the exact plant."""
    ctrl = design_lqr(MODEL, LQR_DESIGN_RATIO * U_F_PETERS)
    loop = DigitalLoop().replace(hinge_limit=1e6)  # saturation out of the way: the linear growth rate
    U = 0.49 * U_F_PETERS
    poles = closed_loop_poles(ctrl, U, loop=loop)
    rho = float(np.abs(poles).max())
    assert rho > 1
    plant = loop_plant(MODEL, U, loop)
    x0 = np.zeros(plant.n)
    x0[1] = 1e-9
    run = simulate_loop(LinearPolicy(ctrl, loop), plant, loop, x0, 0.15, beta_bound=1e3)
    amp = np.abs(run.u[-60:])
    growth = (np.log(amp[-20:].max()) - np.log(amp[:20].max())) / 40  # per sample, over 40 samples
    assert growth == pytest.approx(math.log(rho), rel=0.1)


@pytest.mark.parametrize("ratio, pitch_deg", [(0.3, 2.0), (1.2, 0.5)])
def test_digital_lqg_is_stable_in_the_time_simulation_with_saturation(dlqg, ratio, pitch_deg):
    """Stable where the analysis says so: a pitch disturbance, the servo at its 0.1 N m/m limit at first, then decay.

    Above U_f a saturated loop recovers only from disturbances small enough for the limited authority (a 2 deg
    pitch at 1.2 U_f diverges): the linear analysis says nothing about that region of attraction.
    """
    U = ratio * U_F_PETERS
    assert _rho(dlqg, U) < 1
    loop = dlqg.loop
    plant = loop_plant(MODEL, U, loop)
    x0 = np.zeros(plant.n)
    x0[1] = math.radians(pitch_deg)
    run = simulate_loop(LinearPolicy(dlqg, loop), plant, loop, x0, 4.0)
    assert np.abs(run.u_cmd).max() > loop.hinge_limit  # the limit was active
    assert not run.diverged
    assert np.abs(run.x[1, -500:]).max() < 1e-2 * math.radians(pitch_deg)


def test_stable_ranges_edges_have_the_floor_damping(dlqg):
    ranges = stable_ranges(dlqg, U_min=1.0, U_max=40.0, dU=0.25, damping_floor=0.005)
    assert ranges and ranges[0][0] == 1.0
    hi = ranges[0][1]
    assert min_damping(dlqg, hi) == pytest.approx(0.005, abs=1e-4)
    plain = stable_ranges(dlqg, U_min=1.0, U_max=40.0, dU=0.25, damping_floor=0.0)
    assert plain[0][1] >= hi


def test_worst_case_takes_the_smallest_value_of_each_row():
    """Hand-made rows: each minimum from another row; one unstable row, one spring-lost failure."""
    rows = [{k: 10.0 + i for i, k in enumerate(WORST_KEYS)} for _ in range(3)]
    for j, k in enumerate(WORST_KEYS):
        rows[j % 3][k] = -1.0 - j
    for r, stable, nu0 in zip(rows, (True, False, True), (True, True, False)):
        r.update(stable=stable, nu0_stable=nu0)
    w = worst_case(rows)
    assert list(w) == list(WORST_KEYS) + ["all_stable", "nu0_all_stable"]
    assert [w[k] for k in WORST_KEYS] == [-1.0 - j for j in range(len(WORST_KEYS))]
    assert w["all_stable"] is False and w["nu0_all_stable"] is False
    some = worst_case(rows[2:], keys=("phase_margin_deg",), nu0=False)
    assert some == {"phase_margin_deg": 10.0 + WORST_KEYS.index("phase_margin_deg"), "all_stable": True}
    with pytest.raises(ValueError, match="at least one"):
        worst_case([])


def test_clearance_worst_is_the_minimum_over_its_rows(dlqg):
    c = clearance(dlqg, [0.5 * U_F_PETERS, 1.2 * U_F_PETERS])
    for key in ("gain_margin_dB", "phase_margin_deg", "delay_margin_s", "min_damping_ratio"):
        assert c["worst"][key] == min(r[key] for r in c["rows"])
    assert c["worst"]["all_stable"] and c["worst"]["nu0_all_stable"] == all(r["nu0_stable"] for r in c["rows"])


def test_analyses_refuse_what_is_not_a_controller_loop_or_model(dlqg):
    with pytest.raises(TypeError, match="FlapController"):
        loop_margins(None, 10.0)
    with pytest.raises(TypeError, match="FlapController"):
        min_damping("c", 10.0)
    with pytest.raises(TypeError, match="DigitalLoop"):
        loop_margins(dlqg, 10.0, loop="1 kHz")
    with pytest.raises(TypeError, match="AeroelasticModel"):
        loop_margins(dlqg, 10.0, model="x")
