"""H-infinity flap controller (issue 4, item 3): speed range from the poles, verified gamma, bad input."""

import math

import numpy as np
import pytest
from conftest import U_F_PETERS

from aeroctl.controllers.hinf import (
    HINF_DESIGN_RATIO,
    design_hinf,
    generalized_plant,
    hinf_controller,
    optimal_gamma,
    speed_band_abscissa,
)
from aeroctl.controllers.hinf_loop import actuator_path
from aeroctl.feedback import closed_loop_poles, stable_ranges
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel

MODEL = AeroelasticModel()
UF = U_F_PETERS  # open-loop flutter speed of the plant [m/s] (pinned, measured; checked in test_flutter)


@pytest.fixture(scope="module")
def hinf():
    return design_hinf(MODEL, HINF_DESIGN_RATIO * UF)


def _max_re(ctrl, U):
    return float(np.max(closed_loop_poles(ctrl, U, MODEL).real))


def _sigma_direct(CL, omega):
    """Largest singular value of C (jw - A)^-1 B + D by direct linear solves (no eigendecomposition)."""
    eye = np.eye(CL.nstates)
    return np.array([np.linalg.svd(CL.C @ np.linalg.solve(1j * w * eye - CL.A, CL.B) + CL.D,
                                   compute_uv=False)[0] for w in omega])


def test_stable_from_1_m_s_to_beyond_1_2_uf_on_a_fine_sweep(hinf):
    """0.02 m/s sweep of the closed-loop poles on the full Peters N=10 plant, edges refined."""
    ranges = stable_ranges(hinf, MODEL, U_min=1.0, U_max=40.0, dU=0.02)
    lo, hi = ranges[0]
    assert lo == pytest.approx(1.0)
    assert hi > 1.2 * UF
    assert hi == pytest.approx(34.0145, abs=0.01)  # the number in designs/control.md
    for U in np.linspace(lo, hi, 62)[1:-1]:
        assert _max_re(hinf, U) < 0
    assert _max_re(hinf, hi - 1e-3) < 0 < _max_re(hinf, hi + 1e-3)  # a real loss of stability
    assert hinf.info["meets_stable_band"] is True
    assert hinf.info["band_abscissa_1_s"] < 0


def test_controller_itself_is_stable_and_reads_only_measurements(hinf):
    assert hinf.inputs == ["h", "alpha", "beta"]
    assert np.max(np.linalg.eigvals(hinf.sys.A).real) < 0


def test_gamma_achieved_equals_an_independent_frequency_sweep(hinf):
    """Closed loop on the *balanced* (not modal) realization; sigma_max by direct solves."""
    info = hinf.info
    P = generalized_plant(MODEL, hinf.design_speed_m_s, info["weights"], modal=False)
    CL = P.lft(hinf.sys, nu=1, ny=3)
    assert np.max(np.linalg.eigvals(CL.A).real) < 0
    coarse = np.logspace(-2, 4.5, 1500)
    s = _sigma_direct(CL, coarse)
    i = int(np.argmax(s))
    fine = np.linspace(coarse[max(i - 1, 0)], coarse[i + 1], 801)
    peak = max(s.max(), _sigma_direct(CL, fine).max())
    assert peak == pytest.approx(info["gamma_achieved"], rel=1e-4)
    assert info["gamma_system_norm"] == pytest.approx(info["gamma_achieved"], rel=1e-3)
    assert info["gamma_opt"] <= info["gamma_achieved"] <= info["gamma_reported"] * (1 + 1e-3)
    assert info["gamma_reported"] == pytest.approx(info["backoff"] * info["gamma_opt"], rel=1e-9)


def test_modal_and_balanced_plants_have_the_same_transfer_function():
    Pm = generalized_plant(MODEL, 30.0)
    Pb = generalized_plant(MODEL, 30.0, modal=False)
    for w in (1.0, 38.0, 300.0):
        Hm, Hb = Pm(1j * w), Pb(1j * w)
        assert np.allclose(Hm, Hb, rtol=1e-6, atol=1e-8 * np.abs(Hb).max())


def test_near_optimal_controllers_fail_the_speed_band():
    """Why gamma is backed off beyond norm agreement: f = 1.01 is verified but not speed-robust."""
    c = design_hinf(MODEL, HINF_DESIGN_RATIO * UF, factors=(1.01,), stable_band=None)
    assert c.info["backoff"] == 1.01 and c.info["meets_stable_band"] is None
    assert c.info["gamma_achieved"] <= c.info["gamma_reported"] * (1 + 1e-3)
    worst, _ = speed_band_abscissa(MODEL, c.sys, 1.0, 1.2 * UF, 0.1)
    assert worst > 0


def test_optimal_gamma_brackets_feasibility():
    P = generalized_plant(MODEL, HINF_DESIGN_RATIO * UF)
    g = optimal_gamma(P)
    hinf_controller(P, 1.001 * g)
    with pytest.raises(ValueError, match="synthesis failed"):
        hinf_controller(P, 0.99 * g)


def test_bad_input():
    with pytest.raises(ValueError, match="unknown H-infinity weight"):
        design_hinf(MODEL, 30.0, {"foo": 1.0})
    with pytest.raises(ValueError):
        generalized_plant(MODEL, 30.0, {"u_max": -1.0})
    with pytest.raises(ValueError, match="back-off"):
        design_hinf(MODEL, 30.0, factors=(1.0,))
    with pytest.raises(ValueError, match="stable_band"):
        design_hinf(MODEL, 30.0, stable_band=(20.0, 10.0))
    with pytest.raises(ValueError, match="stable_band"):
        design_hinf(MODEL, 30.0, stable_band="everywhere")
    with pytest.raises(ValueError):
        design_hinf(MODEL, 0.0)
    with pytest.raises(ValueError):
        design_hinf(MODEL, math.nan)
    with pytest.raises(TypeError):
        generalized_plant("wing", 30.0)
    with pytest.raises(ValueError):
        hinf_controller(generalized_plant(MODEL, 30.0), gamma=-1.0)


def test_actuator_path_is_the_servo_with_the_delay_and_half_a_hold():
    """Against the closed forms: 1/(tau s + 1) exp(-s (d + 1/2) Ts), to the Pade error at low frequency."""
    loop = DigitalLoop()  # 1 kHz, one sample of delay, first-order servo
    tau, dead = loop.servo.tau, (loop.delay_samples + 0.5) * loop.Ts
    path = actuator_path(loop, pade_order=3)
    assert abs(complex(path(0j)) - 1.0) < 1e-12  # unit static gain
    for w in (1.0, 30.0, 100.0):
        exact = np.exp(-1j * w * dead) / (1j * w * tau + 1)
        assert abs(complex(path(1j * w)) - exact) < 1e-8 * max(1.0, w * dead) ** 7
    with pytest.raises(ValueError, match="sampled"):
        actuator_path(DigitalLoop(Ts=0.0, delay_samples=0))
