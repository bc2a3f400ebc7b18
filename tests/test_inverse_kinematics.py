import numpy as np
import pytest

from toolkit.exceptions import UnreachableTarget
from toolkit.task.circle import Circle
from toolkit.task.inverse_kinematics import solve_position_ik, track_circle

import closed_form as cf

EE = "end_effector"


class TestTrackCircle:
    def test_round_trip(self, model, reference, scenario):
        """FK of every q_d sample is on the circle to 1e-9 m."""
        p = np.array([model.frame_position(q, EE) for q in reference.q[::50]])
        np.testing.assert_allclose(
            p, scenario.circle.position(reference.t[::50]), atol=1e-9
        )

    def test_elbow_branch(self, reference):
        """The solution keeps the elbow of q(0) = (π/3, -π/3): q2 < 0."""
        assert np.all(reference.q[:, 1] < 0)

    def test_matches_analytic_ik(self, reference, scenario):
        """Cross-check against the closed-form 2-link IK (elbow down)."""
        for k in range(0, len(reference.t), 500):
            p = scenario.circle.position(reference.t[k])[[0, 2]]
            np.testing.assert_allclose(reference.q[k], cf.analytic_ik(p), atol=1e-9)

    def test_initial_desired_configuration(self, reference):
        """q_d(0) solves (0.4, 0.3): about (1.2292, -1.1714) rad."""
        np.testing.assert_allclose(reference.q[0], [1.22918665, -1.17137109], atol=1e-8)

    def test_derivatives_consistent(self, reference):
        """q̇_d and q̈_d agree with finite differences of q_d and q̇_d."""
        dt = reference.t[1] - reference.t[0]
        fd_v = (reference.q[2:] - reference.q[:-2]) / (2 * dt)
        fd_a = (reference.v[2:] - reference.v[:-2]) / (2 * dt)
        np.testing.assert_allclose(reference.v[1:-1], fd_v, atol=1e-6)
        np.testing.assert_allclose(reference.a[1:-1], fd_a, atol=1e-6)

    def test_out_of_reach(self, model):
        """A circle beyond the 0.6 m reach names the time and the point."""
        circle = Circle(center=(0.45, 0.0, 0.0), radius=0.2)
        with pytest.raises(UnreachableTarget) as info:
            track_circle(model, EE, circle, np.arange(0, 1.0, 0.01), [0.1, -0.5])
        assert str(info.value).startswith(
            "reference at t = 0.000 s: target (0.6500, 0.0000, 0.0000) m is out of "
            "reach of frame 'end_effector'"
        )

    def test_singular_point(self, model):
        """A circle through the workspace boundary stops at the singularity."""
        circle = Circle(center=(0.3, 0.0, 0.0), radius=0.3)
        with pytest.raises(UnreachableTarget) as info:
            track_circle(model, EE, circle, np.arange(0, 1.0, 0.01), [0.1, -0.5])
        message = str(info.value)
        assert message.startswith("reference at t = 0.000 s:")
        assert "(0.6000, 0.0000, 0.0000)" in message

    def test_single_point(self, model):
        """solve_position_ik reaches a point inside the workspace."""
        q = solve_position_ik(model, EE, [0.2, 0.0, 0.35], [0.5, -0.5])
        np.testing.assert_allclose(
            model.frame_position(q, EE), [0.2, 0, 0.35], atol=1e-10
        )
