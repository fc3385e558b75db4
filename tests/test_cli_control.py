"""The reduce / design / closed-loop subcommands: JSON contract and bad input."""

import json

import pytest

from aeroctl.cli import main
from aeroctl.flutter import flutter_speed
from aeroctl.model import AeroelasticModel


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    return code, out


def test_reduce_json_and_figure(capsys, tmp_path):
    fig = tmp_path / "red.png"
    code, out = _run(capsys, ["reduce", "--U", "20", "--orders", "7:10", "-o", str(fig), "--json"])
    assert code == 0 and fig.exists()
    data = json.loads(out.out)
    assert [r["order"] for r in data["rows"]] == [7, 8, 9, 10]
    assert all(r["bt_error"] <= r["bt_bound"] + 1e-6 for r in data["rows"])
    assert {"hankel_values", "flutter_error_percent", "n_unstable"} <= set(data)


@pytest.fixture(scope="module")
def saved_lqr(tmp_path_factory):
    path = tmp_path_factory.mktemp("k") / "lqg.npz"
    assert main(["design", "lqg", "--U-max", "40", "--dU", "0.05", "--save", str(path), "--json"]) == 0
    return path


def test_design_lqr_contract(capsys, tmp_path):
    code, out = _run(capsys, ["design", "lqr", "--U-max", "40", "--dU", "0.05", "--json"])
    assert code == 0
    data = json.loads(out.out)
    for key in ("open_loop_flutter_m_s", "closed_loop_flutter_m_s", "stable_range_m_s", "peak_hinge_moment_Nm_per_m"):
        assert key in data
    assert data["open_loop_flutter_m_s"] == pytest.approx(flutter_speed(AeroelasticModel()).speed_m_s, rel=1e-6)
    lo, hi = data["stable_range_m_s"]
    assert lo == 1.0 and hi == data["closed_loop_flutter_m_s"]


def test_design_hinf_reports_gammas(capsys, tmp_path):
    code, out = _run(capsys, ["design", "hinf", "--U-max", "40", "--dU", "0.1", "--json",
                              "--save", str(tmp_path / "h.npz")])
    assert code == 0
    data = json.loads(out.out)
    assert data["gamma_achieved"] <= data["gamma_reported"] * 1.001
    assert (tmp_path / "h.npz").exists()


def test_closed_loop_contract(capsys, tmp_path, saved_lqr):
    fig = tmp_path / "cl.png"
    code, out = _run(capsys, ["closed-loop", "--controller", str(saved_lqr), "--U-ratio", "0.49", "--gap-deg",
                              "2.12", "--hinge-limit", "0.1", "--t-settle", "8", "--t-end", "5", "-o", str(fig),
                              "--json"])
    assert code == 0 and fig.exists()
    data = json.loads(out.out)
    for key in ("rms_beta_deg_before", "rms_beta_deg_after", "time_to_suppress_s", "peak_hinge_moment_Nm_per_m"):
        assert key in data
    assert data["rms_beta_deg_after"] < data["rms_beta_deg_before"]
    assert data["peak_hinge_moment_Nm_per_m"] <= 0.1 + 1e-12


@pytest.mark.parametrize("argv", [
    ["reduce", "--U", "-3"],
    ["reduce", "--orders", "30:40"],
    ["reduce", "--orders", "x"],
    ["design", "pid"],
    ["design", "lqr", "--U", "0"],
    ["closed-loop", "--controller", "/nonexistent.npz", "--U-ratio", "0.49"],
    ["closed-loop", "--controller", "/nonexistent.npz", "--U-ratio", "-1"],
], ids=["negative_U", "order_too_big", "orders_garbage", "unknown_method", "zero_U", "missing_file", "bad_ratio"])
def test_bad_input_exits_2_with_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and len(err.splitlines()) == 1


def test_controller_file_that_is_not_one(capsys, tmp_path):
    import numpy as np
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(1))
    code, out = _run(capsys, ["closed-loop", "--controller", str(bad), "--U-ratio", "0.49"])
    assert code == 2 and "not a controller" in out.err
