"""IK of any path: every built-in path on four arms, orientation held, refusals."""

from pathlib import Path

import numpy as np
import pytest

from tests.support.scopes import per_module
from toolkit.exceptions import InvalidParameter, UnreachableTarget
from toolkit.robot.make_urdf import main as make_urdf
from toolkit.robot.model import PinocchioModel
from toolkit.robot.presets import PRESETS
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.task import (
    Circle,
    Lemniscate,
    Line,
    PathIKSettings,
    Waypoints,
    check_reach,
    place_lemniscate,
    place_line,
    read_waypoints,
    track_circle,
    track_path,
)
from toolkit.task.paths.placement import horizontal_axes
from toolkit.task.so3 import log3, rpy_matrix

DATA = Path(__file__).resolve().parents[2] / "examples" / "data"
DT = 0.005  # [s] sample step of the references


@pytest.fixture(scope=per_module)
def arms(tmp_path_factory):
    """(model, frame, start posture) of the 2- and 3-link planar arms, UR5, Panda."""
    urdf = tmp_path_factory.mktemp("arm") / "arm3.urdf"
    args = [str(urdf), "--lengths", "0.25", "0.2", "0.15", "--masses", "2", "1.5", "1"]
    assert make_urdf(args) == 0
    planar = resolve_robot("planar_2dof")
    out = {
        "planar2": (load_robot(planar), planar.frame, np.array([1.2292, -1.1714])),
        "planar3": (
            PinocchioModel.from_urdf(urdf),
            "end_effector",
            np.array([0.6, -0.9, -0.7]),
        ),
    }
    for name in ("ur5", "panda"):
        source = resolve_robot(name)
        out[name] = (load_robot(source), source.frame, np.array(PRESETS[name].posture))
    return out


def _paths(model, frame, q0, planar):
    """Every built-in path, small, starting at the frame, in the arm's plane."""
    c = model.frame_position(q0, frame)
    if planar:
        u, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    else:
        axes = horizontal_axes(c - model.base_position(q0))
        u, w = np.array(axes[0]), np.array(axes[1])
    corners = [c, c + 0.04 * u, c + 0.04 * u - 0.04 * w, c]
    return {
        "circle": Circle(c - 0.04 * u, 0.04, 1.0, u, w),
        "gerono": Lemniscate(c, u, w, 0.05, 1.0),
        "bernoulli": Lemniscate(c, u, w, 0.05, 1.0, "bernoulli"),
        "line": Line(c, c + 0.06 * u - 0.04 * w, 1.0),
        "waypoints": Waypoints(corners, speed=0.3, accel=1.5),
        "timed-waypoints": Waypoints(corners, times=[0.0, 0.3, 0.7, 1.0]),
    }


def _times(path):
    end = 1.0 if path.duration is None else path.duration
    return np.arange(0.0, end + DT / 2, DT)


def _assert_consistent(ref, rel=5e-3, knots=()):
    """q̇ and q̈ agree with central differences of q and q̇ (O(DT²) apart).

    Samples at ``knots`` are left out of the q̈ check: the jerk jumps there,
    and the difference across a jump errs by |Δ jerk| DT / 4.
    """
    fd_v = (ref.q[2:] - ref.q[:-2]) / (2 * DT)
    fd_a = (ref.v[2:] - ref.v[:-2]) / (2 * DT)
    assert np.abs(fd_v - ref.v[1:-1]).max() <= rel * np.abs(ref.v).max()
    keep = np.ones(len(fd_a), dtype=bool)
    for knot in knots:
        keep &= np.abs(ref.t[1:-1] - knot) > DT / 2
    assert np.abs(fd_a - ref.a[1:-1])[keep].max() <= rel * np.abs(ref.a).max()


def _rotation_errors(model, frame, ref, desired):
    """|log(R(q_k)ᵀ R_d,k)| [rad] at every sample, shape (N,)."""
    return np.array(
        [
            np.linalg.norm(log3(model.frame_placement(q, frame)[0].T @ r))
            for q, r in zip(ref.q, desired)
        ]
    )


