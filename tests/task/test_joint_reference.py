import dataclasses
import math

import numpy as np
import pytest

from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.robot.source import load_robot
from toolkit.study.experiment import desired_trajectory
from toolkit.study.scenario import robot_scenario
from toolkit.task.ik.grid import track_circle
from toolkit.task.ik.stream import StreamingReference
from toolkit.task.online import OnlineCircleIK
from toolkit.task.reference import JointTrajectory
from toolkit.task.timing import Timing

OMEGA = 20.0  # [rad/s] of the analytic test trajectory
H = 0.05  # [s] its sample step: the h^6 bound (2.2e-5 rad) is far above rounding


def sine_trajectory(step=H, duration=1.0):
    t = np.arange(round(duration / step) + 1) * step
    phase = np.array([0.0, 0.7])
    q = np.sin(OMEGA * t[:, None] + phase)
    v = OMEGA * np.cos(OMEGA * t[:, None] + phase)
    a = -(OMEGA**2) * q
    return JointTrajectory(t, q, v, a), phase


class TestLookup:
    def test_exact_at_the_samples(self, reference):
        """At a sample time the lookup returns the stored sample, bit for bit."""
        for k in (0, 1, 1234, len(reference.t) - 1):
            q, v, a = reference.at(reference.t[k])
            assert np.array_equal(q, reference.q[k])
            assert np.array_equal(v, reference.v[k])
            assert np.array_equal(a, reference.a[k])

    def test_error_within_the_hermite_bound(self):
        """Between samples |q - q_true| <= h^6/46080 max|q^(6)|, a tight bound."""
        traj, phase = sine_trajectory()
        bound = H**6 / 46080 * OMEGA**6
        times = np.random.default_rng(1).uniform(0, 1, 500)
        worst = 0.0
        for t in times:
            q, _, _ = traj.at(t)
            worst = max(worst, np.abs(q - np.sin(OMEGA * t + phase)).max())
        assert worst <= bound
        assert worst > 0.5 * bound  # the stated bound is not loose

    def test_velocity_and_acceleration_are_the_derivatives(self):
        """Inside an interval q̇ and q̈ are the derivatives of the returned q."""
        traj, _ = sine_trajectory()
        eps = 1e-6
        for t in (0.012, 0.333, 0.871):
            qp, vp, _ = traj.at(t + eps)
            qm, vm, _ = traj.at(t - eps)
            _, v, a = traj.at(t)
            np.testing.assert_allclose(v, (qp - qm) / (2 * eps), rtol=1e-8, atol=1e-8)
            np.testing.assert_allclose(a, (vp - vm) / (2 * eps), rtol=1e-7, atol=1e-6)

    def test_continuous_across_a_sample(self):
        """q, q̇ and q̈ from both sides of a sample tend to the sample."""
        traj, _ = sine_trajectory()
        k, eps = 7, 1e-9
        for side in (-eps, eps):
            q, v, a = traj.at(traj.t[k] + side)
            np.testing.assert_allclose(q, traj.q[k], atol=1e-7)
            np.testing.assert_allclose(v, traj.v[k], atol=1e-5)
            np.testing.assert_allclose(a, traj.a[k], atol=1e-4)

    def test_midpoints_of_the_paper_reference(self, model, scenario, reference):
        """Halfway between 1 ms samples the lookup is the IK solution to 1e-12."""
        times = reference.t[:2001]
        half = track_circle(
            model,
            scenario.robot.frame,
            scenario.path,
            times[:-1] + 0.5e-3,
            reference.q[0],
        )
        errors = np.array(
            [
                [np.abs(x - y).max() for x, y in zip(reference.at(t), sample)]
                for t, *sample in zip(half.t, half.q, half.v, half.a)
            ]
        )
        assert errors[:, 0].max() < 1e-12  # q [rad]
        assert errors[:, 1].max() < 1e-10  # q̇ [rad/s]
        assert errors[:, 2].max() < 1e-7  # q̈ [rad/s^2]

    def test_position_linear_between_samples(self, reference, scenario):
        """The frame position is exact at samples and within r ω² h²/8 between."""
        circle = scenario.path
        assert np.array_equal(reference.position_at(0.5), reference.position[500])
        bound = circle.radius * circle.omega**2 * 1e-6 / 8
        for t in (0.0005, 3.2105, 9.9995):
            error = np.linalg.norm(reference.position_at(t) - circle.position(t))
            assert error <= bound * (1 + 1e-6)

    @pytest.mark.parametrize("t", [-1e-9, 10.001, math.nan])
    def test_outside_the_reference_is_refused(self, reference, t):
        """A time outside [t_0, t_N-1] names the time and the span."""
        with pytest.raises(InvalidParameter, match="outside the reference"):
            reference.at(t)

    def test_continuous_joints_only_at_samples(self):
        """With nq != nv a lookup between samples is refused, at samples served."""
        t = np.array([0.0, 1.0])
        traj = JointTrajectory(t, np.ones((2, 2)), np.zeros((2, 1)), np.zeros((2, 1)))
        assert np.array_equal(traj.at(1.0)[0], [1.0, 1.0])
        with pytest.raises(DimensionMismatch, match="nq = 2 != nv = 1"):
            traj.at(0.5)


