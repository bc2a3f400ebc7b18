"""CSV path files: the documented formats read, every bad file refused in one line."""

from pathlib import Path

import numpy as np
import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.task import JointPath, Waypoints, read_joint_trajectory, read_waypoints
from toolkit.task.so3 import rpy_matrix

DATA = Path(__file__).resolve().parents[2] / "examples" / "data"
JOINTS = ["shoulder", "elbow", "wrist"]
LOWER = [-1.0, -2.0, -3.0]
UPPER = [1.0, 2.0, 3.0]


def _write(tmp_path, text, name="path.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _joints(path):
    return read_joint_trajectory(path, JOINTS, LOWER, UPPER)


class TestWaypointFiles:
    def test_points_only(self, tmp_path):
        """x,y,z rows become the points, timed by the given limits."""
        path = _write(tmp_path, "x,y,z\n0.3,0,0.3\n0.4,0.1,0.3\n0.4,0.1,0.2\n")
        waypoints = read_waypoints(path, speed=0.2, accel=0.4)
        assert isinstance(waypoints, Waypoints) and waypoints.times is None
        np.testing.assert_array_equal(waypoints.points[1], [0.4, 0.1, 0.3])
        assert (waypoints.speed, waypoints.accel) == (0.2, 0.4)

    def test_times_and_angles(self, tmp_path):
        """t and roll,pitch,yaw columns, in any order, case and spacing aside."""
        text = (
            "# a comment\n\nYaw, t ,x,y,z,roll,pitch\n"
            "0.1,0,0.3,0,0.3,0,0\n0,2,0.4,0,0.3,0.2,0.1\n"
        )
        waypoints = read_waypoints(_write(tmp_path, text))
        np.testing.assert_array_equal(waypoints.times, [0.0, 2.0])
        np.testing.assert_allclose(
            waypoints.orientation(0.0), rpy_matrix(0, 0, 0.1), atol=1e-15
        )
        np.testing.assert_allclose(
            waypoints.orientation(2.0), rpy_matrix(0.2, 0.1, 0), atol=1e-15
        )

    def test_sample_files(self):
        """The files shipped in examples/data read as documented."""
        pick = read_waypoints(DATA / "pick_and_place.csv")
        assert pick.points.shape == (8, 3) and pick.times is None
        turn = read_waypoints(DATA / "ur5_tool_turn.csv")
        assert turn.times.tolist() == [0.0, 2.0, 4.0, 6.0] and turn.rpy is not None

    @pytest.mark.parametrize(
        ("text", "message"),
        [
            (
                "",
                "{f} is empty; write a header row (x,y,z [m], optional t [s] and "
                "roll,pitch,yaw [rad]) and one row per waypoint sample",
            ),
            (
                "# only a comment\n\n",
                "{f} is empty; write a header row (x,y,z [m], "
                "optional t [s] and roll,pitch,yaw [rad]) and one row per waypoint "
                "sample",
            ),
            (
                "0.3,0,0.3\n0.4,0,0.3\n",
                "{f} row 1: no header; the first row names the "
                "columns: x,y,z [m], optional t [s] and roll,pitch,yaw [rad]",
            ),
            (
                "x,y\n0.3,0\n0.4,0\n",
                "{f} row 1: missing column(s) z; the columns are "
                "x,y,z [m], optional t [s] and roll,pitch,yaw [rad]",
            ),
            (
                "x,y,z,speed\n0.3,0,0.3,1\n0.4,0,0.3,1\n",
                "{f} row 1: unknown column "
                "'speed'; the columns are x,y,z [m], optional t [s] and roll,pitch,yaw "
                "[rad]",
            ),
            (
                "x,y,z,x\n0.3,0,0.3,1\n",
                "{f} row 1: column 'x' appears twice; name each once",
            ),
            (
                "x,y,z,roll\n0.3,0,0.3,1\n0.4,0,0.3,1\n",
                "{f} row 1: columns roll, pitch, "
                "yaw come together, missing pitch, yaw; give all three or none",
            ),
            (
                "x,y,z\n0.3,0,0.3\n0.4,0\n",
                "{f} row 3: 2 values for the 3 columns x,y,z; "
                "give one value per column",
            ),
            (
                "x,y,z\n0.3,0,0.3\n0.4,0,0.3,7\n",
                "{f} row 3: 4 values for the 3 columns "
                "x,y,z; give one value per column",
            ),
            (
                "x,y,z\n0.3,abc,0.3\n0.4,0,0.3\n",
                "{f} row 2, column y: 'abc' is not a number; write a decimal number",
            ),
            (
                "x,y,z\n0.3,0,0.3\n0.4,nan,0.3\n",
                "{f} row 3, column y: nan is not finite; give a finite number",
            ),
            (
                "x,y,z\n0.3,0,inf\n0.4,0,0.3\n",
                "{f} row 2, column z: inf is not finite; give a finite number",
            ),
            (
                "x,y,z\n0.3,0,0.3\n",
                "{f} has 1 data row(s) under its header; give at least 2",
            ),
            (
                "t,x,y,z\n0,0.3,0,0.3\n1,0.4,0,0.3\n1,0.4,0,0.2\n",
                "{f} row 4, column t: "
                "time 1 s repeats row 3; times must increase strictly (remove the "
                "duplicate "
                "row)",
            ),
            (
                "t,x,y,z\n0,0.3,0,0.3\n2,0.4,0,0.3\n1,0.4,0,0.2\n",
                "{f} row 4, column t: "
                "time 1 s is before 2 s of row 3; times must increase strictly (sort "
                "the "
                "rows)",
            ),
            (
                "t,x,y,z\n-1,0.3,0,0.3\n2,0.4,0,0.3\n",
                "{f} row 2, column t: time -1 s is negative; start at 0",
            ),
            (
                "x,y,z\n0.3,0,0.3\n\n0.3,0,0.3\n0.4,0,0.3\n",
                "{f} row 4: the same point as "
                "row 2; remove one, or add a t column to pause there",
            ),
        ],
    )
    def test_refused(self, tmp_path, text, message):
        """Each bad waypoint file is refused with one line naming row, column, fix."""
        path = _write(tmp_path, text)
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path)
        assert str(info.value) == message.format(f=path)
        assert "\n" not in str(info.value)

    def test_times_with_limits(self, tmp_path):
        """A t column and speed limits together are refused: one of them applies."""
        path = _write(tmp_path, "t,x,y,z\n0,0.3,0,0.3\n1,0.4,0,0.3\n")
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path, speed=0.1)
        assert str(info.value) == (
            f"{path} row 1: the file has a t column, so path.speed and path.accel do "
            "not apply; drop the t column or the limits"
        )

    def test_endless_file_is_refused_after_a_bounded_read(self):
        """/dev/zero is refused after reading 16 MiB, not read to MemoryError."""
        with pytest.raises(InvalidParameter) as info:
            read_waypoints("/dev/zero")
        assert str(info.value) == (
            "/dev/zero is larger than 16 MiB, more than a waypoint CSV file needs; "
            "give a smaller file"
        )

    def test_too_many_rows_refused_before_the_spline(self, tmp_path):
        """5e5 rows: refused at row 10,002 (10,000 points at most), at once."""
        rows = "\n".join(f"{0.3 + 1e-6 * k:.7f},0,0.3" for k in range(500_000))
        path = _write(tmp_path, "x,y,z\n" + rows + "\n")
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path)
        assert str(info.value) == (
            f"{path} row 10002: more than 10000 waypoint rows, the most a file may "
            "have; give fewer rows"
        )

    def test_huge_coordinate_refused(self, tmp_path):
        """A finite but absurd coordinate (1e308 m) is refused naming its cell."""
        path = _write(tmp_path, "x,y,z\n0.3,0,0.3\n1e308,0,0.3\n")
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path)
        assert str(info.value) == (
            f"{path} row 3, column x: 1e+308 m is more than 1000 m from the base; "
            "give positions in metres in the robot's base frame"
        )

    def test_missing_file(self, tmp_path):
        """A path that does not exist is refused naming it."""
        path = tmp_path / "nope.csv"
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path)
        assert str(info.value) == (
            f"{path}: no such file; give the path of a waypoint CSV file"
        )

    def test_not_text(self, tmp_path):
        """A binary file is refused as not a CSV text file."""
        path = tmp_path / "image.csv"
        path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(path)
        assert str(info.value) == (
            f"{path} is not a CSV text file (byte 0 is not UTF-8 text); save the "
            "waypoint as a UTF-8 CSV file"
        )

    def test_directory(self, tmp_path):
        """A directory is refused as unreadable."""
        with pytest.raises(InvalidParameter) as info:
            read_waypoints(tmp_path)
        assert str(info.value) == (
            f"{tmp_path}: cannot read it (Is a directory); give a readable waypoint "
            "CSV file"
        )


