"""The path contract and the built-in paths: derivatives, timing, specs, errors."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.exceptions import InvalidParameter
from toolkit.task import (
    CartesianPath,
    Circle,
    JointPath,
    Lemniscate,
    Line,
    Waypoints,
    path_from_spec,
)
from toolkit.task.so3 import exp3, hat, log3, rotation_error, rpy_matrix

H = 1e-6  # [s] step of the central differences

POINTS = [
    [0.30, 0.00, 0.30],
    [0.40, 0.10, 0.30],
    [0.40, 0.10, 0.20],
    [0.32, 0.02, 0.25],
]
RPY = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.3, 0.2, -0.5], [3.0, 0.0, 0.1]]

PATHS = {
    "circle": Circle(),
    "gerono": Lemniscate(size=0.12, period=4.0),
    "bernoulli": Lemniscate(size=0.12, period=4.0, curve="bernoulli"),
    "line": Line(duration=2.0),
    "waypoints-limits": Waypoints(POINTS, speed=0.2, accel=0.6),
    "waypoints-times": Waypoints(POINTS, times=[0.0, 1.0, 2.5, 3.0]),
    "waypoints-rpy": Waypoints(POINTS, speed=0.2, accel=0.6, rpy=RPY),
    "waypoints-times-rpy": Waypoints(POINTS, times=[0.5, 1.0, 2.5, 3.0], rpy=RPY),
}


def _grid(path):
    """Times before, along and after the path, none within H of a knot.

    (Across a knot or an end, where the jerk jumps, a central difference of
    the velocity errs by |jerk| H / 4: an error of the difference, not of
    the path.)
    """
    end = path.duration if path.duration is not None else 10.0
    return np.linspace(-0.3, end + 0.3, 1201) + 1.37e-4


def _fd(func, t):
    return (func(t + H) - func(t - H)) / (2 * H)


@pytest.mark.parametrize("name", PATHS)
class TestContract:
    def test_is_a_path(self, name):
        """Every built-in path satisfies the CartesianPath protocol."""
        assert isinstance(PATHS[name], CartesianPath)

    def test_shapes(self, name):
        """Scalar t gives (3,), an array (N,) gives (N, 3), for all three."""
        path = PATHS[name]
        for method in (path.position, path.velocity, path.acceleration):
            assert method(0.7).shape == (3,)
            assert method(np.array([0.1, 0.7, 1.2])).shape == (3, 3)

    def test_velocity_matches_position(self, name):
        """Velocity equals the central difference of position (1e-7 m/s)."""
        path, t = PATHS[name], _grid(PATHS[name])
        np.testing.assert_allclose(path.velocity(t), _fd(path.position, t), atol=1e-7)

    def test_acceleration_matches_velocity(self, name):
        """Acceleration equals the central difference of velocity (1e-6 m/s^2)."""
        path, t = PATHS[name], _grid(PATHS[name])
        np.testing.assert_allclose(
            path.acceleration(t), _fd(path.velocity, t), atol=1e-6
        )

    def test_spec_round_trip(self, name):
        """spec() is JSON and path_from_spec rebuilds an equal path."""
        path = PATHS[name]
        spec = json.loads(json.dumps(path.spec()))
        assert spec["kind"] == path.kind
        rebuilt = path_from_spec(spec)
        assert rebuilt == path
        t = _grid(path)
        np.testing.assert_array_equal(rebuilt.position(t), path.position(t))


@pytest.mark.parametrize("name", ["waypoints-rpy", "waypoints-times-rpy"])
class TestOrientation:
    def test_angular_velocity(self, name):
        """ω is the world rotation vector of R(t+h) R(t-h)ᵀ over 2h (1e-7 rad/s)."""
        path, t = PATHS[name], _grid(PATHS[name])
        after, before = path.orientation(t + H), path.orientation(t - H)
        fd = np.array([log3(a @ b.T) for a, b in zip(after, before)]) / (2 * H)
        np.testing.assert_allclose(path.angular_velocity(t), fd, atol=1e-7)

    def test_angular_acceleration(self, name):
        """α equals the central difference of ω (1e-6 rad/s^2)."""
        path, t = PATHS[name], _grid(PATHS[name])
        np.testing.assert_allclose(
            path.angular_acceleration(t), _fd(path.angular_velocity, t), atol=1e-6
        )

    def test_orientation_at_waypoints(self, name):
        """The path has each waypoint's roll-pitch-yaw orientation there."""
        path = PATHS[name]
        for k, point in enumerate(POINTS):
            t = _time_at_point(path, point)
            np.testing.assert_allclose(
                path.orientation(t), rpy_matrix(*RPY[k]), atol=1e-9
            )

    def test_rotations_are_orthonormal(self, name):
        """Every R(t) is a rotation: RᵀR = I, det R = 1."""
        rotations = PATHS[name].orientation(_grid(PATHS[name]))
        eye = np.einsum("kji,kjl->kil", rotations, rotations)
        np.testing.assert_allclose(
            eye, np.broadcast_to(np.eye(3), eye.shape), atol=1e-12
        )
        np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-12)