ARMS = ["planar2", "planar3", "ur5", "panda"]
PATH_NAMES = ["circle", "gerono", "bernoulli", "line", "waypoints", "timed-waypoints"]


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("path_name", PATH_NAMES)
def test_reaches_every_sample(arms, arm, path_name):
    """The frame is on the path at every sample (1e-6 m), q̇ and q̈ consistent."""
    model, frame, q0 = arms[arm]
    path = _paths(model, frame, q0, arm.startswith("planar"))[path_name]
    times = _times(path)
    ref = track_path(model, frame, path, times, q0)
    reached = model.frame_positions(ref.q, frame)
    assert np.abs(reached - path.position(times)).max() < 1e-6
    np.testing.assert_array_equal(ref.position, path.position(times))
    _assert_consistent(ref)


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("place", [place_lemniscate, place_line])
def test_placed_paths(arms, arm, place):
    """A placed path starts at the frame, lies in the arm's plane, and is reached."""
    model, frame, q0 = arms[arm]
    path = place(model, frame, q0)
    start = model.frame_position(q0, frame)
    np.testing.assert_allclose(path.position(0.0), start, atol=1e-15)
    times = np.arange(0.0, 2.0, 0.01)
    positions = path.position(times)
    if arm.startswith("planar"):  # the arms move in the world's x-z plane
        np.testing.assert_allclose(positions[:, 1], start[1], atol=1e-12)
    else:  # the vertical plane through the start, facing the base
        normal = np.cross(path.velocity(0.5), [0.0, 0.0, 1.0])
        assert abs((positions - start) @ normal).max() < 1e-11
    ref = track_path(model, frame, path, times, q0)
    reached = model.frame_positions(ref.q, frame)
    assert np.abs(reached - positions).max() < 1e-5


@pytest.mark.parametrize("arm", ["planar2", "ur5"])
def test_track_circle_is_track_path(arms, arm):
    """track_circle gives track_path's reference of the circle, bit for bit."""
    model, frame, q0 = arms[arm]
    circle = _paths(model, frame, q0, arm == "planar2")["circle"]
    times = np.arange(0.0, 0.2, 0.01)
    old = track_circle(model, frame, circle, times, q0, 1e-3, 40.0, 2.0)
    new = track_path(model, frame, circle, times, q0, PathIKSettings(1e-3, 40.0, 2.0))
    for name in ("q", "v", "a", "position"):
        np.testing.assert_array_equal(getattr(old, name), getattr(new, name))


class TestOrientation:
    @pytest.mark.parametrize("arm", ["ur5", "panda"])
    @pytest.mark.parametrize("path_name", ["line", "gerono"])
    def test_hold(self, arms, arm, path_name):
        """'hold' keeps the start orientation within 1e-6 rad, position 1e-6 m."""
        model, frame, q0 = arms[arm]
        path = _paths(model, frame, q0, False)[path_name]
        times = _times(path)
        ref = track_path(model, frame, path, times, q0, orientation="hold")
        start = model.frame_placement(q0, frame)[0]
        errors = _rotation_errors(model, frame, ref, [start] * len(times))
        assert errors.max() < 1e-6
        reached = model.frame_positions(ref.q, frame)
        assert np.abs(reached - path.position(times)).max() < 1e-6
        _assert_consistent(ref)

    def test_free_lets_the_orientation_turn(self, arms):
        """Without 'hold' the tool turns along the same line (the test's contrast)."""
        model, frame, q0 = arms["panda"]
        path = _paths(model, frame, q0, False)["line"]
        ref = track_path(model, frame, path, _times(path), q0)
        start = model.frame_placement(q0, frame)[0]
        assert _rotation_errors(model, frame, ref, [start] * len(ref.t)).max() > 1e-2

    def test_fixed_roll_pitch_yaw(self, arms):
        """A roll-pitch-yaw orientation is held all along (1e-6 rad)."""
        model, frame, q0 = arms["ur5"]
        path = _paths(model, frame, q0, False)["line"]
        rpy = (np.pi, 0.05, -1.5)
        ref = track_path(model, frame, path, _times(path), q0, orientation=rpy)
        desired = [rpy_matrix(*rpy)] * len(ref.t)
        assert _rotation_errors(model, frame, ref, desired).max() < 1e-6

    def test_path_orientation_ur5(self, arms):
        """'path' follows the roll-pitch-yaw of a waypoint file on the UR5."""
        model, frame, q0 = arms["ur5"]
        path = read_waypoints(DATA / "ur5_tool_turn.csv")
        times = np.arange(0.0, 6.0 + DT / 2, DT)
        ref = track_path(model, frame, path, times, q0, orientation="path")
        errors = _rotation_errors(model, frame, ref, path.orientation(times))
        assert errors.max() < 1e-6
        _assert_consistent(ref, knots=path.times)

    def test_path_orientation_panda(self, arms):
        """'path' follows waypoint orientations on the redundant Panda too."""
        model, frame, q0 = arms["panda"]
        rotation, c = model.frame_placement(q0, frame)
        rpy0 = np.array([np.pi, 0.0, 0.0])  # the TCP points down at the preset
        np.testing.assert_allclose(rpy_matrix(*rpy0), rotation, atol=1e-3)
        path = Waypoints(
            [c, c + [0.05, 0.0, -0.05], c + [0.05, 0.05, -0.05]],
            times=[0.0, 1.0, 2.0],
            rpy=[rpy0, rpy0 + [0.0, 0.1, 0.15], rpy0 + [0.05, 0.1, -0.1]],
        )
        times = _times(path)
        ref = track_path(model, frame, path, times, q0, orientation="path")
        errors = _rotation_errors(model, frame, ref, path.orientation(times))
        assert errors.max() < 1e-6
        _assert_consistent(ref, knots=path.times)


