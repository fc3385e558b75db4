"""The command-line contract of ``aeroctl simulate`` and ``aeroctl bifurcation``."""

import json
import subprocess
import sys

import pytest

from aeroctl.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_simulate_json(capsys, tmp_path):
    fig = tmp_path / "fig.png"
    code, out, _ = run(capsys, "simulate", "--U-ratio", "0.3", "--gap-deg", "2.12", "--t-end", "20",
                       "-o", str(fig), "--json")
    d = json.loads(out)
    assert code == 0 and fig.exists()
    assert d["regime"] == "lco"
    assert {"regime", "frequency_hz", "rms_deg", "rms_h_m"} <= set(d)
    assert set(d["rms_deg"]) == {"alpha", "beta"}
    assert 2.0 < d["frequency_hz"] < 8.0 and d["rms_deg"]["beta"] > 0 and d["rms_h_m"] > 0


def test_simulate_decay(capsys):
    code, out, _ = run(capsys, "simulate", "--U-ratio", "0.1", "--t-end", "10", "--json")
    assert code == 0 and json.loads(out)["regime"] == "decay"


def test_bifurcation_json(capsys, tmp_path):
    fig = tmp_path / "fig9.png"
    code, out, _ = run(capsys, "bifurcation", "--gap-deg", "1.15,2.12", "--ratios", "0.3:0.6:0.3",
                       "--directions", "up", "--t-transient", "4", "--t-record", "4", "-o", str(fig), "--json")
    d = json.loads(out)
    assert code == 0 and fig.exists() and (tmp_path / "fig9_frequency.png").exists()
    assert d["gaps_deg"] == [1.15, 2.12] and d["ratios"] == [0.3, 0.6]
    assert len(d["branches"]) == 2 and len(d["boundaries"]) == 2
    br = d["branches"][0]
    assert {"regime", "frequency_hz", "rms_normalised", "U_ratio"} <= set(br)


@pytest.mark.parametrize("argv", [
    ["simulate", "--U-ratio", "0.3", "--gap-deg", "-1"],
    ["simulate", "--U-ratio", "0"],
    ["simulate", "--U-ratio", "-0.5"],
    ["simulate", "--U-ratio", "0.3", "--t-end", "0"],
    ["simulate", "--U-ratio", "0.3", "--t-end", "-5"],
    ["bifurcation", "--gap-deg", "-2"],
    ["bifurcation", "--ratios", "0:1:0.1"],
    ["bifurcation", "--directions", "sideways", "--ratios", "0.3"],
], ids=["neg-gap", "zero-U", "neg-U", "zero-t", "neg-t", "bif-neg-gap", "bif-zero-ratio", "bif-direction"])
def test_bad_input_exit_2_one_line(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "error" in err


def test_argparse_errors_exit_2():
    proc = subprocess.run([sys.executable, "-m", "aeroctl", "simulate", "--U-ratio", "abc"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
