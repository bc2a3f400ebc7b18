"""Tuning searches gains one batch per population; its best cost is a real run's."""

import json
import math
import shlex
import subprocess
import sys

import numpy as np
import pytest

from tests.support.programs import EXAMPLES, run_example
from toolkit.cli.grammar import parse_bound
from toolkit.cli.tune import check_command
from toolkit.exceptions import InvalidParameter
from toolkit.study import make_controller, prepare, run
from toolkit.study.parameters import with_parameters
from toolkit.sweep import SweepSpec
from toolkit.sweep.tuning import (
    PENALTY,
    Bound,
    Evaluator,
    TuningSpec,
    tune,
    violation,
)

SWEEP = SweepSpec(("smc",), fixed={"scenario.duration": 0.5})


class TestTuningSpec:
    def test_not_tunable_key(self):
        """A shared (non per-joint) gain cannot be tuned; the message lists keys."""
        with pytest.raises(InvalidParameter, match="^ftsmc.a: not tunable"):
            TuningSpec(SweepSpec(("ftsmc",)), (Bound("ftsmc.a", 1.0, 9.0),))

    def test_other_controllers_key(self):
        """A key of another controller is refused."""
        with pytest.raises(InvalidParameter, match="^ppsmc.c: not tunable"):
            TuningSpec(SweepSpec(("smc",)), (Bound("ppsmc.c", 1.0, 9.0),))

    def test_budget_is_typed(self):
        """The torque budget is typed scenario values, members typed gains."""
        spec = TuningSpec(SWEEP, (Bound("smc.k2", 1.0, 9.0),), torque_limit=50)
        assert spec.budget == (("scenario.torque_limit", (50.0,)),)
        assert spec.assignments([2.5]) == (("smc.k2", (2.5,)),)

    def test_no_saturation_constrains_the_commanded_torque(self):
        """clip=False: no saturation in the runs, the commanded peak must fit.

        SMC's peak on the paper arm is 35 N m: under a 30 N m budget it is
        feasible saturated (it survives the clipping) and penalised unsaturated.
        """
        bounds = (Bound("smc.k2", 1.0, 9.0),)
        clipped = TuningSpec(SWEEP, bounds, torque_limit=30)
        free = TuningSpec(SWEEP, bounds, torque_limit=30, clip=False)
        assert free.budget == () and free.simulated().fixed == SWEEP.fixed
        assert "--torque-limit" not in check_command(free, [], ["prog"])
        assert "--torque-limit" in check_command(clipped, [], ["prog"])
        assert Evaluator(clipped).costs([[5.0]])[0] < PENALTY
        assert Evaluator(free).costs([[5.0]])[0] >= PENALTY

    def test_bad_interval(self):
        """LOW must be below HIGH; the form is KEY=LOW:HIGH."""
        with pytest.raises(InvalidParameter) as err:
            parse_bound("smc.k2=5:1")
        assert str(err.value) == "--tune smc.k2: need LOW < HIGH, got 5:1"
        with pytest.raises(InvalidParameter, match="^smc.k2: need LOW < HIGH"):
            Bound("smc.k2", 5.0, 1.0)
        with pytest.raises(InvalidParameter, match="expects KEY=LOW:HIGH"):
            parse_bound("smc.k2=5")


