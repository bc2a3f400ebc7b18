"""Fixtures shared by every test: the paper's scenario, model and reference.

The helpers that tests import are in tests/support/.
"""

import os
from pathlib import Path

import numpy as np
import pytest

from tests.support.programs import CHECKOUT
from tests.support.scopes import per_session
from toolkit.robot.source import load_robot
from toolkit.study.experiment import desired_trajectory
from toolkit.study.scenario import paper_scenario


@pytest.fixture(scope=per_session)
def scenario():
    return paper_scenario()


@pytest.fixture(scope=per_session)
def model(scenario):
    return load_robot(scenario.robot)


@pytest.fixture(scope=per_session)
def reference(model, scenario):
    return desired_trajectory(model, scenario)


@pytest.fixture(scope=per_session)
def q0(scenario):
    """The paper's initial configuration (π/3, -π/3)."""
    return np.array(scenario.start.q0)


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def _listing(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder`` with its size and mtime (empty if none)."""
    if not folder.is_dir():
        return {}
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in folder.rglob("*")
        if p.is_file()
    }


@pytest.fixture(scope="session", autouse=True)
def _outside_the_checkout(tmp_path_factory):
    """Run the suite from a temporary folder and check the checkout's out/.

    Programs write relative outputs (``out/sweep``, ``out/robustness``) into
    their working folder: the suite's is a temporary one, so a user's
    ``out/`` is never touched; the check fails the session if it was.
    """
    before = _listing(CHECKOUT / "out")
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    yield
    os.chdir(here)
    assert _listing(CHECKOUT / "out") == before, "a test wrote into the checkout's out/"
