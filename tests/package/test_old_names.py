"""The names renamed for one meaning each still work for one release.

Checked/unchecked pairs are spelled ``compute`` / ``compute_unchecked`` and
``step`` / ``step_unchecked``; ``advance`` is only a law's state update. A
law or a plant written against the old names (``evaluate`` on a controller,
``advance`` on a plant) still runs, with a DeprecationWarning, and gives the
numbers of the new names. "plant" is the plant (``Experiment.plant``, its
name), its conditions ``plant_conditions``; "loop" is native or python, the
loop's conditions ``loop_conditions``; ``RunInputs`` is what a run starts
from (``BatchRun``, its old name), a ``Run`` what it gives.
"""

from __future__ import annotations

import dataclasses
import importlib
import warnings

import numpy as np
import pytest

import toolkit
from toolkit.control import SMC, SMCGains
from toolkit.exceptions import InvalidParameter
from toolkit.sim import (
    BatchRun,
    LoopConditions,
    PinocchioPlant,
    PlantConditions,
    RunInputs,
    simulate,
    simulate_batch,
)
from toolkit.sim.plants import CheckedStep
from toolkit.study import paper_scenario, prepare
from toolkit.task import Timing

ZERO = np.zeros(2)


@pytest.fixture(scope="module")
def short_experiment():
    return prepare(dataclasses.replace(paper_scenario(), timing=Timing(0.2)))


def _short(reference):
    return reference.head(200)


class TestControllerEvaluate:
    def test_a_law_that_overrides_evaluate_warns_once_at_its_definition(self):
        """Overriding the old name warns where the class is defined."""
        with pytest.warns(DeprecationWarning, match=r"evaluate is the old name"):

            class Old(SMC):
                def evaluate(self, t, q, v, q_d, v_d, a_d, terms=None):
                    return super().evaluate(t, q, v, q_d, v_d, a_d, terms)

        assert Old.compute_unchecked is Old.__dict__["evaluate"]

    def test_the_loop_runs_an_override_of_evaluate(self, model, reference, q0):
        """simulate calls a law's ``evaluate`` override; same numbers as SMC."""
        calls = []
        with pytest.warns(DeprecationWarning):

            class Counted(SMC):
                def evaluate(self, t, q, v, q_d, v_d, a_d, terms=None):
                    calls.append(t)
                    return super().evaluate(t, q, v, q_d, v_d, a_d, terms)

        ref = _short(reference)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            old = simulate(model, Counted(model), ref, q0, ZERO)
        new = simulate(model, SMC(model), ref, q0, ZERO)
        assert len(calls) == len(ref.t)
        np.testing.assert_array_equal(old.tau, new.tau)
        np.testing.assert_array_equal(old.q, new.q)

    def test_calling_evaluate_warns_and_is_compute_unchecked(self, model):
        """``controller.evaluate(...)`` warns and gives compute_unchecked's torque."""
        law = SMC(model)
        q, q_d = np.array([0.3, -0.2]), np.array([0.4, -0.6])
        with pytest.warns(DeprecationWarning, match=r"SMC.evaluate is the old name"):
            old = law.evaluate(0.0, q, ZERO, q_d, ZERO, ZERO)
        new = law.compute_unchecked(0.0, q, ZERO, q_d, ZERO, ZERO)
        np.testing.assert_array_equal(old.tau, new.tau)
        np.testing.assert_array_equal(old.s, new.s)

    def test_a_law_on_the_new_name_does_not_warn(self):
        """Overriding ``compute_unchecked`` defines the law without a warning."""
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)

            class New(SMC):
                def compute_unchecked(self, t, q, v, q_d, v_d, a_d, terms=None):
                    return super().compute_unchecked(t, q, v, q_d, v_d, a_d, terms)

        assert New.evaluate is not SMC.evaluate  # the alias follows the override


class OwnPlant:
    """A plant of one's own written for the last release: ``advance``, no
    ``step_unchecked`` (it wraps the Pinocchio plant's numbers)."""

    def __init__(self, model):
        self._inner = PinocchioPlant(model)
        self.nq, self.nv = model.nq, model.nv
        self.advanced = 0

    def reset(self, q, v):
        self._inner.reset(q, v)

    def step(self, t, tau, dt):
        return self._inner.step(t, tau, dt)

    def advance(self, t, tau, dt):
        self.advanced += 1
        return self._inner.step_unchecked(t, tau, dt)