def test_each_population_is_one_batch_and_best_is_a_real_run():
    """Batches of popsize x gains runs; the best cost equals a serial run's."""
    spec = TuningSpec(
        SWEEP,
        (parse_bound("smc.k2=1:40"), parse_bound("smc.lam=1:30")),
        popsize=3,
        maxiter=2,
    )
    generations = []
    result = tune(spec, lambda g, c, f, n: generations.append((g, c)))
    assert result.generations == len(generations) == 2  # initial + 1: maxiter=2
    assert result.evaluations == 2 * 3 * 2
    costs = [c for _, c in generations]
    assert costs == sorted(costs, reverse=True)
    scenario = with_parameters(
        SWEEP.base_scenario(), [*SWEEP.fixed, *result.assignments]
    )
    experiment = prepare(scenario)
    alone = run(experiment, make_controller(experiment, "smc"))
    ee = math.hypot(alone.metrics.rmse["x"], alone.metrics.rmse["y"])
    assert ee == pytest.approx(result.cost, rel=1e-9)
    assert result.feasible
    default = run(
        experiment,
        make_controller(
            prepare(with_parameters(SWEEP.base_scenario(), SWEEP.fixed)), "smc"
        ),
    )
    assert result.cost < math.hypot(
        default.metrics.rmse["x"], default.metrics.rmse["y"]
    )