class TestRefusals:
    def test_hold_needs_six_joints(self, arms):
        """'hold' on the 2-DoF arm is refused in one line, with the fix."""
        model, frame, q0 = arms["planar2"]
        line = _paths(model, frame, q0, True)["line"]
        with pytest.raises(InvalidParameter) as info:
            track_path(model, frame, line, _times(line), q0, orientation="hold")
        assert str(info.value) == (
            "orientation 'hold' needs an arm with at least 6 joints, this one has 2; "
            "use orientation 'free'"
        )
        assert info.value.fix == ("orientation", "free")

    def test_path_orientation_needs_one(self, arms):
        """'path' on a position-only path is refused, suggesting 'hold'."""
        model, frame, q0 = arms["ur5"]
        line = _paths(model, frame, q0, False)["line"]
        with pytest.raises(InvalidParameter) as info:
            track_path(model, frame, line, _times(line), q0, orientation="path")
        assert str(info.value) == (
            "orientation 'path': the line path has no orientation (give "
            "roll,pitch,yaw per waypoint, or use 'hold')"
        )

    @pytest.mark.parametrize(
        ("orientation", "message"),
        [
            (
                "tilt",
                "orientation must be one of free, hold, path or roll,pitch,yaw in rad, "
                "got 'tilt'",
            ),
            (
                (0.1, 0.2),
                "orientation as roll, pitch, yaw needs 3 finite angles in rad, got "
                "[0.1, 0.2]",
            ),
        ],
    )
    def test_bad_orientation(self, arms, orientation, message):
        """An orientation that is neither a mode nor three angles is refused."""
        model, frame, q0 = arms["ur5"]
        line = _paths(model, frame, q0, False)["line"]
        with pytest.raises(InvalidParameter) as info:
            track_path(model, frame, line, _times(line), q0, orientation=orientation)
        assert str(info.value) == message

    def test_waypoint_out_of_reach(self, arms):
        """The first waypoint beyond the arm's reach is named before any IK."""
        model, frame, q0 = arms["planar2"]
        path = Waypoints([[0.4, 0, 0.3], [0.7, 0, 0.3], [0.9, 0, 0]])
        with pytest.raises(UnreachableTarget) as info:
            track_path(model, frame, path, np.arange(0, 1, 0.01), q0)
        assert str(info.value) == (
            "waypoint 2 at (0.7000, 0.0000, 0.3000) m is 0.162 m outside the "
            "workspace of frame 'end_effector': 0.762 m from the arm's first joint "
            "at (0.0000, 0.0000, 0.0000) m, which reaches at most 0.600 m "
            "(kinematic chain); move it closer"
        )

    def test_path_point_out_of_reach(self, arms):
        """check_reach names a line's first sample beyond the UR5's reach."""
        model, frame, q0 = arms["ur5"]
        c = model.frame_position(q0, frame)
        line = Line(c, [2.0, 0.0, 0.3], 1.0)
        with pytest.raises(UnreachableTarget) as info:
            check_reach(model, frame, line, np.arange(0, 1.001, 0.1))
        message = str(info.value)
        assert message == (
            "path point at t = 0.500 s at (1.2848, 0.0546, 0.2818) m is 0.061 m "
            "outside the workspace of frame 'tool0': 1.300 m from the arm's first "
            "joint at (0.0000, 0.0000, 0.0892) m, which reaches at most 1.240 m "
            "(kinematic chain); move it closer"
        )

    def test_path_point_out_of_reach_in_the_ik(self, arms):
        """track_path refuses a line out of reach at its first unreachable sample."""
        model, frame, q0 = arms["planar2"]
        line = Line(model.frame_position(q0, frame), [0.7, 0.0, 0.3], 1.0)
        with pytest.raises(UnreachableTarget) as info:
            track_path(model, frame, line, np.arange(0, 1.001, 0.1), q0)
        assert str(info.value) == (
            "reference at t = 0.500 s: target (0.5500, 0.0000, 0.3000) m is out of "
            "reach of frame 'end_effector' (closest residual 2.66e-02 m after 200 "
            "iterations)"
        )

    def test_singular_line(self, arms):
        """A line to full stretch of the planar arm stops at its singularity."""
        model, frame, q0 = arms["planar2"]
        line = Line(model.frame_position(q0, frame), [0.6, 0.0, 0.0], 1.0)
        with pytest.raises(UnreachableTarget) as info:
            track_path(model, frame, line, np.arange(0, 1.001, 0.01), q0)
        message = str(info.value)
        assert message.startswith("reference at t = ")
        assert "singularity" in message or "ill-conditioned" in message

    def test_singular_pose(self, arms):
        """A held pose that needs the UR5's wrist aligned (q5 = 0) is refused."""
        model, frame, q0 = arms["ur5"]
        aligned, bent = q0.copy(), q0.copy()
        aligned[4], bent[4] = 0.0, -0.5
        r, goal = model.frame_placement(aligned, frame)
        rpy = (
            np.arctan2(r[2, 1], r[2, 2]),
            -np.arcsin(r[2, 0]),
            np.arctan2(r[1, 0], r[0, 0]),
        )
        np.testing.assert_allclose(rpy_matrix(*rpy), r, atol=1e-12)
        line = Line(model.frame_position(bent, frame), goal, 1.0)
        with pytest.raises(UnreachableTarget) as info:
            track_path(
                model, frame, line, np.arange(0, 1.001, 0.01), bent, orientation=rpy
            )
        assert str(info.value) == (
            "reference at t = 0.770 s: pose at (0.5696, 0.1906, 0.3425) m is at a "
            "kinematic singularity of frame 'tool0' (6-D Jacobian singular value "
            "9.5e-04 < 0.001)"
        )


