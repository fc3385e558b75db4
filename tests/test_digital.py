"""Digital LQG on the default loop: a discrete controller fed the applied command, checked in time."""

import math

import numpy as np
import pytest
from conftest import U_F_PETERS

from aeroctl.controllers import design_digital_lqg
from aeroctl.flap_controller import APPLIED
from aeroctl.loop import DigitalLoop
from aeroctl.model import AeroelasticModel
from aeroctl.sampled import closed_loop_poles
from aeroctl.simulate import LinearPolicy, loop_plant, simulate_loop

MODEL = AeroelasticModel()


@pytest.fixture(scope="module")
def dlqg():
    return design_digital_lqg(MODEL, 1.3 * U_F_PETERS, U_observer=U_F_PETERS)


def test_controller_is_discrete_on_the_default_loop_and_reads_the_applied_command(dlqg):
    assert dlqg.is_discrete and dlqg.sys.dt == pytest.approx(1e-3)
    assert dlqg.loop == DigitalLoop()
    assert dlqg.inputs == ["h", "alpha", "beta", APPLIED]
    assert dlqg.sys.D[0, -1] == 0.0


@pytest.mark.parametrize("ratio", [0.5, 1.2])
def test_time_simulation_on_the_full_peters_plant_decays_like_the_analysis_says(dlqg, ratio):
    """Independent check: the exact plant (servo in series, ZOH, delay line) run by simulate_loop."""
    U = ratio * U_F_PETERS
    rho = np.abs(closed_loop_poles(dlqg, U)).max()
    assert rho < 1
    loop = dlqg.loop
    plant = loop_plant(MODEL, U, loop)
    x0 = np.zeros(plant.n)
    x0[1] = math.radians(0.01)  # small: the command stays far below the 0.1 N m/m limit
    run = simulate_loop(LinearPolicy(dlqg, loop), plant, loop, x0, 3.0)
    assert np.abs(run.u).max() < 0.5 * loop.hinge_limit
    assert np.abs(run.x[:3, -200:]).max() < 1e-2 * np.abs(run.x[:3]).max()


@pytest.fixture(scope="module")
def schedule():
    from aeroctl.controllers.schedule import design_scheduled_lqg
    return design_scheduled_lqg(MODEL, np.arange(0.15, 1.66, 0.1) * U_F_PETERS)


@pytest.mark.parametrize("ratio", [0.27, 0.49, 0.73])
def test_scheduled_lqg_suppresses_the_freeplay_lco_on_the_exact_plant(schedule, ratio):
    """Gap 2.12 deg, LCO settled 20 s open loop, controller on at 2 s: below 0.05 deg RMS within 2 s."""
    from aeroctl.freeplay import FreeplayHinge
    from aeroctl.simulate import lco_run
    ctrl = schedule.at(ratio * U_F_PETERS)
    loop = ctrl.loop
    run = lco_run(LinearPolicy(ctrl, loop), MODEL, ratio * U_F_PETERS, FreeplayHinge.from_deg(2.12), loop,
                  t_settle=20.0, t_on=2.0, t_end=4.0, threshold=math.radians(0.05))
    m = run.metrics
    assert m["rms_beta_before_rad"] > math.radians(1.0)  # a developed limit cycle
    assert m["peak_command_Nm_per_m"] > loop.hinge_limit  # the servo limit was active ...
    assert m["time_to_suppress_s"] is not None and m["time_to_suppress_s"] <= 2.0  # ... and the LCO still went
    assert m["rms_beta_after_rad"] < math.radians(0.05)


@pytest.fixture(scope="module")
def freeplay_lqg():
    from aeroctl.controllers.digital import design_clearance_lqg
    return design_clearance_lqg(MODEL, U_F_PETERS)  # the default "clearance" tuning is freeplay-robust


def test_clearance_lqg_is_stable_with_the_flap_spring_lost(freeplay_lqg):
    """Sampled analysis on 0.05-1.0 U_f, and the exact plant without flap spring run by simulate_loop."""
    from aeroctl.clearance import stable_ranges
    model0 = MODEL.with_(flap_stiffness=0.0)
    ranges = stable_ranges(freeplay_lqg, model0, U_min=0.05 * U_F_PETERS, U_max=1.0 * U_F_PETERS, dU=0.1,
                           damping_floor=0.0)
    assert ranges == [(pytest.approx(0.05 * U_F_PETERS), pytest.approx(1.0 * U_F_PETERS))]
    for ratio in (0.4, 0.9):  # the open loop without flap spring flutters here
        assert np.abs(np.linalg.eigvals(model0.state_matrices(ratio * U_F_PETERS)[0]).real.max()) > 0
        loop = freeplay_lqg.loop
        plant = loop_plant(model0, ratio * U_F_PETERS, loop)
        x0 = np.zeros(plant.n)
        x0[2] = math.radians(0.05)
        run = simulate_loop(LinearPolicy(freeplay_lqg, loop), plant, loop, x0, 6.0)
        assert np.abs(run.x[2, -500:]).max() < 0.05 * math.radians(0.05)


@pytest.mark.parametrize("ratio", [0.27, 0.49, 0.73])
def test_clearance_lqg_suppresses_the_lco_on_the_exact_plant(freeplay_lqg, ratio):
    """One fixed controller: gap 2.12 deg, LCO settled 20 s, on at 2 s: below 0.05 deg RMS within 2 s."""
    from aeroctl.freeplay import FreeplayHinge
    from aeroctl.simulate import lco_run
    loop = freeplay_lqg.loop
    run = lco_run(LinearPolicy(freeplay_lqg, loop), MODEL, ratio * U_F_PETERS, FreeplayHinge.from_deg(2.12), loop,
                  t_settle=20.0, t_on=2.0, t_end=4.5, threshold=math.radians(0.05))
    m = run.metrics
    assert m["rms_beta_before_rad"] > math.radians(1.0)
    assert m["peak_command_Nm_per_m"] > loop.hinge_limit  # the limit was active
    assert m["time_to_suppress_s"] is not None and m["time_to_suppress_s"] <= 2.0  # trailing 0.5 s RMS
    assert m["rms_beta_after_rad"] < math.radians(0.05)  # and the last second