def _time_at_point(path, point):
    """Time at which a waypoint path passes through ``point`` (to 1e-9 m)."""
    if path.times is not None:
        return float(path.times[[p == point for p in POINTS].index(True)])
    t = np.linspace(0.0, path.duration, 200001)
    k = int(np.argmin(np.linalg.norm(path.position(t) - point, axis=1)))
    lo, hi = t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)]
    for _ in range(60):  # golden-free bisection on the distance's derivative
        mid = 0.5 * (lo + hi)
        d = path.position(mid) - point
        if d @ path.velocity(mid) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


class TestPositionOnly:
    @pytest.mark.parametrize("name", ["circle", "gerono", "line", "waypoints-limits"])
    def test_no_orientation(self, name):
        """A position-only path returns None for its orientation and rates."""
        path = PATHS[name]
        assert path.orientation(0.5) is None
        assert path.angular_velocity(0.5) is None
        assert path.angular_acceleration(0.5) is None

    def test_periodic_paths_have_no_duration(self):
        """The circle and the lemniscate are periodic: duration None."""
        assert Circle().duration is None and Lemniscate().duration is None


class TestLemniscate:
    @pytest.mark.parametrize("curve", ["gerono", "bernoulli"])
    def test_figure_eight(self, curve):
        """Starts at the center, back there at T/2 and T, reaches ±size along u."""
        path = Lemniscate(center=(0.3, 0.1, 0.2), size=0.1, period=8.0, curve=curve)
        for t in (0.0, 4.0, 8.0):
            np.testing.assert_allclose(path.position(t), [0.3, 0.1, 0.2], atol=1e-15)
        np.testing.assert_allclose(path.position(2.0), [0.4, 0.1, 0.2], atol=1e-15)
        np.testing.assert_allclose(path.position(6.0), [0.2, 0.1, 0.2], atol=1e-15)

    def test_in_its_plane(self):
        """The figure eight stays in the plane of u and w through the center."""
        u = np.array([0.0, 1.0, 0.0])
        w = np.array([0.0, 0.0, 1.0])
        path = Lemniscate(center=(0.4, 0.0, 0.3), axis_u=u, axis_w=w)
        p = path.position(np.linspace(0, 10, 101))
        np.testing.assert_allclose(p[:, 0], 0.4, atol=1e-15)

    def test_gerono_formula(self):
        """Gerono: (a sin θ, a sin θ cos θ) in (u, w) at θ = 2π t / T."""
        path = Lemniscate(center=(0, 0, 0), size=0.2, period=5.0)
        theta = 2 * math.pi * 1.3 / 5.0
        expected = [0.2 * math.sin(theta), 0.0, 0.2 * math.sin(theta) * math.cos(theta)]
        np.testing.assert_allclose(path.position(1.3), expected, atol=1e-15)


