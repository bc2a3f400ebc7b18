"""TorqueLimit: the simulator's saturation, the same in a user's loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.support.programs import flat_metrics
from toolkit.control import TorqueLimit
from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.realtime import InProcessArm, LoopOptions, run_loop
from toolkit.sim.conditions import Conditions
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import entry_from_logs, make_controller, paper_scenario, prepare, run
from toolkit.study.report import result_entry
from toolkit.task import Timing

#: Budget [N m] under SMC's 35 N m peak on the paper arm: it clips.
BUDGET = 30.0


def limited(budget: float = BUDGET, duration: float = 2.0):
    """The paper scenario under a torque limit, shortened."""
    base = paper_scenario()
    return dataclasses.replace(
        base,
        timing=Timing(duration=duration),
        conditions=Conditions(torque_limit=(budget,)),
    )


@pytest.fixture(scope="module")
def experiment():
    return prepare(limited())


class TestTorqueLimit:
    def test_apply_is_the_clip(self):
        """apply = np.clip(tau, -limit, limit) per joint; inf leaves a joint free."""
        rng = np.random.default_rng(0)
        limit = TorqueLimit(np.array([5.0, np.inf, 0.5]))
        for _ in range(50):
            tau = rng.normal(scale=10.0, size=3)
            expected = np.clip(tau, -limit.limit, limit.limit)
            np.testing.assert_array_equal(limit.apply(tau), expected)
            np.testing.assert_array_equal(limit.clip(tau), expected)  # the loop's
            assert limit.clips(tau) == bool(np.any(np.abs(tau) > limit.limit))
            assert limit.clips(tau) == (not np.array_equal(limit.apply(tau), tau))
        assert limit.apply([100.0, -1e9, 0.1]).tolist() == [5.0, -1e9, 0.1]
        assert limit.clipped_joints([6.0, 1e9, -0.6]).tolist() == [True, False, True]
        assert not limit.clips([5.0, 0.0, -0.5])  # on the limit is not clipped

    def test_batched_rows(self):
        """A (B, nv) limit clips a (B, nv) torque row by row; (nv,) broadcasts."""
        tau = np.array([[3.0, -3.0], [3.0, -3.0]])
        rows = TorqueLimit(np.array([[1.0, 2.0], [4.0, 4.0]]))
        np.testing.assert_array_equal(rows.apply(tau), [[1.0, -2.0], [3.0, -3.0]])
        np.testing.assert_array_equal(
            TorqueLimit(np.array([1.0, 2.0])).apply(tau), [[1.0, -2.0], [1.0, -2.0]]
        )

    def test_from_model(self, experiment):
        """URDF effort limits (500 N m on the paper arm), or a budget broadcast."""
        model = experiment.model
        np.testing.assert_array_equal(
            TorqueLimit.from_model(model).limit, model.effort_limits
        )
        assert TorqueLimit.from_model(model, 50.0).limit.tolist() == [50.0, 50.0]
        assert TorqueLimit.from_model(model, [50, np.inf]).limit.tolist() == [
            50.0,
            np.inf,
        ]

    def test_read_only(self):
        """The stored limit cannot be changed behind the object's back."""
        limit = TorqueLimit(np.array([1.0, 2.0]))
        with pytest.raises(ValueError):
            limit.limit[0] = 5.0

    @pytest.mark.parametrize(
        "value, error, match",
        [
            ([0.0, 1.0], InvalidParameter, "limit must be > 0"),
            ([-1.0, 1.0], InvalidParameter, "limit must be > 0"),
            ([np.nan, 1.0], InvalidParameter, "limit must be > 0"),
            (["a", "b"], InvalidParameter, "limit must be numbers"),
            (5.0, DimensionMismatch, "limit must be one limit per joint"),
            ([], DimensionMismatch, "limit must be one limit per joint"),
        ],
    )
    def test_bad_limits_refused(self, value, error, match):
        """Not > 0 (NaN, 0, negative), not numbers, a scalar: refused, named."""
        with pytest.raises(error, match=match):
            TorqueLimit(value)

    @pytest.mark.parametrize(
        "budget, error, match",
        [
            (0.0, InvalidParameter, "budget must be > 0"),
            (np.nan, InvalidParameter, "budget must be > 0"),
            ([1.0, 2.0, 3.0], DimensionMismatch, "budget has 3 values for a 2-joint"),
        ],
    )
    def test_bad_budget_refused(self, experiment, budget, error, match):
        with pytest.raises(error, match=match):
            TorqueLimit.from_model(experiment.model, budget)

    def test_wrong_torque_length_refused(self):
        """A torque for another number of joints (or a scalar) is not broadcast."""
        limit = TorqueLimit(np.array([1.0, 2.0]))
        for tau in (np.ones(3), 1.0):
            with pytest.raises(DimensionMismatch, match="the limit is for 2 joints"):
                limit.apply(tau)


