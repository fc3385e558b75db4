import os

import matplotlib
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")

from aeroctl.model import AeroelasticModel  # noqa: E402
from aeroctl.section import TypicalSection  # noqa: E402


@pytest.fixture(scope="session")
def wing():
    return TypicalSection()


@pytest.fixture(scope="session")
def peters10():
    return AeroelasticModel()
