import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tests.support.programs import run_example
from toolkit.exceptions import FrameNotFound, UnreachableTarget, URDFLoadError
from toolkit.robot.model import PinocchioModel
from toolkit.robot.planar_arm import planar_arm_urdf_string
from toolkit.robot.source import chain_tip, load_robot, resolve_robot
from toolkit.study.experiment import (
    desired_trajectory,
    make_controller,
    prepare,
    run,
)
from toolkit.study.scenario import robot_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "circle_tracking.py"
TOLERANCE_AFTER_2S = 1e-4  # [m] end-effector error verified after 2 s
ARMS = ["ur5", "panda"]


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    scenario = robot_scenario(request.param)
    experiment = prepare(scenario, runs=3)
    return (
        request.param,
        scenario,
        experiment.model,
        experiment.reference,
        experiment.q0,
        experiment.v0,
        experiment,
    )


class TestSpatialArms:
    def test_reference_is_on_the_circle(self, arm):
        """FK of every q_d sample is on the circle to 1e-6 m."""
        _, scenario, model, ref, _, _, _ = arm
        frame = scenario.robot.frame
        p = np.array([model.frame_position(q, frame) for q in ref.q[::20]])
        np.testing.assert_allclose(p, scenario.path.position(ref.t[::20]), atol=1e-6)

    def test_reference_derivatives_consistent(self, arm):
        """q̇_d and q̈_d agree with finite differences of q_d and q̇_d."""
        _, _, model, ref, _, _, _ = arm
        dt = ref.t[1] - ref.t[0]
        fd_v = np.array(
            [model.difference(a, b) for a, b in zip(ref.q[:-2], ref.q[2:])]
        ) / (2 * dt)
        fd_a = (ref.v[2:] - ref.v[:-2]) / (2 * dt)
        np.testing.assert_allclose(ref.v[1:-1], fd_v, atol=1e-6)
        np.testing.assert_allclose(ref.a[1:-1], fd_a, atol=1e-5)

    def test_reference_within_limits_and_continuous(self, arm):
        """The lap stays inside the URDF limits, with no jump between samples."""
        _, _, model, ref, _, _, _ = arm
        mask = model.bounded_coordinates
        assert np.all(ref.q[:, mask] >= model.lower_limits[mask])
        assert np.all(ref.q[:, mask] <= model.upper_limits[mask])
        assert np.abs(np.diff(ref.q, axis=0)).max() < 0.01

    def test_starts_like_the_paper(self, arm):
        """The arm starts at rest 5 cm / 4 cm from the circle's start."""
        _, scenario, model, ref, q0, v0, _ = arm
        offset = model.frame_position(q0, scenario.robot.frame) - ref.position[0]
        c = scenario.path
        np.testing.assert_allclose(
            [offset @ c.axis_u, offset @ c.axis_w, offset @ c.normal],
            [0.05, -0.04, 0.0],
            atol=1e-9,
        )
        assert not v0.any()

    @pytest.mark.parametrize("controller", ["smc", "ftsmc", "ppsmc"])
    def test_converges(self, arm, controller):
        """Each controller, with the paper's gains, puts the end effector
        within 0.1 mm of the circle after 2 s."""
        _, _, model, _, _, _, experiment = arm
        r = run(experiment, make_controller(experiment, controller))
        assert not r.result.diverged, r.result.divergence
        err = np.linalg.norm(r.result.ee_position - r.result.ee_desired, axis=1)
        assert err[r.result.t >= 2.0].max() < TOLERANCE_AFTER_2S
        assert set(r.metrics.rmse) == {"x", "y", "z"} | {
            f"q{i + 1}" for i in range(model.nv)
        }


def test_continuous_joints():
    """Kinova's continuous joints (nq = 9, nv = 6) track the circle."""
    scenario = robot_scenario("kinova")
    scenario = replace(scenario, timing=replace(scenario.timing, duration=3.0))
    experiment = prepare(scenario)
    model = experiment.model
    assert (model.nq, model.nv) == (9, 6)
    assert not model.is_vector_space
    r = run(experiment, make_controller(experiment, "ppsmc"))
    assert not r.result.diverged, r.result.divergence
    err = np.linalg.norm(r.result.ee_position - r.result.ee_desired, axis=1)
    assert err[r.result.t >= 2.0].max() < TOLERANCE_AFTER_2S


