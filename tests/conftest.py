"""Shared fixtures and pinned constants.

The flutter speeds below are *measured* values of the code (designs/model.md),
pinned here so that tests of the freeplay and closed-loop code scale by a fixed
number instead of one computed by the code under test. Each is checked against
the code, to a tight tolerance, by one test in tests/test_flutter.py.
"""

import concurrent.futures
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

from aeroctl.model import AeroelasticModel  # noqa: E402
from aeroctl.section import TypicalSection, builtin_wings  # noqa: E402

#: Flutter speed of the default model (paper's wing, full Peters N = 10, n = 10) [m/s], measured.
U_F_PETERS = 24.1989
#: Flutter speed of the eigenmode ROM M = 4 (N = 10) of the same wing [m/s], measured.
U_F_ROM4 = 24.1993
#: Flutter speed of the ROM with static correction, M = 2 [m/s], measured.
U_F_ROM_SC2 = 24.0325
#: Relative tolerance to which the pinned speeds are checked against the code [-].
U_F_PIN_RTOL = 2e-5


@pytest.fixture(scope="session")
def wing():
    """The paper's wing, ``TypicalSection()``."""
    return TypicalSection()


@pytest.fixture(scope="session")
def classical_2dof():
    """The classical pitch-plunge section (shipped wing file, flap locked)."""
    return TypicalSection.from_file(builtin_wings()["classical_2dof"])


@pytest.fixture(scope="session")
def peters10():
    """The default model: full Peters, N = 10."""
    return AeroelasticModel()


@pytest.fixture(scope="session")
def rom4():
    """Eigenmode ROM, M = 4 of N = 10."""
    return AeroelasticModel(kind="rom", M=4)


@pytest.fixture(scope="session")
def U_f():
    """Linear flutter speed of the ROM M = 4 [m/s] (the pinned, measured :data:`U_F_ROM4`)."""
    return U_F_ROM4


@pytest.fixture(scope="session")
def U_f_peters():
    """Linear flutter speed of the default full Peters model [m/s] (pinned :data:`U_F_PETERS`)."""
    return U_F_PETERS


@pytest.fixture
def counting_executor():
    """A thread-pool executor class that counts the jobs submitted to it (``.submitted``)."""

    class Counting(concurrent.futures.ThreadPoolExecutor):
        submitted = 0

        def submit(self, *args, **kwargs):
            Counting.submitted += 1
            return super().submit(*args, **kwargs)

    return Counting
