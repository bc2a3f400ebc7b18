"""The compiled reference (toolkit/native/reference.cpp) against the Python one.

q_d, q̇_d and q̈_d of ``track_path(..., native=True)`` equal the Python
reference's within 1e-12 relative to each array's largest value, on the
paper arm (exact position IK: circle, lemniscate, line, waypoints), the
UR5 and the Panda (the position field; the pose: UR5 exact, Panda field);
a refused path gives the same error text on both. The exact position IK
(the paper arm) is the Python reference bit for bit: its Newton steps from
the extrapolated start are below q's last bit, and q̇, q̈ are numpy's from
Pinocchio's Jacobians (a run chattering below its sampled layer, as in
docs/tuning.md's φ table, turns a last-bit difference into another
chattering index). Skipped only when the
extension is absent AND SMC_REQUIRE_NATIVE is unset (then it fails).

One exception, q̈_d of a closed-loop field (UR5/Panda position, Panda
pose): it is the field's central difference with ε = 1e-5 s
(``field.DIFFERENCE_STEP``), which divides the field's rounding (the two
sides' q̇_d differ by up to 3e-13 relative: numpy's BLAS and LAPACK against
Eigen) by 2ε. The two q̈_d agree within 1e-7 relative: measured at most
8.7e-10 on the small circles below and 3.4e-8 on the README's ``--robot
panda`` circle (2.4e-8 UR5), where the Python q̈_d itself moves by 4.8e-8
relative when ε goes from 1e-5 to 2e-5 s: the method's own accuracy.
q_d and q̇_d of the fields hold 1e-12.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from tests.support.scopes import per_module
from toolkit import native
from toolkit.exceptions import UnreachableTarget
from toolkit.robot.make_urdf import main as make_urdf
from toolkit.robot.model import PinocchioModel
from toolkit.robot.presets import PRESETS
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.sim.loop import using_loop
from toolkit.study import desired_trajectory, paper_scenario, robot_scenario
from toolkit.task import Circle, Lemniscate, Line, Timing, Waypoints, track_path
from toolkit.task.ik import compiled
from toolkit.task.paths.placement import horizontal_axes

REQUIRED = bool(os.environ.get("SMC_REQUIRE_NATIVE"))

pytestmark = pytest.mark.skipif(
    native.extension() is None and not REQUIRED,
    reason=f"{native.unavailable()} (set SMC_REQUIRE_NATIVE=1 to fail instead)",
)

#: Agreement asked of each array, relative to its largest |value|.
REL = 1e-12
#: ... of q̈_d of a closed-loop field (the central difference, see above).
REL_FIELD_ACCELERATION = 1e-7
DT = 0.001  # [s] the paper's control step


@pytest.fixture(scope=per_module)
def arms(tmp_path_factory):
    """(model, frame, start posture) of the paper arm, a 3-link planar arm
    (redundant in its plane: the field on a task-space basis), the UR5 and
    the Panda."""
    urdf = tmp_path_factory.mktemp("arm") / "arm3.urdf"
    args = [str(urdf), "--lengths", "0.25", "0.2", "0.15", "--masses", "2", "1.5", "1"]
    assert make_urdf(args) == 0
    paper = resolve_robot("planar_2dof")
    out = {
        "paper": (load_robot(paper), paper.frame, np.array([1.2292, -1.1714])),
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
    c = model.frame_position(q0, frame)
    if planar:
        u, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    else:
        axes = horizontal_axes(c - model.base_position(q0))
        u, w = np.array(axes[0]), np.array(axes[1])
    corners = [c, c + 0.04 * u, c + 0.04 * u - 0.04 * w, c]
    return {
        "circle": Circle(c - 0.04 * u, 0.04, 1.0, u, w),
        "lemniscate": Lemniscate(c, u, w, 0.05, 1.0),
        "line": Line(c, c + 0.06 * u - 0.04 * w, 1.0),
        "waypoints": Waypoints(corners, speed=0.3, accel=1.5),
    }


def _times(path, end=1.0):
    end = end if path.duration is None else path.duration
    return np.arange(0.0, end + DT / 2, DT)


def assert_agree(native_ref, python_ref, field=False, exact=False):
    """Each of q, q̇, q̈ within REL of the array's largest value; same t, p.

    ``field``: q̈ within REL_FIELD_ACCELERATION (a closed-loop field's);
    ``exact``: q, q̇, q̈ equal bit for bit.
    """
    for name in ("q", "v", "a"):
        if exact:
            np.testing.assert_array_equal(
                getattr(native_ref, name), getattr(python_ref, name), err_msg=name
            )
        rel = REL_FIELD_ACCELERATION if field and name == "a" else REL
        x, y = getattr(native_ref, name), getattr(python_ref, name)
        assert x.shape == y.shape, name
        scale = np.abs(y).max()
        error = np.abs(x - y).max()
        assert error <= rel * scale, f"{name}: {error:.2e} > {rel:g} x {scale:.3g}"
    np.testing.assert_array_equal(native_ref.t, python_ref.t)
    np.testing.assert_array_equal(native_ref.position, python_ref.position)
    assert native_ref.frame == python_ref.frame


@pytest.fixture
def calls(monkeypatch):
    """Names of the compiled functions the grid called."""
    seen: list[str] = []
    for name in ("position_exact", "position_field", "pose_exact", "pose_field"):
        original = getattr(compiled, name)

        def spy(*args, _name=name, _original=original, **kwargs):
            seen.append(_name)
            return _original(*args, **kwargs)

        monkeypatch.setattr(compiled, name, spy)
    return seen


CASES = [
    ("paper", "circle", "free", "position_exact"),
    ("paper", "lemniscate", "free", "position_exact"),
    ("paper", "line", "free", "position_exact"),
    ("paper", "waypoints", "free", "position_exact"),
    ("planar3", "circle", "free", "position_field"),
    ("planar3", "waypoints", "free", "position_field"),
    ("ur5", "circle", "free", "position_field"),
    ("ur5", "lemniscate", "free", "position_field"),
    ("panda", "circle", "free", "position_field"),
    ("panda", "waypoints", "free", "position_field"),
    ("ur5", "circle", "hold", "pose_exact"),
    ("ur5", "line", (3.0, 0.2, 0.1), "pose_exact"),
    ("panda", "circle", "hold", "pose_field"),
    ("panda", "lemniscate", (3.0, 0.2, 0.1), "pose_field"),
]


@pytest.mark.parametrize(("arm", "path_name", "orientation", "kind"), CASES)
def test_native_reference_equals_python(arms, calls, arm, path_name, orientation, kind):
    """The compiled reference is the Python one within 1e-12 relative."""
    model, frame, q0 = arms[arm]
    path = _paths(model, frame, q0, arm in ("paper", "planar3"))[path_name]
    times = _times(path)
    if orientation not in ("free", "hold"):
        r = model.frame_placement(q0, frame)[0]
        orientation = (
            np.arctan2(r[2, 1], r[2, 2]),
            -np.arcsin(r[2, 0]),
            np.arctan2(r[1, 0], r[0, 0]),
        )
    python_ref = track_path(model, frame, path, times, q0, orientation=orientation)
    assert calls == []
    native_ref = track_path(
        model, frame, path, times, q0, orientation=orientation, native=True
    )
    assert calls == [kind]
    field, exact = kind.endswith("field"), kind == "position_exact"
    assert_agree(native_ref, python_ref, field=field, exact=exact)


def test_paper_scenario_reference_follows_the_loop_choice(calls):
    """prepare's reference is compiled on the default loop, Python on --loop python."""
    scenario = dataclasses.replace(paper_scenario(), timing=Timing(2.0))
    model = load_robot(scenario.robot)
    with using_loop("python"):
        python_ref = desired_trajectory(model, scenario)
    assert calls == []
    with using_loop("auto"):
        native_ref = desired_trajectory(model, scenario)
    assert calls == ["position_exact"]
    assert_agree(native_ref, python_ref, exact=True)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_robot_scenario_reference(calls, robot):
    """The README's --robot ur5|panda reference, compiled, equals the Python one."""
    scenario = dataclasses.replace(robot_scenario(robot), timing=Timing(2.0))
    model = load_robot(scenario.robot)
    with using_loop("python"):
        python_ref = desired_trajectory(model, scenario)
    with using_loop("native"):
        native_ref = desired_trajectory(model, scenario)
    assert calls == ["position_field"]
    assert_agree(native_ref, python_ref, field=True)


def _refusal(arms, arm, path, times, q0=None, **kwargs):
    """The UnreachableTarget texts of the Python and the compiled reference."""
    model, frame, posture = arms[arm]
    q0 = posture if q0 is None else q0
    texts = []
    for use in (False, True):
        with pytest.raises(UnreachableTarget) as info:
            track_path(model, frame, path, times, q0, native=use, **kwargs)
        texts.append(str(info.value))
    return texts


def test_unreachable_sample_same_error(arms, calls):
    """A line out of reach of the paper arm: the same error, naming the sample."""
    model, frame, q0 = arms["paper"]
    line = Line(model.frame_position(q0, frame), [0.7, 0.0, 0.3], 1.0)
    python_text, native_text = _refusal(arms, "paper", line, np.arange(0, 1.001, 0.1))
    assert calls == ["position_exact"]  # it failed there, then Python said why
    assert (
        native_text
        == python_text
        == (
            "reference at t = 0.500 s: target (0.5500, 0.0000, 0.3000) m is out of "
            "reach of frame 'end_effector' (closest residual 2.66e-02 m after 200 "
            "iterations)"
        )
    )


def test_singular_line_same_error(arms):
    """A line to full stretch of the paper arm: the same singularity message."""
    model, frame, q0 = arms["paper"]
    line = Line(model.frame_position(q0, frame), [0.6, 0.0, 0.0], 1.0)
    python_text, native_text = _refusal(arms, "paper", line, np.arange(0, 1.001, 0.01))
    assert native_text == python_text
    assert python_text.startswith("reference at t = ")


def test_singular_pose_same_error(arms):
    """A held pose through the UR5's wrist singularity: the same message."""
    model, frame, q0 = arms["ur5"]
    aligned, bent = q0.copy(), q0.copy()
    aligned[4], bent[4] = 0.0, -0.5
    r, goal = model.frame_placement(aligned, frame)
    rpy = (
        np.arctan2(r[2, 1], r[2, 2]),
        -np.arcsin(r[2, 0]),
        np.arctan2(r[1, 0], r[0, 0]),
    )
    line = Line(model.frame_position(bent, frame), goal, 1.0)
    python_text, native_text = _refusal(
        arms, "ur5", line, np.arange(0, 1.001, 0.01), bent, orientation=rpy
    )
    assert (
        native_text
        == python_text
        == (
            "reference at t = 0.770 s: pose at (0.5696, 0.1906, 0.3425) m is at a "
            "kinematic singularity of frame 'tool0' (6-D Jacobian singular value "
            "9.5e-04 < 0.001)"
        )
    )


def test_joint_limits_same_error(arms):
    """A UR5 circle past a narrowed joint limit: the same message on both."""
    model, frame, q0 = arms["ur5"]
    narrowed = model.model.copy()
    narrowed.lowerPositionLimit[0] = q0[0] - 1e-3
    narrowed.upperPositionLimit[0] = q0[0] + 1e-3
    tight = PinocchioModel(narrowed)
    path = _paths(model, frame, q0, False)["circle"]
    texts = []
    for use in (False, True):
        with pytest.raises(UnreachableTarget) as info:
            track_path(tight, frame, path, _times(path), q0, native=use)
        texts.append(str(info.value))
    assert texts[0] == texts[1]
    assert "joint shoulder_pan_joint reaches" in texts[0]


def test_unreachable_pose_same_error(arms, calls):
    """A UR5 pose out of reach (past check_reach, straight to the 6-D IK): the
    compiled IK fails at the same sample and Python raises the same error."""
    from toolkit.task.ik.field import PoseSamples
    from toolkit.task.ik.grid import track_pose
    from toolkit.task.ik.settings import PathIKSettings

    model, frame, q0 = arms["ur5"]
    rotation, start = model.frame_placement(q0, frame)
    times = np.arange(0.0, 0.0105, 0.001)

    def reference(t):
        t = np.asarray(t, dtype=float)
        p = start + np.outer(np.clip(t - 0.005, 0.0, None), [500.0, 0.0, 0.0])
        zeros = np.zeros((len(t), 3))
        return PoseSamples(
            p, zeros, zeros, np.broadcast_to(rotation, (len(t), 3, 3)), zeros, zeros
        )

    texts = []
    for use in (False, True):
        with pytest.raises(UnreachableTarget) as info:
            track_pose(model, frame, reference, times, q0, PathIKSettings(), use)
        texts.append(str(info.value))
    assert calls == ["pose_exact"]
    assert texts[0] == texts[1]
    assert texts[0].startswith("reference at t = 0.00")
    assert "is out of reach" in texts[0]
