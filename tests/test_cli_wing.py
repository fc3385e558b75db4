"""A wing other than the paper's runs through every linear and freeplay command with the Python API's numbers."""

import json
import math

import numpy as np
import pytest

import aeroctl
from aeroctl.cli import main
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.lco import analyze, bifurcation
from aeroctl.model import AeroelasticModel
from aeroctl.section import TypicalSection

#: A 3-DOF section from textbook parameters: flutters near 32 m/s (the paper's wing: 24.2 m/s).
NONDIMENSIONAL = dict(b=0.15, omega_alpha=80.0, a=-0.4, x_alpha=0.2, r_alpha2=0.25, mu=30.0, omega_h_ratio=0.5,
                      c=0.5, x_beta=0.01, r_beta2=0.01, omega_beta_ratio=2.0, zeta_h=0.01, zeta_alpha=0.01,
                      zeta_beta=0.01, rho=1.1)


@pytest.fixture(scope="module")
def wing():
    return TypicalSection.from_nondimensional(**NONDIMENSIONAL)


@pytest.fixture(scope="module")
def wing_file(wing, tmp_path_factory):
    return str(wing.to_file(tmp_path_factory.mktemp("wing") / "textbook.toml"))


def cli_json(capsys, *argv):
    code = main([*argv, "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_the_wing_differs_from_the_paper_wing(wing):
    ours = aeroctl.flutter_speed(AeroelasticModel(wing)).speed_m_s
    paper = aeroctl.flutter_speed(AeroelasticModel()).speed_m_s
    assert abs(ours / paper - 1) > 0.1


def test_modes(capsys, wing, wing_file):
    d = cli_json(capsys, "modes", "--wing", wing_file)
    assert d["frequencies_hz"] == pytest.approx(wing.frequencies_hz(), rel=1e-12)


def test_flutter_and_rho(capsys, wing, wing_file):
    d = cli_json(capsys, "flutter", "--wing", wing_file)
    assert d["speed_m_s"] == pytest.approx(aeroctl.flutter_speed(AeroelasticModel(wing)).speed_m_s, rel=1e-12)
    d = cli_json(capsys, "flutter", "--wing", wing_file, "--rho", "1.3", "--model", "rom", "--M", "4")
    api = aeroctl.flutter_speed(AeroelasticModel(wing, kind="rom", M=4, rho=1.3)).speed_m_s
    assert d["speed_m_s"] == pytest.approx(api, rel=1e-12)


def test_export(capsys, wing, wing_file, tmp_path):
    path = tmp_path / "plant.npz"
    cli_json(capsys, "export", "--wing", wing_file, "--U", "20", "-o", str(path))
    assert np.load(path)["A"] == pytest.approx(aeroctl.to_statespace(AeroelasticModel(wing), 20.0).A, rel=1e-12)


def test_rootlocus(capsys, wing, wing_file):
    d = cli_json(capsys, "rootlocus", "--wing", wing_file, "--points", "20", "--U-end", "50")
    rom4 = AeroelasticModel(wing, kind="rom", M=4)
    assert d["flutter_speed_m_s"] == pytest.approx(aeroctl.flutter_speed(rom4).speed_m_s, rel=1e-9)
    ev = np.array(d["eigenvalues"]["real_1_s"][-1]) + 1j * np.array(d["eigenvalues"]["imag_rad_s"][-1])
    assert np.sort_complex(ev) == pytest.approx(np.sort_complex(rom4.eigenvalues(50.0)), rel=1e-9)


def test_convergence(capsys, wing, wing_file):
    d = cli_json(capsys, "convergence", "--wing", wing_file, "--max-order", "3")
    api = aeroctl.convergence_study(AeroelasticModel(wing), orders=range(1, 4))
    assert d["reference_speed_m_s"] == pytest.approx(api["reference_speed_m_s"], rel=1e-12)
    assert [d["peters"][str(M)] for M in (1, 2, 3)] == pytest.approx([api["peters"][M] for M in (1, 2, 3)])


def test_validate(capsys, wing, wing_file):
    d = cli_json(capsys, "validate", "--wing", wing_file)
    assert list(d["frequencies_hz"].values()) == pytest.approx(wing.frequencies_hz(), rel=1e-12)


def test_simulate(capsys, wing, wing_file):
    d = cli_json(capsys, "simulate", "--wing", wing_file, "--U-ratio", "0.5", "--t-end", "12")
    U_f = aeroctl.flutter_speed(AeroelasticModel(wing)).speed_m_s  # reference: full Peters model of this wing
    model = AeroelasticModel(wing, kind="rom", M=4)
    hinge = FreeplayHinge.from_deg(2.12)
    plant = FreeplayPlant(model, 0.5 * U_f, hinge)
    met = analyze(plant.simulate(edge_initial_state(model, hinge), 12.0, 5e-3, beta_bound=100 * hinge.half_width),
                  hinge.half_width)
    assert d["U_f_m_s"] == pytest.approx(U_f, rel=1e-12) and d["regime"] == met.regime
    assert d["rms_deg"]["beta"] == pytest.approx(math.degrees(met.rms["beta"]), rel=1e-9)


def test_bifurcation(capsys, wing, wing_file):
    d = cli_json(capsys, "bifurcation", "--wing", wing_file, "--gap-deg", "1.0", "--ratios", "0.3,0.6",
                 "--directions", "up", "--t-transient", "3", "--t-record", "3")
    model = AeroelasticModel(wing, kind="rom", M=4)
    U_f = aeroctl.flutter_speed(AeroelasticModel(wing)).speed_m_s
    (api,) = bifurcation(model, [FreeplayHinge.from_deg(1.0)], [0.3 * U_f, 0.6 * U_f], directions=("up",),
                         t_transient=3.0, t_record=3.0, U_f=U_f)
    ref = api.as_dict(wing.b)
    assert d["branches"][0]["regime"] == ref["regime"]
    assert d["branches"][0]["rms_normalised"]["beta"] == pytest.approx(ref["rms_normalised"]["beta"], rel=1e-9)


def test_builtin_classical_section_through_the_linear_commands(capsys):
    wing = TypicalSection.from_file(aeroctl.section.builtin_wings()["classical_2dof"])
    d = cli_json(capsys, "modes", "--wing", "classical_2dof")
    assert d["frequencies_hz"] == pytest.approx(wing.frequencies_hz(), rel=1e-12) and len(d["frequencies_hz"]) == 2
    d = cli_json(capsys, "flutter", "--wing", "classical_2dof", "--U-max", "200")
    assert d["speed_m_s"] == pytest.approx(aeroctl.flutter_speed(AeroelasticModel(wing), U_max=200).speed_m_s,
                                           rel=1e-12)
    d = cli_json(capsys, "rootlocus", "--wing", "classical_2dof", "--points", "10", "--U-end", "150")
    assert "plunge" in d["branches"] or "torsion" in d["branches"]


@pytest.mark.parametrize("command", [["simulate", "--U-ratio", "0.5"], ["bifurcation", "--ratios", "0.5"]])
def test_freeplay_commands_refuse_a_locked_flap_in_one_line(capsys, command):
    code = main([*command, "--wing", "classical_2dof", "--U-f-max", "200"])
    err = capsys.readouterr().err
    assert code == 2 and "--wing" in err and "flap" in err and len(err.strip().splitlines()) == 1
