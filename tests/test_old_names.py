"""The names renamed for one meaning each still work for one release.

Checked/unchecked pairs are spelled ``compute`` / ``compute_unchecked`` and
``step`` / ``step_unchecked``; ``advance`` is only a law's state update. A
law or a plant written against the old names (``evaluate`` on a controller,
``advance`` on a plant) still runs, with a DeprecationWarning, and gives the
numbers of the new names.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from toolkit.control import SMC
from toolkit.sim import PinocchioPlant, simulate
from toolkit.sim.plants import CheckedStep

ZERO = np.zeros(2)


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