def test_cli_writes_json(tmp_path):
    """tune_gains.py prints the best gains and a command to check them."""
    out = tmp_path / "t.json"
    proc = run_example(
        "tune_gains.py", "--ctrl", "smc", "--tune", "smc.k2=1:40", "--duration",
        "0.5", "--popsize", "3", "--maxiter", "1", "--json", out, "--workers", "0",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    check = f"check: python {EXAMPLES / 'circle_tracking.py'} --ctrl smc"
    assert check in proc.stdout  # run from the example: the example beside it
    doc = json.loads(out.read_text())
    assert set(doc["best"]) == {"smc.k2"} and doc["generations"] == 1
    bad = run_example("tune_gains.py", "--tune", "smc.nope=1:2")
    assert bad.returncode == 2 and bad.stderr.startswith("error: --tune smc.nope")


BUDGET = ("--duration", "0.5", "--torque-limit", "50")


class TestPenalty:
    def test_violations_are_ordered_and_finite(self):
        """Cannot start > diverged early > late > any other; more is worse."""
        limits = np.array([50.0, 50.0])
        ok = {"status": "ok", "bound_violations": 0, "peak_torque.q1": 50.0,
              "peak_torque.q2": 10.0}  # fmt: skip
        rows = [
            {"status": "failed"},
            {"status": "diverged", "diverged_at_s": 0.01},
            {"status": "diverged", "diverged_at_s": 0.4},
            {**ok, "bound_violations": 5000, "peak_torque.q2": 60.0},
            {**ok, "bound_violations": 5000},
            {**ok, "bound_violations": 3},
            ok,
        ]
        v = [violation(r, limits, 0.5) for r in rows]
        assert v == sorted(v, reverse=True) and len(set(v)) == len(v)
        more = violation({**ok, "peak_torque.q2": 70.0}, limits, 0.5)
        assert more > violation({**ok, "peak_torque.q2": 60.0}, limits, 0.5) >= 1
        assert v[-1] == 0 and all(x >= 1 for x in v[:-1])
        assert all(math.isfinite(PENALTY * (1 + x)) for x in v)


@pytest.fixture(scope="module")
def tuned_twice(tmp_path_factory):
    """PPSMC tuned under 50 N m on a short scenario, run twice."""
    out = tmp_path_factory.mktemp("tune")
    args = ("--ctrl", "ppsmc", "--tune", "ppsmc.mu=0.5:10", "--tune",
            "ppsmc.c=5:150", *BUDGET, "--popsize", "3", "--maxiter", "2",
            "--seed", "3", "--workers", "0")  # fmt: skip
    procs = [run_example("tune_gains.py", *args, "--json", out / f"{i}.json")
             for i in range(2)]  # fmt: skip
    for proc in procs:
        assert proc.returncode == 0, proc.stderr
    docs = [json.loads((out / f"{i}.json").read_text()) for i in range(2)]
    return procs[0], docs


class TestTorqueBudget:
    @pytest.fixture
    def tuned(self, tuned_twice):
        return tuned_twice

    def test_same_seed_same_result(self, tuned):
        """The same command gives the same gains and cost."""
        _, (a, b) = tuned
        assert a["best"] == b["best"] and a["cost"] == b["cost"]

    def test_constraints_hold_and_no_worse(self, tuned):
        """The paper's PPSMC leaves its bound under 50 N m; the tuned one does not."""
        proc, (doc, _) = tuned
        before, after = doc["before"], doc["after"]
        assert before["status"] == "diverged"
        assert before["diverged_at_s"] == pytest.approx(0.022, abs=1.5e-3)
        assert doc["feasible"] and after["status"] == "ok"
        assert after["bound_violations"] == 0
        assert max(after["peak_torque.q1"], after["peak_torque.q2"]) <= 50.0
        assert after["rmse.ee"] == doc["cost"]
        assert "generation 2: best rmse.ee = " in proc.stdout  # --maxiter 2
        assert "generation 3:" not in proc.stdout
        assert doc["set_arguments"] == [f"--set {k}={v!r}" for k, v in
                                        doc["best"].items()]  # fmt: skip

    def test_circle_tracking_reproduces_the_tuned_metrics(self, tuned, tmp_path):
        """The printed check command gives the tuned metrics to 1e-9."""
        proc, (doc, _) = tuned
        line = next(x for x in proc.stdout.splitlines() if x.startswith("check: "))
        words = shlex.split(line[len("check: ") :])
        assert words[:2] == ["python", str(EXAMPLES / "circle_tracking.py")]
        assert "--torque-limit" in words
        ct = subprocess.run(  # the printed command itself, as a user runs it
            [sys.executable, *words[1:], "--json", tmp_path / "ct.json"],
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert ct.returncode == 0, ct.stderr
        entry = json.loads((tmp_path / "ct.json").read_text())["results"]["ppsmc"]
        after = doc["after"]
        ee = math.hypot(entry["rmse"]["x"], entry["rmse"]["y"])
        assert ee == pytest.approx(after["rmse.ee"], rel=1e-9)
        for metric in ("rmse", "max_error", "peak_torque", "chattering_index"):
            for label, value in entry[metric].items():
                assert after[f"{metric}.{label}"] == pytest.approx(value, rel=1e-9)


def test_dask_workers_and_robust_quantile(tmp_path):
    """On 2 loopback workers, robust tuning (quantile) agrees with one process."""
    args = ("--ctrl", "smc", "--tune", "smc.k2=1:40", *BUDGET, "--popsize", "3",
            "--maxiter", "1", "--sample", "scenario.payload=uniform:0:1",
            "--samples", "3", "--quantile", "0.5")  # fmt: skip
    local = run_example("tune_gains.py", *args, "--workers", "0", "--json",
                        tmp_path / "a.json")  # fmt: skip
    dask = run_example("tune_gains.py", *args, "--workers", "2", "--json",
                       tmp_path / "b.json")  # fmt: skip
    assert local.returncode == dask.returncode == 0, dask.stderr
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in "ab")
    assert a["best"].keys() == b["best"].keys()
    assert a["cost"] == pytest.approx(b["cost"], rel=1e-9)
    assert a["samples"] == 3 and set(a["robust_cost"]) == {"before", "after"}
    assert a["robust_cost"]["after"] <= a["robust_cost"]["before"]
    assert "x 3 conditions (q0.5)" in local.stdout


def test_bad_tuning_options_exit_2():
    """Bad budget, quantile or sample: one line, exit 2."""
    for extra, start in [
        (("--torque-limit", "-1"), "error: --torque-limit must be positive"),
        (("--quantile", "1.5"), "error: --quantile must be in (0, 1]"),
        (("--sample", "scenario.payload=normal:0:-1"), "error: --sample scenario"),
        (("--set", "scenario.torque_limit=5"), "error: tuning: give the budget"),
        (("--no-saturation",), "error: --no-saturation needs --torque-limit"),
    ]:
        proc = run_example("tune_gains.py", "--tune", "smc.k2=1:2", "--workers",
                           "0", *extra)  # fmt: skip
        assert proc.returncode == 2 and proc.stderr.startswith(start), proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