class TestPlantAdvance:
    def test_a_plant_with_only_advance_still_runs(self, model, reference, q0):
        """The loop steps an old plant through its ``advance``, with a warning."""
        ref = _short(reference)
        plant = OwnPlant(model)
        with pytest.warns(DeprecationWarning, match=r"OwnPlant.advance is the old"):
            old = simulate(plant, SMC(model), ref, q0, ZERO)
        new = simulate(PinocchioPlant(model), SMC(model), ref, q0, ZERO)
        assert plant.advanced == len(ref.t) - 1
        np.testing.assert_array_equal(old.q, new.q)
        np.testing.assert_array_equal(old.tau, new.tau)

    def test_a_checked_step_subclass_on_advance_warns_and_steps(self, model):
        """A CheckedStep subclass that implements ``advance`` gets it as
        ``step_unchecked`` (warned at its definition) and its checked step."""
        with pytest.warns(DeprecationWarning, match=r"advance is the old name"):

            class Old(CheckedStep):
                torque_shape = (2,)

                def advance(self, t, tau, dt):
                    return tau * dt, tau

        q, v = Old().step(0.0, [1.0, 2.0], 0.5)
        np.testing.assert_array_equal(q, [0.5, 1.0])
        assert Old.step_unchecked is Old.__dict__["advance"]

    def test_an_advance_override_that_calls_super_does_not_recurse(
        self, model, reference, q0
    ):
        """A PinocchioPlant subclass on the old name, calling super().advance,
        runs once per step (no recursion) and gives the parent's numbers."""
        with pytest.warns(DeprecationWarning):

            class Wrapped(PinocchioPlant):
                steps = 0

                def advance(self, t, tau, dt):
                    type(self).steps += 1
                    return super().advance(t, tau, dt)

        ref = _short(reference)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            old = simulate(Wrapped(model), SMC(model), ref, q0, ZERO)
        new = simulate(PinocchioPlant(model), SMC(model), ref, q0, ZERO)
        assert Wrapped.steps == len(ref.t) - 1
        np.testing.assert_array_equal(old.q, new.q)

    def test_calling_advance_on_a_plant_warns_and_is_step_unchecked(self, model):
        """``PinocchioPlant.advance`` warns and gives step_unchecked's state."""
        tau = np.array([0.3, -0.2])
        plant = PinocchioPlant(model)
        plant.reset(np.array([0.4, -0.6]), ZERO)
        with pytest.warns(DeprecationWarning, match=r"PinocchioPlant.advance is"):
            old = plant.advance(0.0, tau, 1e-3)
        plant.reset(np.array([0.4, -0.6]), ZERO)
        new = plant.step_unchecked(0.0, tau, 1e-3)
        for a, b in zip(old, new):
            np.testing.assert_array_equal(a, b)


class TestExperimentWords:
    """ "plant" is the plant (its name); its conditions are plant_conditions."""

    def test_plant_is_the_name_and_the_conditions_have_their_own_field(
        self, short_experiment
    ):
        """Experiment.plant says which plant; plant/loop_conditions the rest."""
        ex = short_experiment
        assert ex.plant == "pinocchio"
        assert isinstance(ex.plant_conditions, PlantConditions)
        assert isinstance(ex.loop_conditions, LoopConditions)

    def test_engine_and_loop_are_deprecated_names(self, short_experiment):
        """The old ``engine`` and ``loop`` read the new fields, with a warning."""
        ex = short_experiment
        with pytest.warns(DeprecationWarning, match=r"Experiment.engine is the old"):
            assert ex.engine == ex.plant
        with pytest.warns(DeprecationWarning, match=r"Experiment.loop is the old"):
            assert ex.loop is ex.loop_conditions

    def test_conditions_where_the_plant_name_goes_are_refused(self, short_experiment):
        """The old meaning of ``plant`` (the conditions) is refused, not kept."""
        with pytest.raises(InvalidParameter, match=r"Experiment.plant is the plant"):
            dataclasses.replace(
                short_experiment, plant=short_experiment.plant_conditions
            )


