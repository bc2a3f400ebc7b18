import dataclasses

import numpy as np
import pytest

from tests.support import closed_form as cf
from tests.support.scopes import per_module
from toolkit.exceptions import UnreachableTarget
from toolkit.task.ik.grid import track_circle
from toolkit.task.ik.solve import solve_position_ik, solve_spd
from toolkit.task.paths.circle import Circle

EE = "end_effector"


class TestTrackCircle:
    def test_round_trip(self, model, reference, scenario):
        """FK of every q_d sample is on the circle to 1e-9 m."""
        p = np.array([model.frame_position(q, EE) for q in reference.q[::50]])
        np.testing.assert_allclose(
            p, scenario.path.position(reference.t[::50]), atol=1e-9
        )

    def test_elbow_branch(self, reference):
        """The solution keeps the elbow of q(0) = (π/3, -π/3): q2 < 0."""
        assert np.all(reference.q[:, 1] < 0)

    def test_matches_analytic_ik(self, reference, scenario):
        """Cross-check against the closed-form 2-link IK (elbow down)."""
        for k in range(0, len(reference.t), 500):
            p = scenario.path.position(reference.t[k])[[0, 2]]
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


@pytest.fixture(scope=per_module, params=["planar3", "ur5"])
def redundant(request, tmp_path_factory):
    """A redundant arm's 1 s circle reference: the planar 3-link arm (task
    rank 2, a plane) or the UR5 (task rank 3)."""
    from toolkit.robot.planar_arm import planar_arm_urdf_string
    from toolkit.robot.source import load_robot
    from toolkit.study import robot_scenario
    from toolkit.study.experiment import desired_trajectory
    from toolkit.task import Timing

    name = request.param
    if name == "planar3":
        name = str(tmp_path_factory.mktemp("arm") / "arm3.urdf")
        with open(name, "w") as f:
            f.write(
                planar_arm_urdf_string(lengths=(0.25, 0.2, 0.15), masses=(2, 1.5, 1))
            )
    scenario = dataclasses.replace(robot_scenario(name), timing=Timing(1.0))
    model = load_robot(scenario.robot)
    return model, scenario.path, desired_trajectory(model, scenario)


class TestRedundantArms:
    def test_frame_is_on_the_circle(self, redundant):
        """FK of every q_d sample of a redundant arm is on the circle to 1e-10 m."""
        model, circle, ref = redundant
        assert model.nv > 2
        p = np.array([model.frame_position(q, ref.frame) for q in ref.q])
        np.testing.assert_allclose(p, circle.position(ref.t), rtol=0, atol=1e-10)

    def test_velocity_maps_onto_the_circle_velocity(self, redundant):
        """J(q_d) q̇_d equals the circle's velocity ṗ_d to 1e-9 m/s."""
        model, circle, ref = redundant
        jac = np.array([model.frame_jacobian(q, ref.frame) for q in ref.q])
        jv = np.einsum("kij,kj->ki", jac, ref.v)
        np.testing.assert_allclose(jv, circle.velocity(ref.t), rtol=0, atol=1e-9)

    def test_derivatives_consistent(self, redundant):
        """q̇_d and q̈_d agree with central differences of q_d and q̇_d."""
        _, _, ref = redundant
        dt = ref.t[1] - ref.t[0]
        fd_v = (ref.q[2:] - ref.q[:-2]) / (2 * dt)
        fd_a = (ref.v[2:] - ref.v[:-2]) / (2 * dt)
        np.testing.assert_allclose(ref.v[1:-1], fd_v, rtol=0, atol=1e-7)
        np.testing.assert_allclose(ref.a[1:-1], fd_a, rtol=0, atol=1e-7)

    def test_grid_step_and_length_do_not_change_the_solution(self, redundant):
        """From the same start, a 10 ms grid gives the 1 ms grid's q_d and q̇_d
        at their common instants, and a one-sample grid its first sample."""
        model, circle, ref = redundant
        fine = track_circle(model, ref.frame, circle, np.arange(50) * 1e-3, ref.q[0])
        coarse = track_circle(model, ref.frame, circle, np.arange(5) * 1e-2, ref.q[0])
        one = track_circle(model, ref.frame, circle, [0.0], ref.q[0])
        np.testing.assert_allclose(coarse.q, fine.q[::10], rtol=0, atol=1e-7)
        np.testing.assert_allclose(coarse.v, fine.v[::10], rtol=0, atol=1e-6)
        np.testing.assert_allclose(one.q[0], fine.q[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(one.v[0], fine.v[0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("size", [1, 2, 3])
def test_small_solve_is_a_linear_solve(size, rng):
    """solve_spd(g, b, d) solves (g + d I) x = b for a symmetric positive definite g,
    with the damped matrix's determinant and trace."""
    m = rng.normal(size=(size, size))
    g = m @ m.T + 0.1 * np.eye(size)
    b = rng.normal(size=size)
    for damping_sq in (0.0, 0.3):
        damped = g + damping_sq * np.eye(size)
        x, det, trace = solve_spd(g, b, damping_sq)
        np.testing.assert_allclose(x, np.linalg.solve(damped, b), rtol=1e-10)
        np.testing.assert_allclose(det, np.linalg.det(damped), rtol=1e-10)
        np.testing.assert_allclose(trace, np.trace(damped), rtol=1e-12)