# Gaps of the issue #26 mutation run (docs/testing.md): the redundant pose
# IK on a grid that does not start at 0 (its step was read as t1 - t0), the
# trajectory's frame and position, a singular batch and an unreachable pose.


def test_redundant_pose_ik_on_a_late_grid_keeps_its_step_and_fields(arms):
    model, frame, q0 = arms["panda"]
    path = _paths(model, frame, q0, False)["line"]
    times = _times(path)[20:]  # starts at 0.1 s
    ref = track_path(model, frame, path, times, q0, orientation="hold")
    assert ref.frame == frame
    np.testing.assert_allclose(ref.position, path.position(times), atol=1e-12)
    reached = model.frame_positions(ref.q, frame)
    assert np.abs(reached - path.position(times)).max() < 1e-6
    _assert_consistent(ref)


def test_batched_solve_falls_back_to_the_pseudo_inverse():
    from toolkit.task.ik.grid import _batched_solve

    singular = np.diag([1.0, 2.0, 1.0, 1.0, 1.0, 0.0])
    x = _batched_solve(np.stack([2.0 * np.eye(6), singular]), np.ones((2, 6)))
    np.testing.assert_allclose(x[0], 0.5)
    np.testing.assert_allclose(x[1], [1.0, 0.5, 1.0, 1.0, 1.0, 0.0])


def test_unreachable_pose_is_refused_with_its_residual(arms):
    from toolkit.task.ik.solve import solve_pose_ik

    model, frame, q0 = arms["ur5"]
    rotation, _ = model.frame_placement(q0, frame)
    with pytest.raises(UnreachableTarget, match="position residual .* after 5"):
        solve_pose_ik(model, frame, rotation, [5.0, 0.0, 0.0], q0, max_iterations=5)


def test_singular_line_of_a_redundant_arm(arms):
    """The 3-link planar arm (redundant in its plane) stops at full stretch too,
    naming the time, the point and the frame (only the exact arm was tried)."""
    model, frame, q0 = arms["planar3"]
    line = Line(model.frame_position(q0, frame), [0.6, 0.0, 0.0], 1.0)
    with pytest.raises(UnreachableTarget) as info:
        track_path(model, frame, line, np.arange(0, 1.001, 0.01), q0)
    message = str(info.value)
    assert message.startswith("reference at t = ")
    assert f"frame '{frame}'" in message
    assert "singularity" in message or "ill-conditioned" in message
