"""Test doubles and small inputs: held references, a constant torque, states."""

import math

import numpy as np

from toolkit.control.controller import Controller, ControlOutput
from toolkit.control.gains import Gains
from toolkit.task.reference import JointTrajectory


def random_states(rng, count=20):
    for _ in range(count):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-3.0, 3.0, 2)
        a = rng.uniform(-5.0, 5.0, 2)
        yield q, v, a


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