class TestJointFiles:
    def test_by_name_any_order(self, tmp_path):
        """Columns named after the joints, in any order, map to the model's order."""
        text = "t,wrist,shoulder,elbow\n0,0.3,0.1,0.2\n1,0.6,0.4,0.5\n"
        path = _joints(_write(tmp_path, text))
        assert isinstance(path, JointPath) and path.joint_names == tuple(JOINTS)
        np.testing.assert_array_equal(path.q, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])

    def test_in_order(self, tmp_path):
        """Columns q1..qN are the joints in the model's order."""
        text = "t,q1,q2,q3\n0,0.1,0.2,0.3\n1,0.4,0.5,0.6\n"
        np.testing.assert_array_equal(
            _joints(_write(tmp_path, text)).q, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]
        )

    def test_sample_file(self):
        """examples/data/panda_joints.csv reads against the Panda's joints."""
        names = [f"panda_joint{i}" for i in range(1, 8)]
        path = read_joint_trajectory(
            DATA / "panda_joints.csv", names, [-3.0] * 7, [3.8] * 7
        )
        assert path.q.shape == (4, 7) and path.duration == 6.0

    def test_sample_file_in_order(self):
        """examples/data/ur5_joints.csv (q1..q6) reads against the UR5's joints."""
        names = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "w3"]
        path = read_joint_trajectory(
            DATA / "ur5_joints.csv", names, [-6.3] * 6, [6.3] * 6
        )
        np.testing.assert_array_equal(path.q[0], [0.0, -1.3, 1.7, -1.97, -1.57, 0.0])

    @pytest.mark.parametrize(
        ("text", "message"),
        [
            (
                "",
                "{f} is empty; write a header row (t,shoulder,elbow,wrist (or "
                "t,q1..q3 in joint order)) and one row per joint trajectory sample",
            ),
            (
                "shoulder,elbow,wrist,t\n0,0,0,0\n1,1,1,1\n",
                "{f} row 1: the first column "
                "must be t [s], got 'shoulder'; write t,shoulder,elbow,wrist (or "
                "t,q1..q3 "
                "in joint order)",
            ),
            (
                "t,shoulder,elbow,hand\n0,0,0,0\n1,0,0,0\n",
                "{f} row 1: unknown joint "
                "'hand'; the joints are shoulder, elbow, wrist (or name the columns "
                "q1..q3 in order)",
            ),
            (
                "t,shoulder,elbow\n0,0,0\n1,0,0\n",
                "{f} row 1: missing joint(s) wrist; give "
                "one column per joint: shoulder, elbow, wrist",
            ),
            (
                "t,q1,q2\n0,0,0\n1,0,0\n",
                "{f} row 1: missing joint(s) q3; give one column per joint: q1, q2, q3",
            ),
            (
                "t,q1,q2,q3,q4\n0,0,0,0,0\n1,0,0,0,0\n",
                "{f} row 1: unknown joint 'q4'; "
                "the joints are shoulder, elbow, wrist (or name the columns q1..q3 in "
                "order)",
            ),
            (
                "t,shoulder,elbow,wrist\n0,0,0,0\n1,0,2.5,0\n",
                "{f} row 3, column elbow: "
                "+2.5000 rad is outside the limits of joint elbow [-2.0000, +2.0000] "
                "rad; "
                "keep every joint within its URDF limits",
            ),
            (
                "t,q1,q2,q3\n0,0,0,0\n1,-1.2,0,0\n",
                "{f} row 3, column q1: -1.2000 rad is "
                "outside the limits of joint shoulder [-1.0000, +1.0000] rad; keep "
                "every "
                "joint within its URDF limits",
            ),
            (
                "t,q1,q2,q3\n0,0,0,0\n0.2,0.95,0,0\n0.4,0.95,0,0\n3,-0.95,0,0\n",
                "{f} rows 3-4, column q1: the interpolated joint shoulder reaches "
                "+1.0327 "
                "rad between them, outside its limits [-1.0000, +1.0000] rad; add rows "
                "between them",
            ),
            (
                "t,q1,q2,q3\n0,0,0,0\n0,1,0,0\n",
                "{f} row 3, column t: time 0 s repeats row "
                "2; times must increase strictly (remove the duplicate row)",
            ),
            (
                "t,q1,q2,q3\n0,0,0,0\n1,nan,0,0\n",
                "{f} row 3, column q1: nan is not finite; give a finite number",
            ),
            (
                "t,q1,q2,q3\n0,0,0,0\n",
                "{f} has 1 data row(s) under its header; give at least 2",
            ),
        ],
    )
    def test_refused(self, tmp_path, text, message):
        """Each bad joint file is refused with one line naming row, column, fix."""
        path = _write(tmp_path, text)
        with pytest.raises(InvalidParameter) as info:
            _joints(path)
        assert str(info.value) == message.format(f=path)