class TestLine:
    def test_boundary_conditions(self):
        """At rest at both ends: p(0) = start, p(T) = goal, ṗ = p̈ = 0 there."""
        line = Line(start=(0.1, 0.2, 0.3), goal=(0.4, 0.0, 0.1), duration=3.0)
        np.testing.assert_array_equal(line.position(0.0), [0.1, 0.2, 0.3])
        np.testing.assert_allclose(line.position(3.0), [0.4, 0.0, 0.1], atol=1e-15)
        for t in (0.0, 3.0):
            np.testing.assert_array_equal(line.velocity(t), 0.0)
            np.testing.assert_array_equal(line.acceleration(t), 0.0)

    def test_held_outside(self):
        """Held at the start before 0 and at the goal after the duration."""
        line = Line(start=(0.1, 0.2, 0.3), goal=(0.4, 0.0, 0.1), duration=3.0)
        np.testing.assert_array_equal(line.position(-1.0), [0.1, 0.2, 0.3])
        np.testing.assert_allclose(line.position(5.0), [0.4, 0.0, 0.1], atol=1e-15)
        np.testing.assert_array_equal(line.velocity(5.0), 0.0)
        np.testing.assert_array_equal(line.acceleration(-1.0), 0.0)

    def test_minimum_jerk_profile(self):
        """Peak speed 1.875 d / T at T/2; the midpoint is halfway; jerk at 0 is 60 "
        "d/T³."""
        line = Line(start=(0, 0, 0), goal=(0.3, 0.0, 0.4), duration=2.0)
        np.testing.assert_allclose(line.position(1.0), [0.15, 0.0, 0.2], atol=1e-15)
        assert np.linalg.norm(line.velocity(1.0)) == pytest.approx(1.875 * 0.5 / 2.0)
        jerk = (line.acceleration(1e-6) - line.acceleration(0.0)) / 1e-6
        assert np.linalg.norm(jerk) == pytest.approx(60 * 0.5 / 8.0, rel=1e-4)


class TestWaypointTiming:
    @pytest.mark.parametrize(
        ("speed", "accel"), [(0.2, 0.6), (0.05, 2.0), (1.0, 0.1), (0.3, 0.3)]
    )
    def test_within_limits(self, speed, accel):
        """The sampled path's largest speed and acceleration are within the limits."""
        path = Waypoints(POINTS, speed=speed, accel=accel)
        t = np.linspace(0.0, path.duration, 20001)
        assert np.linalg.norm(path.velocity(t), axis=1).max() <= speed
        assert np.linalg.norm(path.acceleration(t), axis=1).max() <= accel

    @settings(max_examples=40, deadline=None, database=None)
    @given(
        points=st.lists(
            st.tuples(*[st.floats(-0.3, 0.3)] * 3), min_size=2, max_size=6
        ).filter(lambda p: np.min(np.linalg.norm(np.diff(p, axis=0), axis=1)) > 1e-3),
        speed=st.floats(0.01, 2.0),
        accel=st.floats(0.01, 5.0),
    )
    def test_within_limits_any_points(self, points, speed, accel):
        """For any points and limits, the sampled speed and acceleration obey them."""
        path = Waypoints(points, speed=speed, accel=accel)
        t = np.linspace(0.0, path.duration, 4001)
        assert np.linalg.norm(path.velocity(t), axis=1).max() <= speed
        assert np.linalg.norm(path.acceleration(t), axis=1).max() <= accel
        np.testing.assert_allclose(path.position(path.duration), points[-1], atol=1e-12)

    def test_straight_path_reaches_its_speed(self):
        """On a long straight path the cruise is within 2 % of the speed limit."""
        path = Waypoints([[0, 0, 0], [1.0, 0, 0]], speed=0.2, accel=1.0)
        top = np.linalg.norm(path.velocity(np.linspace(0, path.duration, 5001)), axis=1)
        assert 0.98 * 0.2 <= top.max() <= 0.2

    def test_short_path_fits_its_ramps(self):
        """A path too short to cruise still rests at both ends within the limits."""
        path = Waypoints([[0, 0, 0], [0.01, 0, 0]], speed=1.0, accel=0.5)
        t = np.linspace(0.0, path.duration, 5001)
        assert np.linalg.norm(path.velocity(t), axis=1).max() <= 1.0
        assert np.linalg.norm(path.acceleration(t), axis=1).max() <= 0.5
        np.testing.assert_allclose(
            path.position(path.duration), [0.01, 0, 0], atol=1e-15
        )

    @pytest.mark.parametrize("name", ["waypoints-limits", "waypoints-times"])
    def test_rest_and_hold(self, name):
        """Starts at the first point, ends at the last, at rest; held after."""
        path = PATHS[name]
        end = path.duration
        np.testing.assert_allclose(path.position(0.0), POINTS[0], atol=1e-15)
        np.testing.assert_allclose(path.position(end + 1.0), POINTS[-1], atol=1e-15)
        for t in (0.0, end, end + 1.0):
            np.testing.assert_allclose(path.velocity(t), 0.0, atol=1e-15)
            np.testing.assert_allclose(path.acceleration(t), 0.0, atol=1e-12)

    def test_passes_through_points(self):
        """The limit-timed path passes through every waypoint (to 1e-9 m)."""
        path = PATHS["waypoints-limits"]
        for point in POINTS:
            t = _time_at_point(path, point)
            np.testing.assert_allclose(path.position(t), point, atol=1e-9)

    def test_given_times(self):
        """With times, the path is at waypoint k at times[k]."""
        path = PATHS["waypoints-times"]
        np.testing.assert_allclose(path.position(path.times), POINTS, atol=1e-14)
        assert path.duration == 3.0


