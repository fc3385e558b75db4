"""Out-of-range input on the command line: exit 2 and one line on stderr naming what was wrong, before any long
computation (each of these gave a traceback, a hang, a multi-line warning or a silent NaN before)."""

import json

import pytest
from conftest import U_F_PETERS

from aeroctl.cli import main


@pytest.mark.parametrize("argv, says", [
    (["flutter", "--U-max", "1e9"], "dU"),  # 4e9 grid steps: a 30 GB array
    (["simulate", "--U-ratio", "1e300"], "too large"),  # the state matrices overflow
    (["bifurcation", "--ratios", "0.1:0.2:1e-9"], "at most"),
    (["reduce", "--orders", "4:100000000"], "at most"),
    (["rootlocus", "--points", "100000000"], "--points"),
    (["convergence", "--max-order", "13"], "--max-order"),
    (["design", "lqr", "--delay-samples", "1000"], "--delay-samples"),
    (["design", "lqr", "--servo-tau", "10"], "--servo-tau"),
    (["design", "lqr", "--U-max", "1e5"], "dU"),
    (["continuation", "--sweep-step", "1e-9"], "--sweep-step"),
    (["simulate", "--U-ratio", "0.49", "--t-end", "1", "--dt", "10"], "--t-end"),
    (["nmpc", "--hinge-limit", "1e-300", "--t-on", "0.5", "--t-end", "1.0"], "division"),
    (["reduce", "--U", "1e-300", "--orders", "4"], "not stable"),  # a slycot error, one line
])
def test_out_of_range_input_exits_2_with_one_line(capsys, argv, says):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and says in err


def test_output_files_are_named_as_written(capsys, tmp_path):
    """A figure name without a known extension, or a directory, is refused (matplotlib would write NAME.png
    while the JSON reported NAME, or write DIR.png)."""
    for target, says in ((tmp_path / "noext", "must end in"), (tmp_path, "directory")):
        assert main(["rootlocus", "--points", "5", "-o", str(target)]) == 2
        assert says in capsys.readouterr().err
    assert main(["export", "--U", "20", "-o", str(tmp_path / "p.NPZ")]) == 2  # numpy would write p.NPZ.npz
    assert ".npz" in capsys.readouterr().err


def test_files_that_are_not_what_they_claim(capsys, tmp_path):
    text, zip_like, binary = tmp_path / "c.npz", tmp_path / "z.npz", tmp_path / "w.toml"
    text.write_text("hello")
    zip_like.write_bytes(b"PK\x03\x04" + bytes(range(200)))
    binary.write_bytes(bytes(range(128, 256)))
    for argv, says in ((["margins", "--controller", str(text)], "not an .npz archive"),
                       (["margins", "--controller", str(zip_like)], "not a controller file"),
                       (["modes", "--wing", str(binary)], "not a valid TOML file")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and says in err


def test_theodorsen_at_a_huge_reduced_frequency_is_finite(capsys):
    assert main(["inflow", "--k", "1e300", "--json"]) == 0
    out = capsys.readouterr().out
    assert "null" not in out and json.loads(out)["theodorsen"][0][0] == 0.5


def test_flutter_says_when_the_first_instability_is_divergence(capsys):
    """A very dense fluid: the first instability is a real eigenvalue through zero (static divergence), which
    the JSON now says instead of reporting it as flutter at 0 rad/s."""
    assert main(["flutter", "--rho", "1e300", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["instability"] == "divergence" and d["frequency_rad_s"] == pytest.approx(0.0, abs=1e-6)
    assert main(["flutter", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["instability"] == "flutter"


@pytest.mark.parametrize("argv", [
    ["simulate", "--U-ratio", "0.5", "--gap-deg", "1e-300"],  # every run read as divergent
    ["simulate", "--U-ratio", "0.5", "--gap-deg", "180"],
    ["bifurcation", "--gap-deg", "2.12,1e300"],
    ["continuation", "--gap-deg", "90"],
    ["nmpc", "--gap-deg", "nan"],
])
def test_gap_outside_the_small_angle_range_is_refused(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--gap-deg" in err and len(err.strip().splitlines()) == 1


def test_flutter_search_stays_inside_its_limit(capsys):
    """The flutter speed (pinned: U_F_PETERS = 24.1989 m/s) is not reported for a search limit just below it
    (the bracketing grid used to reach U_max + dU/2), and is unchanged for a limit just above."""
    assert main(["flutter", "--U-max", "24.19"]) == 2
    assert "no flutter" in capsys.readouterr().err
    assert main(["flutter", "--U-max", "24.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["speed_m_s"] == pytest.approx(U_F_PETERS, rel=2e-5)


def test_paper_refuses_the_model_flags_it_does_not_use(capsys, tmp_path):
    assert main(["paper", "--model", "rom", "-o", str(tmp_path / "p")]) == 2
    assert "--model" in capsys.readouterr().err and not (tmp_path / "p").exists()


@pytest.mark.parametrize("argv", [["--markdown", "--json"], ["--update", "designs/model.md", "--markdown"]])
def test_validate_takes_one_output(capsys, argv):
    assert main(["validate", *argv]) == 2
    err = capsys.readouterr().err
    assert "choose different outputs" in err and len(err.strip().splitlines()) == 1


def test_design_refuses_an_observer_speed_without_an_observer(capsys):
    assert main(["design", "lqr", "--U-observer", "20"]) == 2
    assert "--U-observer" in capsys.readouterr().err


def test_design_with_no_stable_speed_says_the_hinge_check_was_not_made(capsys):
    """The continuous LQR in the default 1 kHz loop is stable at no speed (designs/control.md): the hinge-moment
    check has no speed to run at, which the JSON says (it printed 'demand nan N m/m exceeds the limit')."""
    assert main(["design", "lqr", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["stable_range_m_s"] == [None, None] and d["within_hinge_limit"] is None
    assert any("not measured" in w for w in d["warnings"]) and not any("nan" in w for w in d["warnings"])
