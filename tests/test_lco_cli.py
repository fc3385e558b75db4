"""The ``aeroctl continuation`` command: JSON contract, figure, bad input -> exit 2."""

import json
import math

import pytest

from aeroctl.cli import main
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import analyze
from aeroctl.lco.branches import seed_orbit
from aeroctl.lco.shooting import ShootingError


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_continuation_json_contract(capsys, tmp_path):
    fig = tmp_path / "fig.png"
    code, out, _ = run(capsys, "continuation", "--model", "rom", "--M", "4", "--gap-deg", "2.12",
                       "--ratios", "0.6:0.8", "--seeds", "0.7", "--max-points", "12", "--describing-function",
                       "-o", str(fig), "--json")
    assert code == 0
    d = json.loads(out)
    assert {"branches", "bifurcations", "hysteresis_U_ratio", "U_f_m_s", "U_f_model"} <= set(d)
    br = d["branches"][0]
    assert {"U_ratio", "frequency_hz", "rms_beta_over_delta", "stable"} <= set(br)
    assert len(br["U_ratio"]) == len(br["stable"]) == len(br["frequency_hz"]) == len(br["rms_beta_over_delta"])
    assert min(br["U_ratio"]) < 0.7 < max(br["U_ratio"])
    assert all(10.5 < f < 12.0 for f in br["frequency_hz"])  # the high-frequency cycle
    assert all(br["stable"])  # stable between its Neimark-Sacker points (0.48 and 1.00 U_f)
    for b in d["bifurcations"]:
        assert {"type", "U_ratio", "frequency_hz", "rms_beta_over_delta"} <= set(b)
    assert "describing_function" in d and d["figure"] == str(fig) and fig.stat().st_size > 0


@pytest.mark.parametrize("argv", [
    ["--ratios", "0:1.05"],
    ["--ratios", "0.8:0.6"],
    ["--gap-deg", "-1"],
    ["--gap-deg", "0"],
    ["--seeds", "1.5"],
    ["--ratios", "0.05:0.1", "--seeds", "0.07"],  # the run decays: the section is never crossed
    ["--switch", "-1"],
    ["--switch", "one"],
])
def test_continuation_bad_input_exits_2(capsys, argv):
    code, out, err = run(capsys, "continuation", *argv, "--max-points", "5")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1


def test_a_wing_without_a_flap_hinge_is_refused_for_what_it_is(capsys):
    code, out, err = run(capsys, "continuation", "--wing", "classical_2dof")
    assert code == 2 and out == "" and "flap is locked" in err and "no seed settled" not in err


def test_preloaded_hinge_has_its_own_branch(capsys):
    code, out, _ = run(capsys, "continuation", "--preload", "0.02", "--ratios", "0.6:0.8", "--seeds", "0.7",
                       "--max-points", "6", "--json")
    assert code == 0
    d = json.loads(out)
    assert "own branch" in d["gap_scaling"] and d["preload_N_m_per_m"] == 0.02
    code, _, err = run(capsys, "continuation", "--preload", "0.02", "--describing-function")
    assert code == 2 and "symmetric" in err


def test_switching_adds_the_branch_born_at_a_symmetry_breaking_point(capsys):
    """From the symmetric branch alone (seed 0.3 U_f, up to 0.42 U_f), --switch 1 adds the asymmetric branch born
    at its symmetry-breaking point near 0.385 U_f; without the flag there is none."""
    code, out, _ = run(capsys, "continuation", "--ratios", "0.25:0.42", "--seeds", "0.3", "--switch", "1", "--json")
    assert code == 0
    d = json.loads(out)
    (w,) = [w for w in d["switched"] if w["type"] == "symmetry-breaking"]
    assert w["status"] == "ok" and w["from_branch"] == 0 and w["branch"] == 1 and 0.38 < w["U_ratio"] < 0.39
    assert len(d["branches"]) == 2
    code, out, _ = run(capsys, "continuation", "--ratios", "0.25:0.42", "--seeds", "0.3", "--json")
    assert json.loads(out)["switched"] == [] and len(json.loads(out)["branches"]) == 1


