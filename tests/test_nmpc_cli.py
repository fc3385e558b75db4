"""``aeroctl nmpc``: JSON contract (old and new keys) and bad input (exit 2, one line)."""

import json

import pytest

from aeroctl.cli import main

OLD_KEYS = {"U_m_s", "rms_beta_deg_before", "rms_beta_deg_after", "time_to_suppress_s", "peak_hinge_moment_Nm_per_m",
            "peak_command_Nm_per_m", "diverged", "figure"}
NEW_KEYS = {"solve_ms_median", "solve_ms_p95", "solve_ms_max", "n_failed", "n_fallback", "real_time", "solver"}


def test_nmpc_json_on_the_default_full_plant(capsys, tmp_path):
    fig = tmp_path / "nmpc.png"
    code = main(["nmpc", "--t-on", "1.0", "--t-end", "2.5", "--horizon", "20", "--time-budget-ms", "0",
                 "-o", str(fig), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    data = json.loads(out.out)
    assert OLD_KEYS | NEW_KEYS <= set(data) and fig.exists()
    assert data["plant"].startswith("peters N=10") and data["prediction_model"].startswith("rom-sc M=2")
    assert data["estimator"] == "ekf" and data["solver"] == "fatrop" and data["delay_samples"] == 1
    assert data["U_f_model"].startswith("peters")
    assert data["n_failed"] == data["n_fallback"] == 0  # no time budget: every solve accepted
    assert data["solve_ms_median"] <= data["solve_ms_p95"] <= data["solve_ms_max"]
    assert data["rms_beta_deg_after"] < data["rms_beta_deg_before"] / 10
    assert data["mismatch"]["U_f_plant_m_s"] == pytest.approx(data["U_f_m_s"])


@pytest.mark.parametrize("argv, flag", [
    (["--dt", "0"], "--dt"),
    (["--dt", "-0.01"], "--dt"),
    (["--horizon", "0"], "horizon"),
    (["--solver", "snopt"], "solver"),
    (["--hinge-limit", "0"], "--hinge-limit"),
    (["--estimator", "ukf"], "--estimator"),
    (["--plant", "wind-tunnel"], "--plant"),
    (["--estimator", "none"], "--plant prediction"),
    (["--delay-samples", "-1"], "--delay-samples"),
    (["--delay-samples", "10000"], "--delay-samples"),  # more than the horizon (9555 lines of solver NaNs before)
    (["--gap-deg", "-1"], "--gap-deg"),
    (["--dt", "10"], "--dt"),  # longer than the controlled run (it used to hang in the solver)
])
def test_nmpc_bad_input_exits_2_with_one_line(capsys, argv, flag):
    code = main(["nmpc", *argv])
    err = capsys.readouterr().err
    assert code == 2 and flag in err and len(err.strip().splitlines()) == 1
