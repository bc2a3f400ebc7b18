import math

import numpy as np
import pytest

from toolkit.model import PinocchioModel
from toolkit.scenario import desired_trajectory, paper_scenario


@pytest.fixture(scope="session")
def scenario():
    return paper_scenario()


@pytest.fixture(scope="session")
def model(scenario):
    return PinocchioModel.from_urdf(scenario.urdf)


@pytest.fixture(scope="session")
def reference(model, scenario):
    return desired_trajectory(model, scenario)


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def random_states(rng, count=20):
    for _ in range(count):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-3.0, 3.0, 2)
        a = rng.uniform(-5.0, 5.0, 2)
        yield q, v, a
