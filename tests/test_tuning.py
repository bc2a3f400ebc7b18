"""Tuning searches gains one batch per population; its best cost is a real run's."""

import json

import pytest

from toolkit.cli.parsing import apply_overrides
from toolkit.exceptions import InvalidParameter
from toolkit.study import make_controller, prepare, run
from toolkit.sweep import SweepSpec
from toolkit.sweep.tuning import TuningSpec, parse_bound, tune

from conftest import run_example

SWEEP = SweepSpec(("smc",), fixed=("scenario.duration=0.5",))


class TestTuningSpec:
    def test_not_tunable_key(self):
        """A shared (non per-joint) gain cannot be tuned; the message lists keys."""
        with pytest.raises(InvalidParameter, match="--tune ftsmc.a: not tunable"):
            TuningSpec(SweepSpec(("ftsmc",)), (parse_bound("ftsmc.a=1:9"),))

    def test_other_controllers_key(self):
        """A key of another controller is refused."""
        with pytest.raises(InvalidParameter, match="--tune ppsmc.c: not tunable"):
            TuningSpec(SweepSpec(("smc",)), (parse_bound("ppsmc.c=1:9"),))

    def test_bad_interval(self):
        """LOW must be below HIGH; the form is KEY=LOW:HIGH."""
        with pytest.raises(InvalidParameter, match="need LOW < HIGH, got 5:1"):
            parse_bound("smc.k2=5:1")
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
    result = tune(spec, lambda g, c: generations.append((g, c)))
    assert result.generations == len(generations) == 3  # initial + 2
    assert result.evaluations == 3 * 3 * 2
    costs = [c for _, c in generations]
    assert costs == sorted(costs, reverse=True)
    scenario = apply_overrides(
        SWEEP.base_scenario(), [*SWEEP.fixed, *result.assignments]
    )
    experiment = prepare(scenario)
    alone = run(experiment, make_controller(experiment, "smc"))
    assert alone.metrics.rmse["x"] == pytest.approx(result.cost, rel=1e-9)
    default = run(
        experiment,
        make_controller(
            prepare(apply_overrides(SWEEP.base_scenario(), SWEEP.fixed)), "smc"
        ),
    )
    assert result.cost < default.metrics.rmse["x"]


def test_cli_writes_json(tmp_path):
    """tune_gains.py prints the best gains and a command to check them."""
    out = tmp_path / "t.json"
    proc = run_example(
        "tune_gains.py", "--ctrl", "smc", "--tune", "smc.k2=1:40", "--duration",
        "0.5", "--popsize", "3", "--maxiter", "1", "--json", out,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "check: python examples/circle_tracking.py --ctrl smc" in proc.stdout
    doc = json.loads(out.read_text())
    assert set(doc["best"]) == {"smc.k2"} and doc["generations"] == 2
    bad = run_example("tune_gains.py", "--tune", "smc.nope=1:2")
    assert bad.returncode == 2 and bad.stderr.startswith("error: --tune smc.nope")