class TestRunInputs:
    def test_batch_run_is_run_inputs_with_the_old_keywords(self, short_experiment):
        """BatchRun(..., plant=, loop=) warns and builds the RunInputs of the
        new keywords; its old attribute names read them."""
        ex = short_experiment
        args = (SMCGains(), ex.q0, ex.v0, ex.reference)
        with pytest.warns(DeprecationWarning, match=r"BatchRun is the old name"):
            old = BatchRun(*args, plant=ex.plant_conditions, loop=ex.loop_conditions)
        assert isinstance(old, RunInputs)
        new = RunInputs(
            *args,
            plant_conditions=ex.plant_conditions,
            loop_conditions=ex.loop_conditions,
        )
        assert (old.plant_conditions, old.loop_conditions) == (
            new.plant_conditions,
            new.loop_conditions,
        )
        assert old.plant is ex.plant_conditions and old.loop is ex.loop_conditions
        assert toolkit.BatchRun is BatchRun and toolkit.RunInputs is RunInputs

    def test_a_batch_of_old_runs_gives_the_new_numbers(self, short_experiment):
        """simulate_batch takes BatchRun objects as it takes RunInputs."""
        ex = short_experiment
        args = (SMCGains(), ex.q0, ex.v0, ex.reference)
        with pytest.warns(DeprecationWarning):
            (old,) = simulate_batch(SMC, ex.model, [BatchRun(*args)])
        (new,) = simulate_batch(SMC, ex.model, [RunInputs(*args)])
        np.testing.assert_array_equal(old.q, new.q)


class TestSimulateLoopConditions:
    def test_the_old_loop_keyword_warns_and_is_loop_conditions(
        self, model, reference, q0
    ):
        """simulate(..., loop=LoopConditions) is simulate(..., loop_conditions=)."""
        ref = _short(reference)
        limited = LoopConditions(torque_limit=5.0)
        with pytest.warns(
            DeprecationWarning, match=r"simulate\(loop=\) is the old name"
        ):
            old = simulate(model, SMC(model), ref, q0, ZERO, loop=limited)
        new = simulate(model, SMC(model), ref, q0, ZERO, loop_conditions=limited)
        np.testing.assert_array_equal(old.tau, new.tau)
        assert np.abs(new.tau).max() <= 5.0


#: (module, old name, module, new name): the old public names, still importable.
OLD_NAMES = [
    ("toolkit.sweep", "RunSpec", "toolkit.sweep", "SweepPoint"),
    ("toolkit.sweep.spec", "RunSpec", "toolkit.sweep.spec", "SweepPoint"),
    (
        "toolkit.sim.disturbances",
        "DisturbanceSpec",
        "toolkit.sim.disturbances",
        "DisturbanceValue",
    ),
    (
        "toolkit.control.controller",
        "BoundaryLayer",
        "toolkit.control.description",
        "BoundaryLayer",
    ),
    (
        "toolkit.control",
        "BoundaryLayer",
        "toolkit.control.description",
        "BoundaryLayer",
    ),
]


@pytest.mark.parametrize(("old_module", "old", "new_module", "new"), OLD_NAMES)
def test_an_old_public_name_is_the_new_one(old_module, old, new_module, new):
    """Each renamed public name is importable where it was, and is the new one."""
    was = getattr(importlib.import_module(old_module), old)
    assert was is getattr(importlib.import_module(new_module), new)


def test_a_sweep_point_is_what_a_sweep_plan_yields():
    """SweepSpec.runs() gives SweepPoint rows (RunSpec is that class)."""
    from toolkit.sweep import Axis, RunSpec, SweepPoint, SweepSpec

    spec = SweepSpec(("smc",), (Axis("smc.lam", (1.0, 2.0)),))
    points = spec.runs()
    assert len(points) == 2
    assert all(type(p) is SweepPoint for p in points)
    assert isinstance(points[0], RunSpec)


class TestControllerModules:
    def test_presentation_and_checks_live_beside_the_contract(self):
        """controller.py keeps the contract; the presentation classmethods
        come from description.Presentation, the checks from validation."""
        from toolkit.control import Controller, validation
        from toolkit.control.description import Presentation

        assert issubclass(Controller, Presentation)
        for name in (
            "description",
            "sliding_curve",
            "boundary_layer",
            "bound_fraction",
            "layer_condition",
            "sampled_layer_warning",
        ):
            assert name in Presentation.__dict__ and name not in Controller.__dict__
        for name in ("check_gains", "checked_inputs", "start_time", "before_start"):
            assert callable(getattr(validation, name))


def test_closed_loop_engine_is_the_old_name_of_loop(model, reference, q0):
    """closed_loop(engine="python") warns and runs the loop that loop= names."""
    from toolkit.sim.loop import Desired, LoopArrays, closed_loop

    ref = _short(reference)
    desired = Desired(ref.t, ref.q, ref.v, ref.a)

    def logs(**choice):
        return closed_loop(
            PinocchioPlant(model), SMC(model), desired, q0, ZERO, LoopArrays(), **choice
        )

    with pytest.warns(
        DeprecationWarning,
        match=r"closed_loop\(engine=\) is the old name of closed_loop\(loop=\)",
    ):
        old = logs(engine="python")
    new = logs(loop="python")
    assert old.loop == new.loop == "python"
    np.testing.assert_array_equal(old.tau, new.tau)
