import os

import matplotlib
import pytest
from hypothesis import settings

# CI runs the property tests with a fixed example database seed (reproducible
# landings); locally they explore new examples on every run.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")

from aeroctl.flutter import flutter_speed  # noqa: E402
from aeroctl.model import AeroelasticModel  # noqa: E402
from aeroctl.section import TypicalSection  # noqa: E402


@pytest.fixture(scope="session")
def wing():
    return TypicalSection()


@pytest.fixture(scope="session")
def peters10():
    return AeroelasticModel()


@pytest.fixture(scope="session")
def rom4():
    return AeroelasticModel(kind="rom", M=4)


@pytest.fixture(scope="session")
def U_f(rom4):
    """Linear flutter speed of the ROM M = 4 [m/s]."""
    return flutter_speed(rom4).speed_m_s
