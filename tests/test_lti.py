"""control.StateSpace export: named signals, consistency with the model."""

import control
import numpy as np
import pytest

from aeroctl.lti import to_statespace
from aeroctl.model import AeroelasticModel


@pytest.mark.parametrize("kind,M", [("peters", None), ("rom", 4), ("rom-sc", 2)])
def test_named_signals(kind, M):
    m = AeroelasticModel(kind=kind, M=M)
    sys = to_statespace(m, 20.0, gust=True)
    assert isinstance(sys, control.StateSpace)
    assert sys.input_labels == ["hinge_moment", "gust"]
    assert sys.output_labels == ["h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot"]
    assert sys.state_labels == m.state_names
    assert sys.state_labels[:3] == ["h", "alpha", "beta"]
    np.testing.assert_allclose(np.sort_complex(sys.poles()), np.sort_complex(m.eigenvalues(20.0)))


def test_hinge_moment_only_by_default():
    sys = to_statespace(AeroelasticModel(kind="rom", M=4), 10.0)
    assert sys.ninputs == 1


def test_positive_hinge_moment_deflects_flap_trailing_edge_down():
    sys = to_statespace(AeroelasticModel(kind="rom", M=4), 10.0)
    dc = control.dcgain(sys)
    assert dc[2] > 0  # beta


def test_export_refuses_bad_input():
    with pytest.raises(ValueError, match="U"):
        to_statespace(AeroelasticModel(), -1.0)
    with pytest.raises(TypeError, match="AeroelasticModel"):
        to_statespace("peters", 10.0)


def test_fractional_speed_gives_a_valid_system_name():
    sys = to_statespace(AeroelasticModel(kind="rom", M=4), 23.5)
    assert sys.name == "rom_U23p5"
