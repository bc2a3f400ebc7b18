import numpy as np
import pytest

from toolkit.study.metrics import (
    chattering_index,
    joint_error,
    settling_time,
    tracking_metrics,
)


class TestMetrics:
    def test_hand_computed(self):
        """Every metric of a 5-sample run, computed by hand."""
        t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
        cart = np.array(
            [[3e-3, 4e-3], [0.0, 2e-3], [5e-4, 0.0], [0.0, 0.0], [0.0, 0.0]]
        )
        joint = np.array([[0.3], [0.1], [-0.1], [0.0], [0.0]])
        tau = np.array([[1.0], [-2.0], [2.0], [1.0], [1.0]])
        bound = np.full((5, 1), 0.2)
        m = tracking_metrics(t, cart, ["x", "y"], joint, tau, bound)
        assert m.rmse["x"] == pytest.approx(np.sqrt((9e-6 + 2.5e-7) / 5))
        assert m.rmse["q1"] == pytest.approx(np.sqrt(0.11 / 5))
        assert m.max_error == pytest.approx({"x": 3e-3, "y": 4e-3, "q1": 0.3})
        assert m.settling_time_s == 1.0  # norms 5e-3, 2e-3, 5e-4, 0, 0
        assert m.peak_torque == {"q1": 2.0}
        assert m.chattering_index["q1"] == pytest.approx((3 + 4 + 1 + 0) / 2.0)
        assert m.bound_violations == 1

    def test_settling_never(self):
        """A run that ends outside the tolerance never settled."""
        t = np.arange(4.0)
        assert settling_time(t, np.array([0.0, 0.0, 0.0, 2e-3])) is None

    def test_settling_from_start(self):
        """A run always inside the tolerance settled at t = 0."""
        assert settling_time(np.arange(3.0), np.zeros(3)) == 0.0

    def test_settling_needs_staying(self):
        """Leaving the tolerance again resets the settling time."""
        norms = np.array([2e-3, 5e-4, 3e-3, 1e-4, 1e-4])
        assert settling_time(np.arange(5.0), norms) == 3.0

    def test_chattering_of_constant_is_zero(self):
        """A constant torque has no total variation."""
        assert chattering_index(np.ones((10, 2)), 1.0).tolist() == [0.0, 0.0]


class TestBoundariesAndShifts:
    def test_late_clock_and_no_bound(self):
        """On a grid from t = 1 s the chattering index divides by T = t_end -
        t_0; without a bound there are no violations; an error exactly at
        the bound counts as one."""
        t = np.array([1.0, 1.5, 2.0])
        tau = np.array([[0.0], [1.0], [0.0]])
        joint = np.array([[0.2], [0.0], [0.0]])
        cart = np.zeros((3, 1))
        m = tracking_metrics(t, cart, ["x"], joint, tau)
        assert m.chattering_index["q1"] == pytest.approx(2.0 / 1.0)
        assert m.bound_violations == 0
        at_bound = tracking_metrics(t, cart, ["x"], joint, tau, np.full((3, 1), 0.2))
        assert at_bound.bound_violations == 1

    def test_settling_at_the_tolerance_is_not_settled(self):
        """An error norm equal to the tolerance is outside it."""
        t = np.array([0.0, 1.0, 2.0])
        assert settling_time(t, np.array([1e-3, 1e-3, 0.0])) == 2.0

    def test_joint_error_is_q_minus_q_d(self, model, rng):
        """On a vector-space model the joint error is q - q_d, shape (K, nv)."""
        q, q_d = rng.normal(size=(4, 2)), rng.normal(size=(4, 2))
        np.testing.assert_array_equal(joint_error(model, q, q_d), q - q_d)