class TestJointPath:
    T = [0.0, 1.0, 2.0, 3.5]
    Q = [[0.0, 0.0], [0.5, 0.1], [0.2, 0.4], [0.0, -0.2]]

    def test_through_samples_at_rest(self):
        """q passes through the samples; q̇ = q̈ = 0 at the ends and after."""
        path = JointPath(self.T, self.Q, ("a", "b"))
        np.testing.assert_allclose(path.position(np.array(self.T)), self.Q, atol=1e-14)
        for t in (0.0, 3.5, 5.0, -1.0):
            np.testing.assert_allclose(path.velocity(t), 0.0, atol=1e-13)
            np.testing.assert_allclose(path.acceleration(t), 0.0, atol=1e-12)

    def test_derivatives_consistent(self):
        """q̇ and q̈ equal the central differences of q and q̇."""
        path = JointPath(self.T, self.Q, ("a", "b"))
        t = np.linspace(-0.5, 4.0, 1001)
        np.testing.assert_allclose(path.velocity(t), _fd(path.position, t), atol=1e-7)
        np.testing.assert_allclose(
            path.acceleration(t), _fd(path.velocity, t), atol=1e-6
        )

    def test_sample(self):
        """sample() gives a JointTrajectory of the spline on the grid."""
        path = JointPath(self.T, self.Q, ("a", "b"))
        times = np.linspace(0.0, 3.5, 8)
        ref = path.sample(times)
        np.testing.assert_array_equal(ref.q, path.position(times))
        np.testing.assert_array_equal(ref.a, path.acceleration(times))

    def test_limit_violation_between_samples(self):
        """The spline's overshoot between samples 1 and 2 of joint a is found."""
        path = JointPath(self.T, self.Q, ("a", "b"))
        k, j, value = path.limit_violation([-1.0, -1.0], [0.5, 1.0])
        assert (k, j) == (1, 0) and value > 0.5
        assert path.limit_violation([-1.0, -1.0], [1.0, 1.0]) is None

    def test_spec(self):
        """The spec records the samples and the names."""
        spec = JointPath(self.T, self.Q, ("a", "b")).spec()
        assert spec == {
            "kind": "joints",
            "t": self.T,
            "q": self.Q,
            "joint_names": ["a", "b"],
        }