@pytest.mark.slow
def test_two_levels_of_switching_on_the_default_seeds_run_to_the_end(capsys):
    """The default command with --switch 2 ran into a fold located on a period-doubled branch whose orbit
    starts on a gap edge (a last segment of rounding length), and the run was refused; every switch now ends
    with a status, and the period-doubled branches born on the asymmetric branch are among them."""
    code, out, err = run(capsys, "continuation", "--switch", "2", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["switched"] and all(w["status"] for w in d["switched"])
    pd = [w for w in d["switched"] if w["type"] == "period-doubling" and w["status"] == "ok"]
    assert any(0.40 < w["U_ratio"] < 0.45 for w in pd)
    # No branch repeats part of another: the period-4 loop between 0.4463 and 0.4729 U_f was reported twice,
    # once in full (from 0.4729) and once stopped short at 0.4724 (from 0.4463, its corrector failing there).
    branches = d["branches"]
    for i, a in enumerate(branches):
        for j, b in enumerate(branches):
            if i != j:
                assert not all(_on_json(b, a, k) for k in _probes(a)), (i, j)


def _probes(br):
    n = len(br["U_ratio"])
    return [k * (n - 1) // 6 for k in range(1, 6)] if n >= 7 else []


def _on_json(b, a, k):
    """Whether point ``k`` of branch ``a`` lies on a segment between consecutive points of ``b`` (airspeed
    inside it, frequency and RMS of beta within 1 % of the straight line between them)."""
    U, f, r = a["U_ratio"][k], a["frequency_hz"][k], a["rms_beta_over_delta"][k]
    for m in range(len(b["U_ratio"]) - 1):
        U0, U1 = b["U_ratio"][m], b["U_ratio"][m + 1]
        if min(U0, U1) <= U <= max(U0, U1):
            w = 0.0 if U1 == U0 else (U - U0) / (U1 - U0)
            f_m = b["frequency_hz"][m] + w * (b["frequency_hz"][m + 1] - b["frequency_hz"][m])
            r_m = b["rms_beta_over_delta"][m] + w * (b["rms_beta_over_delta"][m + 1] - b["rms_beta_over_delta"][m])
            if abs(f_m - f) < 1e-2 * f and abs(r_m - r) < 1e-2 * r:
                return True
    return False


def test_full_peters_model_continues_in_its_modal_coordinates(capsys, peters10, U_f_peters):
    """--model peters computes its orbits on the same model in aerodynamic eigen-coordinates (its lambda_n
    realization stalls Newton at rounding); the cycle at the seed equals the one a 40 s run of the lambda_n
    realization itself settles on (exact simulation of the model asked for: independent of the change of
    coordinates)."""
    code, out, err = run(capsys, "continuation", "--model", "peters", "--ratios", "0.25:0.35", "--seeds", "0.3",
                         "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["model"].startswith("peters") and d["orbit_model"].startswith("rom M=10")
    br = d["branches"][0]
    k = min(range(len(br["U_ratio"])), key=lambda i: abs(br["U_ratio"][i] - 0.3))
    U = br["U_m_s"][k]
    assert U == pytest.approx(0.3 * d["U_f_m_s"], rel=1e-12)
    delta = math.radians(d["gap_deg"])
    hinge = FreeplayHinge.symmetric(delta)
    run_ = FreeplayPlant(peters10, U, hinge).simulate(edge_initial_state(peters10, hinge), 40.0, 5e-3)
    met = analyze(run_, hinge.delta_hi)
    assert met.regime == "lco"
    assert br["frequency_hz"][k] == pytest.approx(met.frequency_hz, rel=1e-6)
    assert br["rms_beta_over_delta"][k] == pytest.approx(met.rms["beta"] / delta, rel=1e-4)


def test_seeding_the_full_peters_model_says_which_model_to_use(peters10, U_f_peters):
    with pytest.raises(ShootingError, match=r"kind='rom', M=10"):
        seed_orbit(peters10, FreeplayHinge.symmetric(1.0), 0.3 * U_f_peters, t_settle=20.0)