def test_the_simulator_saturates_with_it(experiment):
    """Every logged torque of a saturated run is TorqueLimit.apply of the law's."""
    controller = make_controller(experiment, "smc")
    result = run(experiment, controller).result
    limit = TorqueLimit.from_model(experiment.model, BUDGET)
    reference = experiment.reference
    clipped = 0
    for k in range(len(result.t)):
        law = controller.compute(
            result.t[k], result.q[k], result.v[k], *reference.at(result.t[k])
        ).tau
        np.testing.assert_array_equal(result.tau[k], limit.apply(law))
        clipped += limit.clips(law)
    assert 0 < clipped < len(result.t)  # the budget binds, not always
    assert np.abs(result.tau).max() == BUDGET


@pytest.mark.parametrize("name", ["smc", "sta"])
def test_a_users_loop_with_the_limit_equals_toolkit_run(experiment, name):
    """run_loop + InProcessArm(PinocchioPlant) + TorqueLimit: toolkit.run's metrics
    under the same torque limit (a stateful law's state advanced too)."""
    expected = result_entry(run(experiment, make_controller(experiment, name)))
    model, reference = experiment.model, experiment.reference
    arm = InProcessArm(PinocchioPlant(model), experiment.q0, experiment.v0, 1e-3)
    options = LoopOptions(1000.0, len(reference.t) / 1000.0, paced=False)
    limit = TorqueLimit.from_model(model, BUDGET)
    result = run_loop(arm, make_controller(experiment, name), reference, options, limit)
    entry = entry_from_logs(
        model, reference, **result.logs(), axes=experiment.scenario.axes
    )
    a, b = flat_metrics(entry), flat_metrics(expected)
    assert a.keys() == b.keys()
    for key in b:
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-300), key
    assert entry["peak_torque"]["q1"] == BUDGET
    assert result.report.clipped == int(
        (np.abs(result.commanded) > BUDGET).any(axis=1).sum()
    )
    assert 0 < result.report.clipped < result.report.cycles
    assert "clipped cycles" in result.report.lines()[0]


def test_run_loop_without_a_limit_reports_none(experiment):
    """No limit: the law's torque is written as it is, clipped is None."""
    arm = InProcessArm(
        PinocchioPlant(experiment.model), experiment.q0, experiment.v0, 1e-3
    )
    options = LoopOptions(1000.0, 0.05, paced=False)
    result = run_loop(
        arm, make_controller(experiment, "smc"), experiment.reference, options
    )
    assert result.report.clipped is None
    np.testing.assert_array_equal(result.tau, result.commanded)
    assert "clipped" not in result.report.lines()[0]


def test_run_loop_refuses_a_limit_for_another_arm(experiment):
    arm = InProcessArm(
        PinocchioPlant(experiment.model), experiment.q0, experiment.v0, 1e-3
    )
    with pytest.raises(
        DimensionMismatch, match="limit has shape \\(3,\\) for a 2-joint"
    ):
        run_loop(
            arm,
            make_controller(experiment, "smc"),
            experiment.reference,
            LoopOptions(duration=0.01, paced=False),
            TorqueLimit(np.ones(3)),
        )
