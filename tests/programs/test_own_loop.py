"""The loop of docs/own_loop.md, run as written, gives toolkit.run's metrics."""

import contextlib
import dataclasses
import io
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

if not os.environ.get("SMC_REQUIRE_MUJOCO"):
    pytest.importorskip("mujoco")

from tests.support.programs import flat_metrics, run_example
from toolkit.sim.conditions import Conditions
from toolkit.study.experiment import make_controller, prepare, run
from toolkit.study.report import result_entry
from toolkit.study.scenario import paper_scenario

PAGE = Path(__file__).resolve().parents[2] / "docs" / "own_loop.md"


def page_loop() -> str:
    """The first Python block of the page."""
    return re.search(r"```python\n(.*?)```", PAGE.read_text(), re.S).group(1)


def assert_same(actual, expected, rtol=1e-8):
    a, b = flat_metrics(actual), flat_metrics(expected)
    assert a.keys() == b.keys()
    for key in b:
        assert a[key] == pytest.approx(b[key], rel=rtol, abs=1e-300), key
    assert actual["diverged"] is expected["diverged"] is False


@pytest.fixture(scope="module")
def experiment():
    return prepare(paper_scenario())


def test_the_loop_is_short():
    """The page's loop stays under 30 lines, imports included."""
    assert len(page_loop().strip().splitlines()) < 30


def test_the_loop_uses_documented_names_only():
    """It imports from the documented public modules, nothing private."""
    imports = re.findall(r"^from (\S+) import (.+)$", page_loop(), re.M)
    assert {module for module, _ in imports} == {"toolkit.mujoco", "toolkit.study"}
    assert not any(
        name.strip().startswith("_")
        for _, names in imports
        for name in names.split(",")
    )


@pytest.mark.parametrize("name", ["smc", "ftsmc", "ppsmc"])
def test_page_loop_matches_toolkit_run(experiment, name):
    """Run as written (controller swapped), it gives circle_tracking's metrics."""
    code = page_loop().replace('"ppsmc"', repr(name))
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()) as out:
        exec(compile(code, str(PAGE), "exec"), namespace)
    expected = result_entry(run(experiment, make_controller(experiment, name)))
    assert_same(namespace["entry"], expected)
    if name == "ppsmc":  # the page quotes what it prints
        printed = eval(out.getvalue())
        quoted = re.search(r"It prints `(\{.*?\})`", PAGE.read_text(), re.S).group(1)
        assert printed == pytest.approx(eval(quoted.replace("\n", " ")), rel=1e-12)


def test_page_limit_loop_runs(experiment):
    """The page's TorqueLimit block, after its first loop, with a 30 N m budget:
    it counts the clipped cycles and never sends more."""
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)
    block = next(b for b in blocks if "TorqueLimit" in b)
    assert "TorqueLimit.from_model(experiment.model)" in block
    code = page_loop().replace('"ppsmc"', '"smc"') + block.replace(
        "from_model(experiment.model)", "from_model(experiment.model, 30.0)"
    )
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(code, str(PAGE), "exec"), namespace)
    assert 0 < namespace["clipped"] < namespace["steps"]
    assert np.abs(namespace["tau"]).max() <= 30.0


def test_example_matches_the_page(experiment):
    """examples/own_loop.py at 1000 Hz gives the same entry."""
    done = run_example("own_loop.py", "--ctrl", "ftsmc")
    assert done.returncode == 0, done.stderr
    expected = result_entry(run(experiment, make_controller(experiment, "ftsmc")))
    assert_same(json.loads(done.stdout), expected)


@pytest.mark.slow
def test_realtime_loop_runs_at_its_rate():
    """--realtime: paced on the wall clock by run_loop, every cycle run; the arm's
    time is its own (k / rate), so the entry is the unpaced run's."""
    args = ("own_loop.py", "--ctrl", "smc", "--rate", "500", "--duration", "1")
    paced, unpaced = run_example(*args, "--realtime"), run_example(*args)
    assert paced.returncode == unpaced.returncode == 0, paced.stderr
    assert json.loads(paced.stdout) == json.loads(unpaced.stdout)
    assert re.search(r"smc: 501 steps at 500 Hz, \d+ late", paced.stderr)
    assert "smc: 501 steps at 500 Hz, 0 late" in unpaced.stderr


def test_example_saturates_as_the_simulator(experiment):
    """--torque-limit 30: toolkit.run's entry (MuJoCo) under the same limit, and
    the clipped cycles counted on stderr."""
    done = run_example(
        "own_loop.py", "--ctrl", "smc", "--torque-limit", "30", "--duration", "2"
    )
    assert done.returncode == 0, done.stderr
    base = paper_scenario()
    scenario = dataclasses.replace(
        base,
        timing=dataclasses.replace(base.timing, duration=2.0),
        conditions=Conditions(torque_limit=(30.0,)),
    )
    limited = prepare(scenario)
    expected = result_entry(
        run(limited, make_controller(limited, "smc"), plant="mujoco")
    )
    assert_same(json.loads(done.stdout), expected)
    found = re.search(r"(\d+) clipped cycles", done.stderr)
    assert found and 0 < int(found.group(1)) < 2001, done.stderr


def test_example_refuses_a_bad_limit():
    done = run_example("own_loop.py", "--torque-limit", "0")
    assert done.returncode == 2
    assert "--torque-limit must be > 0 N m" in done.stderr


class HiccupClock:
    """time.perf_counter/sleep of a machine that stalls 10 ms every 40 reads."""

    def __init__(self):
        self.now, self.reads = 100.0, 0

    def perf_counter(self) -> float:
        self.reads += 1
        self.now += 1e-5 + (0.01 if self.reads % 40 == 0 else 0.0)
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += max(seconds, 0.0)


def test_realtime_loop_counts_late_cycles_and_goes_on(monkeypatch):
    """A cycle that overruns its deadline is counted and the loop goes on to
    the end (it used to end there, silently, after a random number of steps)."""
    import importlib.util

    path = PAGE.parent.parent / "examples" / "own_loop.py"
    spec = importlib.util.spec_from_file_location("own_loop_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    import toolkit.realtime.loop as runner  # the loop the example runs

    clock = HiccupClock()
    monkeypatch.setattr(runner.time, "perf_counter", clock.perf_counter)
    monkeypatch.setattr(runner.time, "sleep", clock.sleep)
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = example.main(
            ["--ctrl", "smc", "--rate", "500", "--realtime", "--duration", "1"]
        )
    assert code == 0
    found = re.search(
        r"smc: (\d+) steps at 500 Hz, (\d+) late cycles .*, completed", err.getvalue()
    )
    assert found, err.getvalue()
    steps, late = int(found.group(1)), int(found.group(2))
    assert late > 0 and steps == 501, err.getvalue()  # every cycle ran
    assert json.loads(out.getvalue())["diverged"] is False