class TestBoundaries:
    def test_joint_names_as_one_string_refused(self):
        """JointPath(joint_names='ab') is refused, not read as names 'a', 'b'."""
        with pytest.raises(InvalidParameter, match="sequence of joint names"):
            JointPath([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]], "ab")

    def test_joint_path_sample_count_bounded(self):
        """100,001 samples are refused before the spline is built."""
        t = np.arange(100_001) * 1e-3
        with pytest.raises(InvalidParameter, match="100001 samples, at most 100000"):
            JointPath(t, np.zeros((len(t), 1)), ["a"])

    def test_waypoints_with_times_refuse_limits(self):
        """Times and a speed or accel limit together are refused (one applies)."""
        points = [[0.3, 0.0, 0.3], [0.4, 0.0, 0.3]]
        Waypoints(points, times=[0.0, 1.0])  # the defaults are not limits given
        with pytest.raises(InvalidParameter, match=r"no speed or accel.*speed = 0.2"):
            Waypoints(points, times=[0.0, 1.0], speed=0.2)

    def test_waypoints_far_or_too_many_refused(self):
        """A point 1e308 m away, or 10,001 points, are refused before the spline."""
        with pytest.raises(InvalidParameter, match=r"points\[1\].*more than 1000 m"):
            Waypoints([[0.3, 0.0, 0.3], [1e308, 0.0, 0.3]])
        many = np.column_stack([np.arange(10_001) * 1e-3, np.zeros((10_001, 2))])
        with pytest.raises(InvalidParameter, match="10001 points, at most 10000"):
            Waypoints(many)


