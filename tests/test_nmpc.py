"""CasADi NMPC on the exact freeplay plant: LCO and flutter suppression within the hinge limit."""

import numpy as np
import pytest

from aeroctl.controllers.nmpc import FreeplayNMPC, simulate_nmpc
from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.model import AeroelasticModel

ROM = AeroelasticModel(kind="rom-sc", M=2)
HINGE = FreeplayHinge.from_deg(2.12)


@pytest.fixture(scope="module")
def U_f():
    return flutter_speed(ROM).speed_m_s


def test_nmpc_suppresses_the_lco_at_049_Uf(U_f):
    U = 0.49 * U_f
    ctl = FreeplayNMPC(ROM, U, HINGE, dt=0.01, horizon=25, hinge_limit=0.1)
    run = simulate_nmpc(ctl, FreeplayPlant(ROM, U, HINGE), edge_initial_state(ROM, HINGE), t_end=7.0, t_on=4.0)
    before, after = run.rms_beta_deg(2.0, 4.0), run.rms_beta_deg(6.0, 7.0)
    assert before > 1.0  # a developed limit cycle (flap RMS in degrees)
    assert after < 0.1 and after < before / 100
    assert np.all(np.abs(run.u) <= 0.1 + 1e-12)


def test_nmpc_stabilises_beyond_linear_flutter(U_f):
    U = 1.2 * U_f
    ctl = FreeplayNMPC(ROM, U, HINGE, dt=0.01, horizon=25, hinge_limit=0.1)
    run = simulate_nmpc(ctl, FreeplayPlant(ROM, U, HINGE), edge_initial_state(ROM, HINGE), t_end=3.0)
    assert run.rms_beta_deg(2.0, 3.0) < 0.05
    assert np.abs(run.x[-1, :3]).max() < 1e-3


def test_nmpc_bad_input():
    with pytest.raises(TypeError, match="hinge"):
        FreeplayNMPC(ROM, 10.0, 0.03)
    with pytest.raises(ValueError, match="horizon"):
        FreeplayNMPC(ROM, 10.0, HINGE, horizon=1)
    with pytest.raises(ValueError, match="hinge_limit"):
        FreeplayNMPC(ROM, 10.0, HINGE, hinge_limit=0.0)
    with pytest.raises(ValueError, match="unknown weight"):
        FreeplayNMPC(ROM, 10.0, HINGE, weights={"gamma": 1.0})
    ctl = FreeplayNMPC(ROM, 10.0, HINGE, horizon=5)
    with pytest.raises(ValueError, match="shape"):
        ctl(np.zeros(3))


def test_nmpc_with_a_closed_gap_has_no_overflow_and_respects_a_tight_limit():
    """delta = 0 (linear spring): the smoothed dead zone must not overflow; 1 deg pitch at 1.35 U_f."""
    linear = FreeplayHinge(0.0, 0.0)
    U = 1.35 * flutter_speed(AeroelasticModel()).speed_m_s
    ctl = FreeplayNMPC(ROM, U, linear, dt=0.005, horizon=60, hinge_limit=0.08)
    x0 = np.zeros(len(ROM.state_names))
    x0[1] = np.radians(1.0)
    run = simulate_nmpc(ctl, FreeplayPlant(ROM, U, linear), x0, t_end=3.0)
    assert np.all(np.isfinite(run.x))
    assert np.abs(run.u).max() <= 0.08 + 1e-12
    assert np.abs(run.x[-1, :3]).max() < 1e-6
