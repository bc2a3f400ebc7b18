import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from toolkit.control.controller import Controller, ControlOutput
from toolkit.control.gains import Gains
from toolkit.robot.source import load_robot
from toolkit.study.experiment import desired_trajectory
from toolkit.study.scenario import paper_scenario
from toolkit.task.reference import JointTrajectory


def _mapping_tests_to_code() -> bool:
    """True while mutmut records which code each test runs (its "stats" run)."""
    return os.environ.get("MUTANT_UNDER_TEST") == "stats"


def per_session(fixture_name, config):
    """Session scope, but per test while mutmut maps tests to code.

    mutmut credits a test with the functions run during it; a shared fixture
    runs inside the first test that asks for it only, so the tests that reuse
    it would never be run against a mutant of, say, the IK. Per-test fixtures
    during that one run fix the map; every other run keeps the shared ones.
    """
    return "function" if _mapping_tests_to_code() else "session"


def per_module(fixture_name, config):
    """Module scope, but per test while mutmut maps tests to code."""
    return "function" if _mapping_tests_to_code() else "module"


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


def random_states(rng, count=20):
    for _ in range(count):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-3.0, 3.0, 2)
        a = rng.uniform(-5.0, 5.0, 2)
        yield q, v, a


EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run_example(script, *args, timeout=300):
    """Run ``examples/<script>`` with ``args``; stdout/stderr captured as text."""
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def circle_tracking(*args, cwd=None):
    """Run ``examples/circle_tracking.py --no-viewer *args``; output as text."""
    return subprocess.run(
        [sys.executable, str(EXAMPLES / "circle_tracking.py"), "--no-viewer", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def spawned_children(pid: int) -> list:
    """The processes ``pid`` started through multiprocessing's spawn (Dask's
    workers, the arm stand-in), not its resource tracker; psutil processes."""
    psutil = pytest.importorskip("psutil")
    found = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            line = " ".join(child.cmdline())
        except psutil.Error:
            continue
        if "multiprocessing.spawn" in line and "resource_tracker" not in line:
            found.append(child)
    return found


def flat_metrics(entry: dict) -> dict:
    """Every number of a JSON result entry, by dotted key (``rmse.x``)."""
    out = {}
    for key, value in entry.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = value
    return out


def hold(q_d, duration=1.0, dt=1e-3):
    """Reference that holds the configuration q_d still for ``duration`` [s]."""
    t = np.arange(round(duration / dt) + 1) * dt
    zeros = np.zeros((len(t), len(q_d)))
    return JointTrajectory(t, np.tile(q_d, (len(t), 1)), zeros, zeros.copy())


class ConstantTorque(Controller):
    """Test double: applies a fixed torque whatever the state."""

    name = "constant"
    gains_type = Gains

    def __init__(self, model, tau):
        self.tau = np.asarray(tau, dtype=float)
        super().__init__(model, Gains())

    def _bind(self, nv):
        pass

    def acceleration(self, t, e, de, a_d, terms=None):
        # The torque does not depend on (e, de): compute() applies it as is.
        raise NotImplementedError("ConstantTorque sets the torque in compute()")

    def compute(self, t, q, v, q_d, v_d, a_d, terms=None):
        return ControlOutput(self.tau, np.zeros_like(self.tau), None)


CHECKOUT = Path(__file__).resolve().parent.parent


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