class TestSO3:
    @pytest.mark.parametrize(
        "w",
        [
            [0.0, 0.0, 0.0],
            [1e-9, 0, 0],
            [0.3, -0.2, 0.5],
            [0, 0, math.pi - 1e-5],
            [1.0, 1.0, 1.0],
        ],
    )
    def test_log_inverts_exp(self, w):
        """log3(exp3(w)) = w for |w| < π, near 0 and near π too."""
        np.testing.assert_allclose(log3(exp3(w)), w, atol=1e-9)

    def test_half_turn(self):
        """A half turn about z gives a rotation vector of norm π along ±z."""
        w = log3(np.diag([-1.0, -1.0, 1.0]))
        np.testing.assert_allclose(np.abs(w), [0, 0, math.pi], atol=1e-12)

    @staticmethod
    def _axes_and_angles():
        """Random unit axes, each with angles from 0 to within 1e-6 of π."""
        rng = np.random.default_rng(27)
        axes = rng.normal(size=(12, 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        axes = np.vstack([axes, [1.0, 2.0, 0.5] / np.linalg.norm([1.0, 2.0, 0.5])])
        angles = [0.0, 1e-9, 1e-4, 0.7, 2.0, math.pi - 1e-3, math.pi - 1e-4]
        angles += [math.pi - 1e-6, math.pi - 3e-7, math.pi - 1e-8]
        return [(axis, angle) for axis in axes for angle in angles]

    def test_log_and_exp_match_pinocchio_on_random_axes(self):
        """exp3 and log3 agree with Pinocchio's on random axes, up to π - 1e-8."""
        for axis, angle in self._axes_and_angles():
            w = axis * angle
            rotation = pin.exp3(w)
            np.testing.assert_allclose(exp3(w), rotation, atol=1e-14)
            np.testing.assert_allclose(log3(rotation), pin.log3(rotation), atol=1e-9)
            np.testing.assert_allclose(log3(rotation), w, atol=1e-6)

    def test_rotation_error_matches_pinocchio(self):
        """rotation_error(R_d, R) = log3(R_d Rᵀ) of Pinocchio, near π too."""
        rng = np.random.default_rng(5)
        for axis, angle in self._axes_and_angles():
            actual = pin.exp3(rng.normal(size=3))
            desired = pin.exp3(axis * angle) @ actual
            np.testing.assert_allclose(
                rotation_error(desired, actual),
                pin.log3(desired @ actual.T),
                atol=1e-9,
            )

    def test_hat_and_rpy_match_pinocchio(self):
        """hat is pin.skew and rpy_matrix is pin.rpy.rpyToMatrix (random angles)."""
        rng = np.random.default_rng(6)
        for w in rng.normal(size=(20, 3)) * 2.0:
            np.testing.assert_allclose(hat(w), pin.skew(w), atol=0.0)
            np.testing.assert_allclose(
                rpy_matrix(*w), pin.rpy.rpyToMatrix(*w), atol=1e-14
            )

    def test_rpy_convention(self):
        """rpy_matrix(r, p, y) = Rz(y) Ry(p) Rx(r)."""
        r, p, y = 0.3, -0.4, 1.1
        expected = exp3([0, 0, y]) @ exp3([0, p, 0]) @ exp3([r, 0, 0])
        np.testing.assert_allclose(rpy_matrix(r, p, y), expected, atol=1e-14)


class TestRefusals:
    @pytest.mark.parametrize(
        ("build", "message"),
        [
            (
                lambda: Lemniscate(size=-0.1),
                "Lemniscate.size must be positive, got -0.1",
            ),
            (
                lambda: Lemniscate(period=float("inf")),
                "Lemniscate.period must be finite, got inf",
            ),
            (
                lambda: Lemniscate(curve="lissajous"),
                "Lemniscate.curve must be one of gerono, bernoulli, got 'lissajous'",
            ),
            (
                lambda: Lemniscate(axis_u=(1, 1, 0)),
                "Lemniscate.axis_u must be a unit vector, got [1.0, 1.0, 0.0] (norm "
                "1.41421)",
            ),
            (
                lambda: Lemniscate(axis_w=(1, 0, 0)),
                "Lemniscate.axis_u and axis_w must be orthogonal, got u·w = 1",
            ),
            (lambda: Line(duration=0.0), "Line.duration must be positive, got 0.0"),
            (lambda: Line(goal=(1, 2)), "Line.goal must have shape (3), got (2,)"),
            (
                lambda: Line(start=(0, float("nan"), 0)),
                "Line.start must be finite, got [0.0, nan, 0.0]",
            ),
            (
                lambda: Waypoints([[0, 0, 0]]),
                "Waypoints.points needs at least 2 points, got 1",
            ),
            (
                lambda: Waypoints([[0, 0, 0], [1, 0, 0]], times=[0.0, 0.0]),
                "Waypoints.times must increase strictly, got times[1] = 0.0 after "
                "times[0] = 0.0",
            ),
            (
                lambda: Waypoints([[0, 0, 0], [0, 0, 0], [1, 0, 0]]),
                "Waypoints.points[0] and points[1] are the same point; remove one, or "
                "give times to pause there",
            ),
            (
                lambda: Waypoints([[0, 0, 0], [1, 0, 0]], speed=-1.0),
                "Waypoints.speed must be positive, got -1.0",
            ),
            (
                lambda: Waypoints([[0, 0, 0], [1, 0, 0]], rpy=[[0, 0, 0]]),
                "Waypoints.rpy must have shape (2, 3), got (1, 3)",
            ),
            (
                lambda: JointPath([0.0, 1.0, 0.5], [[0], [1], [2]], ("a",)),
                "JointPath.t must increase strictly, got t[2] = 0.5 after t[1] = 1.0",
            ),
            (
                lambda: JointPath([0.0, 1.0], [[0, 1], [1, 2]], ("a", "a")),
                "JointPath.joint_names must be 2 distinct names, got ['a', 'a']",
            ),
            (
                lambda: path_from_spec({"kind": "spiral"}),
                "unknown path kind 'spiral'; known kinds: circle, lemniscate, line, "
                "waypoints",
            ),
            (
                lambda: path_from_spec({"kind": "line", "speed": 1.0}),
                "Line has no parameter speed; its parameters: duration, goal, start",
            ),
        ],
    )
    def test_message(self, build, message):
        """A bad parameter is refused with a message naming field, rule and value."""
        with pytest.raises(InvalidParameter) as info:
            build()
        assert str(info.value) == message