class TestOnline:
    def test_deprecated_wrapper_of_the_stream(self, model, scenario):
        """OnlineCircleIK warns and gives StreamingReference's (q, q̇, q̈)."""
        frame, circle, q0 = (
            scenario.robot.frame,
            scenario.reference_path,
            scenario.start.q0,
        )
        with pytest.warns(DeprecationWarning, match="StreamingReference"):
            online = OnlineCircleIK(model, frame, circle, q0)
        stream = StreamingReference(model, frame, circle, q0)
        assert not online.redundant and online.rank == 2
        for t in np.arange(0.0, 0.5, 1e-3):
            for got, want in zip(online.sample(t), stream.at(t)):
                np.testing.assert_array_equal(got, want)

    def test_nan_q_init_refused(self, model, scenario):
        """A NaN q_init is refused in one line (InvalidParameter), not LinAlgError."""
        frame, circle = scenario.robot.frame, scenario.path
        with pytest.warns(DeprecationWarning):
            with pytest.raises(InvalidParameter, match="q_init must be finite"):
                OnlineCircleIK(model, frame, circle, [float("nan"), 0.0])

    def test_planar_arm_matches_track_circle(self, model, scenario, reference):
        """One instant at a time, the planar arm gets track_circle's samples."""
        with pytest.warns(DeprecationWarning):
            online = OnlineCircleIK(
                model, scenario.robot.frame, scenario.reference_path, scenario.start.q0
            )
        for k, t in enumerate(reference.t):
            q, v, a = online.sample(t)
            np.testing.assert_allclose(q, reference.q[k], rtol=0, atol=1e-12)
            np.testing.assert_allclose(v, reference.v[k], rtol=0, atol=1e-9)
            np.testing.assert_allclose(a, reference.a[k], rtol=0, atol=1e-7)

    def test_redundant_arm_follows_the_clik_integration(self):
        """UR5: the streamed CLIK agrees with track_circle's; times go forward."""
        scenario = robot_scenario("ur5")
        scenario = dataclasses.replace(scenario, timing=Timing(0.2, 1e-3))
        model = load_robot(scenario.robot)
        reference = desired_trajectory(model, scenario)
        with pytest.warns(DeprecationWarning):
            online = OnlineCircleIK(
                model,
                scenario.robot.frame,
                scenario.reference_path,
                scenario.start.posture,
            )
        assert online.redundant
        for k, t in enumerate(reference.t):
            q, v, a = online.sample(t)
            np.testing.assert_allclose(q, reference.q[k], rtol=0, atol=1e-8)
            np.testing.assert_allclose(v, reference.v[k], rtol=0, atol=1e-8)
            np.testing.assert_allclose(a, reference.a[k], rtol=0, atol=2e-6)
        with pytest.raises(InvalidParameter, match="ask for times in order"):
            online.sample(0.1)