def test_panda_fingers_locked():
    """Panda's fingers are locked by default; the arm keeps its 7 joints."""
    model = load_robot(robot_scenario("panda").robot)
    assert model.nv == 7
    assert "panda_finger_joint1" not in model.joint_names


def test_zero_effort_limit_means_unspecified():
    """example-robot-data's double pendulum has effort 0: read as +inf."""
    source = resolve_robot("double_pendulum")
    model = PinocchioModel.from_urdf(source.urdf)
    assert np.all(model.model.effortLimit == 0)
    assert np.all(np.isinf(model.effort_limits))


ARM3 = planar_arm_urdf_string(
    lengths=[0.25, 0.2, 0.15], masses=[2.0, 1.5, 1.0], name="arm3"
)


class TestUserURDF:
    def test_file_runs_end_to_end(self, tmp_path):
        """A URDF written to a temporary folder runs all controllers from the CLI."""
        path = tmp_path / "arm3.urdf"
        path.write_text(ARM3)
        out = tmp_path / "arm3.json"
        proc = run_example(
            "circle_tracking.py",
            "--robot",
            str(path),
            "--ctrl",
            "all",
            "--duration",
            "3",
            "--no-viewer",
            "--json",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(out.read_text())
        assert doc["scenario"]["robot"] == "arm3"
        assert doc["scenario"]["frame"] == "end_effector"  # the chain's tip
        for entry in doc["results"].values():
            assert entry["diverged"] is False
            assert set(entry["rmse"]) == {"x", "y", "z", "q1", "q2", "q3"}

    def test_missing_file(self, tmp_path):
        """A URDF path that does not exist names the path."""
        with pytest.raises(URDFLoadError) as info:
            resolve_robot(str(tmp_path / "nope.urdf"))
        assert str(info.value) == f"URDF file not found: {tmp_path / 'nope.urdf'}"

    def test_malformed_file(self, tmp_path):
        """A file that is not XML says so and names the file."""
        path = tmp_path / "bad.urdf"
        path.write_text("<robot name='x'><link name='a'>")
        with pytest.raises(URDFLoadError) as info:
            resolve_robot(str(path))
        assert str(info.value).startswith(f"cannot parse URDF {path}: ")

    def test_branching_tree_needs_a_frame(self, tmp_path):
        """A tree with two leaves and no --ee-frame lists the leaves."""
        text = ARM3.replace(
            "</robot>",
            '<link name="camera"/><joint name="camera_joint" type="fixed">'
            '<parent link="link1"/><child link="camera"/></joint></robot>',
        )
        path = tmp_path / "branch.urdf"
        path.write_text(text)
        with pytest.raises(URDFLoadError) as info:
            chain_tip(path)
        assert str(info.value) == (
            "the kinematic tree of branch.urdf branches (leaves: end_effector, "
            "camera); name the tracked frame"
        )
        assert info.value.fix == ("frame", "end_effector")
        assert resolve_robot(str(path), frame="link3").frame == "link3"

    def test_massless_moving_link(self, tmp_path):
        """A moving joint that carries no mass is refused with the fix."""
        text = ARM3.replace('<mass value="1.0"/>', '<mass value="0.0"/>')
        path = tmp_path / "massless.urdf"
        path.write_text(text)
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value) == (
            "joint 'joint3' of massless.urdf moves no mass (no <inertial> on its "
            "link or beyond); add inertial data or lock joint 'joint3'"
        )
        assert info.value.fix == ("lock", "joint3")

    def test_unknown_lock(self, tmp_path):
        """Locking a joint that does not exist lists the joints."""
        path = tmp_path / "arm3.urdf"
        path.write_text(ARM3)
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path, lock=["elbow"])
        assert str(info.value) == (
            "cannot lock unknown joint 'elbow' of arm3.urdf; joints: joint1, "
            "joint2, joint3"
        )

    def test_lock_reduces_the_model(self, tmp_path):
        """A locked joint leaves the model; the rest keep their dynamics."""
        path = tmp_path / "arm3.urdf"
        path.write_text(ARM3)
        model = PinocchioModel.from_urdf(path, lock=["joint3"])
        assert model.joint_names == ["joint1", "joint2"]

    def test_joint_limits_violated(self, tmp_path):
        """A circle that needs more range than a joint allows stops with the
        time, the joint and its limits."""
        text = ARM3.replace(
            'lower="-3.141592653589793" upper="3.141592653589793"/>\n  </joint>\n'
            '  <joint name="joint3"',
            'lower="-0.2" upper="0.2"/>\n  </joint>\n  <joint name="joint3"',
        )
        path = tmp_path / "tight.urdf"
        path.write_text(text)
        scenario = robot_scenario(str(path))
        model = load_robot(scenario.robot)
        with pytest.raises(UnreachableTarget) as info:
            desired_trajectory(model, scenario)
        assert "outside its limits [-0.200, +0.200]" in str(info.value)
        assert str(info.value).startswith("reference at t = ")
        assert "joint joint2 reaches" in str(info.value)


