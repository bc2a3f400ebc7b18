"""The experiment engine: references prepared once, batches equal to serial runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import toolkit.study.engine as engine
from toolkit.control.smc import SMCGains
from toolkit.exceptions import InvalidParameter
from toolkit.sim.conditions import Conditions
from toolkit.study import make_controller, paper_scenario, prepare, run
from toolkit.study.engine import ExperimentCache, Trial, run_trials
from toolkit.values import canonical


@pytest.fixture(scope="module")
def short():
    paper = paper_scenario()
    return dataclasses.replace(
        paper, timing=dataclasses.replace(paper.timing, duration=0.3)
    )


def with_gains(scenario, **gains):
    return dataclasses.replace(scenario, gains={"smc": SMCGains(**gains)})


def test_reference_prepared_once(short, monkeypatch):
    """Trials that differ in gains and conditions share one prepared reference."""
    calls = []
    real = engine.prepare

    def counting(scenario, *args):
        calls.append(scenario)
        return real(scenario, *args)

    monkeypatch.setattr(engine, "prepare", counting)
    trials = [
        Trial(with_gains(short, k2=5.0), "smc"),
        Trial(with_gains(short, k2=9.0), "smc"),
        Trial(dataclasses.replace(short, conditions=Conditions(payload=0.3)), "ppsmc"),
        Trial(short, "ftsmc"),
    ]
    outcomes = run_trials(trials)
    assert len(calls) == 1
    assert [o.error for o in outcomes] == [None] * 4
    assert [o.batch_size for o in outcomes] == [2, 2, 1, 1]


def test_batched_trials_equal_serial_runs(short):
    """A batch of trials gives each the numbers toolkit.run gives it alone."""
    scenarios = [
        with_gains(short, k2=5.0),
        dataclasses.replace(
            with_gains(short, k2=8.0),
            conditions=Conditions(mass_scale=1.2, noise_q=1e-4, torque_limit=(40.0,)),
        ),
    ]
    outcomes = run_trials([Trial(s, "smc") for s in scenarios])
    for scenario, outcome in zip(scenarios, outcomes):
        experiment = prepare(scenario)
        alone = run(experiment, make_controller(experiment, "smc"))
        assert outcome.batch_size == 2
        assert outcome.run is not None and outcome.run.metrics is not None
        np.testing.assert_array_equal(outcome.run.result.q, alone.result.q)
        np.testing.assert_array_equal(outcome.run.result.tau, alone.result.tau)
        assert outcome.run.metrics == alone.metrics
        np.testing.assert_array_equal(outcome.run.error, alone.error)


def test_failures_recorded_per_trial(short):
    """A trial that cannot start is recorded; the others still run."""
    outcomes = run_trials([Trial(short, "nope"), Trial(short, "smc")])
    assert outcomes[0].run is None
    assert outcomes[0].error.startswith("InvalidParameter: unknown controller 'nope'")
    assert outcomes[1].error is None and outcomes[1].run is not None


def test_strict_raises_before_simulating(short, monkeypatch):
    """With strict, a bad trial raises before any trial is simulated."""
    simulated = []
    monkeypatch.setattr(engine, "run", lambda *a, **k: simulated.append(a))
    with pytest.raises(InvalidParameter, match="unknown controller 'nope'"):
        run_trials([Trial(short, "smc"), Trial(short, "nope")], strict=True)
    assert simulated == []


def test_cache_is_bounded(short):
    """The cache keeps at most its size, the least recently used going first."""
    cache = ExperimentCache(size=1)
    a = cache.get(short)
    assert cache.get(short) is a
    other = dataclasses.replace(
        short, timing=dataclasses.replace(short.timing, duration=0.2)
    )
    cache.get(other)
    assert cache.get(short) is not a


@pytest.mark.parametrize(
    ("a", "b", "equal"),
    [
        (0.1, 0.1, True),
        (0.1, np.nextafter(0.1, 1.0), False),
        (np.float64(2.5), 2.5, True),
        (np.array([1.0, 2.0]), np.array([1.0, 2.0]), True),
        (np.array([1.0, 2.0]), (1.0, 2.0), False),
        (np.array([[1.0, 2.0]]), np.array([1.0, 2.0]), False),
        ({"a": 1, "b": 2}, {"b": 2, "a": 1}, True),
        (SMCGains(k2=5.0), SMCGains(k2=5.0), True),
        (SMCGains(k2=5.0), SMCGains(k2=5.000001), False),
        ("5", 5.0, False),
    ],
)
def test_canonical_form(a, b, equal):
    """Canonical forms are equal exactly when the values are (bit for bit)."""
    assert (canonical(a) == canonical(b)) is equal
    hash(canonical(a))


def test_closed_form_model_runs_end_to_end():
    """A pure-numpy RobotModel (tests/support/two_link.py) goes through prepare and run,
    and gives the Pinocchio model's metrics (closed forms against crba/rnea/aba)."""
    from tests.support.two_link import TwoLink

    paper = paper_scenario()
    scenario = dataclasses.replace(
        paper, timing=dataclasses.replace(paper.timing, duration=1.0)
    )
    ours = prepare(scenario, model=TwoLink())
    theirs = prepare(scenario)
    np.testing.assert_allclose(ours.reference.q, theirs.reference.q, atol=1e-12)
    for name in ("smc", "ftsmc", "ppsmc"):
        a = run(ours, make_controller(ours, name))
        b = run(theirs, make_controller(theirs, name))
        assert a.metrics is not None and b.metrics is not None
        for label, value in b.metrics.rmse.items():
            assert a.metrics.rmse[label] == pytest.approx(value, rel=1e-12), name


# Gaps of the issue #26 mutation run (docs/testing.md): the batch key's plant
# and shared gain fields were dropped by mutants no test noticed (trials
# differing only there would have shared one batch).


def test_batch_key_tells_plants_and_shared_gain_fields_apart(short):
    key = engine.batch_key
    base = Trial(with_gains(short, k2=5.0), "smc")
    assert key(base) == key(Trial(with_gains(short, k2=9.0), "smc"))  # batchable
    assert key(base) != key(Trial(with_gains(short, k2=5.0), "smc", plant="mujoco"))
    layer = with_gains(short, k2=5.0, switching="sat", phi=0.05)
    assert key(base) != key(Trial(layer, "smc"))