class TestErrors:
    def test_unknown_robot(self):
        """An unknown robot name lists the arms that can be named."""
        with pytest.raises(URDFLoadError) as info:
            resolve_robot("ur42")
        message = str(info.value)
        assert message.startswith(
            "unknown robot 'ur42': give planar_2dof, a URDF "
            "path or a fixed-base example-robot-data arm ("
        )
        assert "ur5" in message and "panda" in message and "talos," not in message

    def test_ur3_is_refused(self):
        """example-robot-data's ur3 loads the UR5 URDF: refused, naming ur5."""
        with pytest.raises(URDFLoadError) as info:
            resolve_robot("ur3")
        assert str(info.value).startswith(
            "example-robot-data's 'ur3' loads the URDF of 'ur5'; "
        )

    def test_floating_base_is_refused(self, tmp_path):
        """A URDF whose base is a floating joint is not a fixed-base arm."""
        text = ARM3.replace(
            "</robot>",
            '<link name="world"/><joint name="float" type="floating">'
            '<parent link="world"/><child link="base_link"/></joint></robot>',
        )
        path = tmp_path / "floating.urdf"
        path.write_text(text)
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value) == (
            "joint 'float' of floating.urdf is a floating base joint: the "
            "controllers need a fixed-base arm; fix the base by locking joint "
            "'float'"
        )
        assert info.value.fix == ("lock", "float")

    def test_unknown_frame(self):
        """An unknown frame lists the frames that exist."""
        with pytest.raises(FrameNotFound) as info:
            robot_scenario("ur5", frame="tcp")
        assert str(info.value).startswith(
            "unknown frame 'tcp'; available frames: universe, world, world_joint"
        )

    def test_ppsmc_bound_suggests_psi0(self):
        """A 3-D arm whose start is outside PPSMC's bound gets the joint and a
        psi0 that works."""
        proc = run_example(
            "circle_tracking.py",
            "--robot",
            "ur5",
            "--duration",
            "1",
            "--no-viewer",
            "--set",
            "ppsmc.psi0=0.1",
        )
        assert proc.returncode == 2
        assert proc.stderr.strip() == (
            "error: PPSMC initial error of joint q1 is +0.0838 rad, outside the "
            "bound ±delta*psi0 = ±0.0800 rad; use psi0 above 0.1047 (e.g. "
            "ppsmc.psi0=0.131)"
        )

    @pytest.mark.parametrize(
        ("args", "start"),
        [
            (["--robot", "ur42"], "error: unknown robot 'ur42'"),
            (["--robot", "ur5", "--ee-frame", "tcp"], "error: unknown frame 'tcp'"),
            (["--robot", "missing.urdf"], "error: URDF file not found: missing.urdf"),
            (
                ["--robot", "panda", "--lock", "wrist"],
                "error: cannot lock unknown joint 'wrist' of panda.urdf",
            ),
        ],
    )
    def test_cli_errors(self, args, start):
        """Each robot error is one line on stderr with exit status 2."""
        proc = run_example("circle_tracking.py", *args, "--no-viewer")
        assert proc.returncode == 2
        assert proc.stderr.startswith(start)
        assert len(proc.stderr.strip().splitlines()) == 1


def test_meshes_resolve():
    """UR5's visual geometry loads its mesh files from example-robot-data."""
    model = load_robot(robot_scenario("ur5").robot)
    meshes = [g.meshPath for g in model.visual_model().geometryObjects]
    assert meshes and all(Path(m).is_file() for m in meshes)
