"""The paths wired in: scenario, CLI, keys, metrics, figures, viewer, sweeps."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from toolkit.cli.circle_tracking import main
from toolkit.cli.path_options import parse_orientation, parse_path, with_path_options
from toolkit.exceptions import InvalidParameter
from toolkit.robot.source import load_robot
from toolkit.study.engine import Trial, execute, plan_trials, reference_identity
from toolkit.study.metrics import orientation_error, rotation_angles
from toolkit.study.parameters import ParameterError, parameter, with_parameters
from toolkit.study.scenario import paper_scenario, robot_scenario
from toolkit.task import Circle, Lemniscate, Line, place_lemniscate, place_line
from toolkit.task.paths.placement import placed_like
from toolkit.task.so3 import rpy_matrix
from toolkit.task.timing import Timing

DATA = Path(__file__).resolve().parents[2] / "examples" / "data"


def _run(argv, capsys):
    code = main(["--no-viewer", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


# Scenario and keys ------------------------------------------------------------
def test_default_scenario_tracks_the_circle_and_is_the_paper():
    scenario = paper_scenario()
    assert scenario.path == Circle() and scenario.orientation == "free"
    assert scenario.reference_path is scenario.path
    assert not hasattr(scenario, "circle")  # one path field, the circle a path
    assert scenario.is_paper
    moved = with_parameters(scenario, {"path.kind": "lemniscate"})
    assert not moved.is_paper
    back = with_parameters(moved, {"path.kind": "circle"})
    assert back.path == Circle() and back.path_placement == scenario.placement


def test_circle_keys_are_aliases_of_path_keys():
    """circle.radius and path.radius change the same circle path, alike."""
    scenario = robot_scenario("ur5")
    by_circle = with_parameters(scenario, {"circle.radius": 0.07})
    by_path = with_parameters(scenario, {"path.radius": 0.07})
    assert by_circle.path == by_path.path and by_path.path.radius == 0.07
    assert by_circle.start == scenario.start  # the circle's start kept
    eight = with_parameters(by_path, {"path.kind": "lemniscate"})
    assert eight.path.size == 0.07  # placed where (and as large as) the circle
    with pytest.raises(ParameterError, match="not the circle; use path"):
        with_parameters(eight, {"circle.radius": 0.05})


def test_reference_identity_counts_path_and_orientation():
    base = robot_scenario("ur5")
    eight = with_parameters(base, {"path.kind": "lemniscate"})
    smaller = with_parameters(eight, {"path.size": 0.05})
    held = dataclasses.replace(eight, orientation="hold")
    keys = {reference_identity(s) for s in (base, eight, smaller, held)}
    assert len(keys) == 4
    assert reference_identity(base) == reference_identity(robot_scenario("ur5"))


def test_path_keys_have_units_and_apply():
    assert parameter("path.size").unit == "m"
    assert parameter("path.period").unit == "s"
    assert parameter("path.speed").unit == "m/s"
    assert parameter("path.accel").unit == "m/s^2"
    assert parameter("path.size").shapes_reference
    scenario = with_parameters(
        robot_scenario("ur5"), [("path.kind", "lemniscate"), ("path.size", 0.04)]
    )
    assert isinstance(scenario.path, Lemniscate) and scenario.path.size == 0.04
    line = with_parameters(scenario, [("path.kind", "line"), ("path.duration", 2.0)])
    assert isinstance(line.path, Line) and line.path.duration == 2.0


@pytest.mark.parametrize(
    ("values", "words"),
    [
        (
            {"path.size": 0.05},
            "the circle path has no size; its keys: path.center, path.radius",
        ),
        ({"path.kind": "line", "path.size": 0.05}, "the line path has no size"),
        ({"path.kind": "lemniscate", "circle.radius": 0.05}, "use path.* keys"),
        ({"path.kind": "spiral"}, "path kind must be one of circle, lemniscate"),
        ({"path.orientation": "sideways"}, "orientation must be one of free"),
    ],
)
def test_path_keys_refuse_what_does_not_fit(values, words):
    with pytest.raises(ParameterError, match=words.replace("*", r"\*")):
        with_parameters(robot_scenario("ur5"), values)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_placed_like_is_the_arms_placement(robot):
    """From the placed circle, without the model: the same as path_placement."""
    scenario = robot_scenario(robot)
    model = load_robot(scenario.robot)
    posture = np.array(scenario.start.posture)
    frame = scenario.robot.frame
    eight = placed_like(scenario.path, "lemniscate")
    want = place_lemniscate(model, frame, posture, size=0.1)
    got, expected = eight.spec(), want.spec()
    assert got.keys() == expected.keys()
    for key, value in expected.items():
        if isinstance(value, str):
            assert got[key] == value, key
        else:  # numbers and lists of numbers, field by field
            np.testing.assert_allclose(got[key], value, rtol=1e-9, atol=1e-12)
    times = np.linspace(0, 10, 50)
    np.testing.assert_allclose(eight.position(times), want.position(times), atol=1e-12)
    line = placed_like(scenario.path, "line")
    np.testing.assert_allclose(line.goal, place_line(model, frame, posture).goal)


def test_another_path_on_the_paper_arm_starts_at_its_offset():
    """The paper's q0 belongs to the circle: a figure eight starts 0.05, -0.04 m
    from its own p(0), at rest, q0 becoming the IK posture."""
    scenario = with_parameters(paper_scenario(), {"path.kind": "lemniscate"})
    assert scenario.start.q0 is None
    assert scenario.start.posture == pytest.approx((np.pi / 3, -np.pi / 3))
    ready = plan_trials([Trial(scenario, "smc")], strict=True).ready[0].experiment
    start = ready.model.frame_position(ready.q0, scenario.robot.frame)
    offset = start - scenario.path.position(0.0)
    np.testing.assert_allclose(offset, [0.05, 0.0, -0.04], atol=1e-9)


# Orientation ------------------------------------------------------------------
def test_rotation_angles_against_known_rotations():
    angles = np.array([0.0, 1e-9, 0.3, 3.0])
    desired = np.array([rpy_matrix(0.1, -0.2, 0.5)] * 4)
    actual = np.array([d @ rpy_matrix(0.0, 0.0, a) for d, a in zip(desired, angles)])
    np.testing.assert_allclose(rotation_angles(desired, actual), angles, atol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_hold_tracks_the_orientation(robot):
    """--orientation hold on a figure eight: below 1e-3 rad after 2 s, for
    SMC, FTSMC and PPSMC (3 s runs)."""
    scenario = with_path_options(robot_scenario(robot), "lemniscate", "hold")
    scenario = dataclasses.replace(scenario, timing=Timing(3.0))
    trials = [Trial(scenario, name) for name in ("smc", "ftsmc", "ppsmc")]
    plan = plan_trials(trials, strict=True)
    experiment = plan.ready[0].experiment
    held = experiment.model.frame_placement(
        np.array(scenario.start.posture), scenario.robot.frame
    )[0]
    for outcome in execute(plan, strict=True):
        result = outcome.run.result
        rotation = orientation_error(
            experiment.model, scenario.robot.frame, result.q, result.q_d
        )
        late = result.t >= 2.0
        assert rotation[late].max() < 1e-3, outcome.trial.controller
        # The desired orientation is the start posture's, all along.
        final = experiment.model.frame_placement(result.q_d[-1], scenario.robot.frame)
        assert rotation_angles(held[None], final[0][None])[0] < 1e-9
        assert outcome.run.metrics.max_error["rot"] == pytest.approx(rotation.max())


def test_orientation_needs_six_joints(capsys):
    code, _, err = _run(["--orientation", "hold"], capsys)
    assert code == 2
    assert err.strip() == (
        "error: --orientation hold: planar_2dof has 2 moving joints, holding an "
        "orientation needs at least 6; use --orientation free"
    )


@pytest.mark.parametrize(
    ("text", "want"),
    [("free", "free"), ("HOLD", "hold"), ("3.1416,0,-1.5", (3.1416, 0.0, -1.5))],
)
def test_parse_orientation(text, want):
    assert parse_orientation(text) == want


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("spiral", "--path: unknown kind 'spiral'"),
        ("waypoints", "--path waypoints needs a file"),
        ("line:x.csv", "--path line takes no file"),
    ],
)
def test_parse_path_refuses(text, words):
    with pytest.raises(InvalidParameter, match=words):
        parse_path(text)


# End to end through circle_tracking -------------------------------------------
@pytest.mark.parametrize(
    ("argv", "title"),
    [
        (["--path", "circle"], "Circle tracking: planar_2dof"),
        (["--path", "lemniscate"], "Path (lemniscate) tracking: planar_2dof"),
        (["--path", "line", "--robot", "ur5"], "Path (line) tracking: ur5"),
        (
            ["--robot", "panda", "--path", f"waypoints:{DATA / 'pick_and_place.csv'}"],
            "Path (waypoints) tracking: panda",
        ),
        (
            ["--robot", "ur5", "--path", f"joints:{DATA / 'ur5_joints.csv'}"],
            "Path (joints) tracking: ur5",
        ),
        (
            [
                "--robot",
                "ur5",
                "--path",
                f"waypoints:{DATA / 'ur5_tool_turn.csv'}",
                "--orientation",
                "path",
            ],
            "Path (waypoints) tracking: ur5",
        ),
    ],
)
def test_every_path_kind_end_to_end(argv, title, tmp_path, capsys):
    out = tmp_path / "run.json"
    code, printed, err = _run(
        [*argv, "--ctrl", "smc", "--duration", "0.3", "--json", str(out)], capsys
    )
    assert code == 0, err
    assert printed.startswith(title)
    document = json.loads(out.read_text())
    kind = argv[argv.index("--path") + 1].split(":")[0]
    if kind == "circle":
        assert "path" not in document["scenario"]
    else:
        assert document["scenario"]["path"]["kind"] == kind
    rmse = document["results"]["smc"]["rmse"]
    tracked = "--orientation" in argv
    assert ("rot" in rmse) == tracked
    assert ("orientation" in document["scenario"]) == tracked
    assert not document["results"]["smc"]["diverged"]


def test_explicit_circle_is_the_paper_document(tmp_path, capsys):
    """--path circle --orientation free writes the default document, byte for byte."""
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    base = ["--ctrl", "ftsmc", "--duration", "0.5"]
    assert _run([*base, "--json", str(paths[0])], capsys)[0] == 0
    extra = ["--path", "circle", "--orientation", "free", "--json", str(paths[1])]
    assert _run([*base, *extra], capsys)[0] == 0
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_path_keys_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "run.json"
    argv = ["--path", "lemniscate", "--set", "path.size=0.05", "--set"]
    argv += ["path.period=5", "--ctrl", "smc", "--duration", "0.2", "--json", str(out)]
    assert _run(argv, capsys)[0] == 0
    spec = json.loads(out.read_text())["scenario"]["path"]
    assert spec["size"] == 0.05 and spec["period"] == 5.0


def test_list_keys_shows_the_path_keys(capsys):
    assert main(["--list-keys"]) == 0
    keys = capsys.readouterr().out.split()
    for key in ("path.kind", "path.size", "path.speed", "path.orientation"):
        assert key in keys


# Bad files: one line, exit 2, before the run ----------------------------------
UR5_HEADER = "t,q1,q2,q3,q4,q5,q6\n"
UR5_REST = "0.000,-1.300,1.700,-1.970,-1.570,0.000"


@pytest.mark.parametrize(
    ("robot", "kind", "text", "words"),
    [
        ("panda", "waypoints", "x,y,z\n0.3,0,0.5\nnan,0,0.4\n", "row 3"),
        ("panda", "waypoints", "x,y\n0.3,0\n0.4,0\n", "missing column(s) z"),
        ("panda", "waypoints", "x,y,z,w\n0.3,0,0.5,1\n0.4,0,0.5,1\n", "column 'w'"),
        (
            "panda",
            "waypoints",
            "t,x,y,z\n0,0.3,0,0.5\n1,0.3,0,0.4\n1,0.3,0,0.3\n",
            "times must increase strictly",
        ),
        (
            "panda",
            "waypoints",
            "x,y,z\n0.307,0,0.487\n2.5,0,0.4\n",
            "waypoint 2 at (2.5000, 0.0000, 0.4000) m is",
        ),
        ("ur5", "joints", "t,q1,q2\n0,0,0\n1,0,0\n", "missing joint(s)"),
        ("ur5", "joints", "t,bogus,q2\n0,0,0\n1,0,0\n", "unknown joint 'bogus'"),
        (
            "ur5",
            "joints",
            f"{UR5_HEADER}0,{UR5_REST}\n1,9.0,-1.3,1.7,-1.97,-1.57,0\n",
            "outside the limits of joint",
        ),
        (
            "ur5",
            "joints",
            f"{UR5_HEADER}0,{UR5_REST}\n2,{UR5_REST}\n1,{UR5_REST}\n",
            "times must increase strictly",
        ),
    ],
)
def test_bad_files_are_refused_before_the_run(
    robot, kind, text, words, tmp_path, capsys
):
    file = tmp_path / "bad.csv"
    file.write_text(text)
    code, printed, err = _run(["--robot", robot, "--path", f"{kind}:{file}"], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    if words.startswith("waypoint"):  # the reach check: the file named first
        assert err.startswith(f"error: --path {kind}:{file}: waypoint 2")
    else:  # the reader names the file, the row and the column
        assert err.startswith(f"error: --path: {file}")
    assert words in err
    assert "tracking" not in printed  # nothing ran


def test_joint_path_refuses_orientation(capsys):
    argv = ["--robot", "ur5", "--path", f"joints:{DATA / 'ur5_joints.csv'}"]
    code, _, err = _run([*argv, "--orientation", "hold"], capsys)
    assert code == 2
    assert "a joint path has no Cartesian orientation" in err


# Figures, viewer, sweeps ------------------------------------------------------
@pytest.fixture(scope="module")
def eight_runs():
    scenario = with_parameters(
        paper_scenario(), [("path.kind", "lemniscate"), ("scenario.duration", 10.0)]
    )
    plan = plan_trials([Trial(scenario, "ppsmc")], strict=True)
    outcome = execute(plan, strict=True)[0]
    return scenario, plan.ready[0].experiment, {"ppsmc": outcome.run}


def test_path_figure_in_the_plane_of_a_planar_path(eight_runs):
    from toolkit.figures.tracking import path_figure

    scenario, _, runs = eight_runs
    fig = path_figure(runs, scenario)
    (ax,) = fig.axes
    dashed = next(line for line in ax.lines if line.get_label() == "desired")
    desired = scenario.path.position(scenario.timing.times)
    np.testing.assert_allclose(dashed.get_xdata(), desired @ scenario.path.axis_u)
    np.testing.assert_allclose(dashed.get_ydata(), desired @ scenario.path.axis_w)


def test_path_figure_three_views_of_a_spatial_path(tmp_path):
    from toolkit.figures.tracking import path_figure

    file = tmp_path / "corner.csv"
    file.write_text(
        "x,y,z\n0.307,0,0.487\n0.40,0.05,0.45\n0.40,0.12,0.35\n0.33,0.1,0.42\n"
    )
    scenario = with_path_options(robot_scenario("panda"), f"waypoints:{file}", None)
    scenario = dataclasses.replace(scenario, timing=Timing(0.2))
    plan = plan_trials([Trial(scenario, "smc")], strict=True)
    runs = {"smc": execute(plan, strict=True)[0].run}
    fig = path_figure(runs, scenario)
    assert [ax.get_title() for ax in fig.axes] == ["x-y", "x-z", "y-z"]
    desired = scenario.path.position(scenario.timing.times)
    dashed = next(line for line in fig.axes[2].lines if line.get_label() == "desired")
    np.testing.assert_allclose(dashed.get_xdata(), desired[:, 1])
    np.testing.assert_allclose(dashed.get_ydata(), desired[:, 2])


def test_figure_eight_plays_in_the_html_replay(eight_runs, tmp_path):
    """The dashed desired path is the whole figure eight (it crosses itself at
    its centre), the target moves along it, and the replay is written."""
    import umsgpack

    from toolkit.viewer import build_scene, write_html

    scenario, experiment, runs = eight_runs
    arms = {name: (experiment.model, r.result) for name, r in runs.items()}
    scene = build_scene(arms)
    commands = {
        (kind, path): umsgpack.unpackb(packed)
        for kind, path, packed in scene.recorder.commands()
    }
    dashed = commands[("set_object", "/meshcat/ppsmc/desired")]["object"]
    packed = dashed["geometries"][0]["data"]["attributes"]["position"]["array"]
    points = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    eight = scenario.path
    local = (points - points.mean(axis=0)) @ np.stack([eight.axis_u, eight.axis_w]).T
    assert np.ptp(local[:, 0]) == pytest.approx(2 * eight.size, rel=0.02)
    assert np.ptp(local[:, 1]) == pytest.approx(eight.size, rel=0.02)
    # Both lobes: points left and right of the crossing, above and below it.
    assert (local[:, 0] > 0.05).any() and (local[:, 0] < -0.05).any()
    target = next(
        c for p, c in scene.animation.clips.items() if p.lower().endswith("target")
    )
    values = np.array(target.tracks["position"].values)
    assert len(values) > 100 and np.ptp(values, axis=0).max() > 0.15
    html = write_html(arms, tmp_path / "eight.html").read_text()
    assert "handle_command_bytearray" in html


def test_sweep_over_the_size_of_a_figure_eight(tmp_path, capsys):
    from toolkit.cli.sweep import main as sweep

    out = tmp_path / "sweep"
    argv = ["--ctrl", "smc", "--set", "path.kind=lemniscate", "--grid"]
    argv += ["path.size=0.05,0.08", "--duration", "0.3", "--workers", "0"]
    assert sweep([*argv, "--out", str(out)]) == 0
    rows = (out / "results.csv").read_text().splitlines()
    header = rows[0].split(",")
    column = header.index('"path.size"')
    assert [row.split(",")[column] for row in rows[1:]] == ["0.05", "0.08"]
    assert all('"ok"' in row for row in rows[1:])


# Refusals of the last round's surfaces (issue #26) -----------------------------
def test_off_plane_waypoint_says_it_is_off_the_plane(tmp_path, capsys):
    """A planar arm's waypoint off its plane is refused as such, before any IK."""
    file = tmp_path / "off.csv"
    file.write_text("x,y,z\n0.3,0.0,0.3\n0.31,0.02,0.3\n")
    code, printed, err = _run(["--path", f"waypoints:{file}"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith(
        "error: waypoint 2 at (0.3100, 0.0200, 0.3000) m is 0.02 m off the plane "
        "frame 'end_effector' moves in"
    )
    assert "stalled" not in err and "tracking" not in printed


def test_joint_file_for_continuous_joints_names_them(tmp_path, capsys):
    """Kinova's continuous joints: the joint file is refused naming them."""
    file = tmp_path / "j.csv"
    file.write_text("t,q1,q2\n0,0,0\n1,0.1,0.1\n")
    code, _, err = _run(["--robot", "kinova", "--path", f"joints:{file}"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "has continuous joint(s) j2s6s200_joint_1," in err
    assert "twice" not in err and "distinct" not in err


def test_time_column_and_speed_key_refused(tmp_path, capsys):
    """A waypoint file with t plus --set path.speed: refused, the speed unused."""
    file = tmp_path / "timed.csv"
    file.write_text("t,x,y,z\n0,0.3,0,0.3\n1,0.31,0,0.3\n")
    argv = ["--path", f"waypoints:{file}", "--set", "path.speed=0.2"]
    code, printed, err = _run(argv, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "Waypoints with times take no speed or accel limits (got speed = 0.2)" in err
    assert "tracking" not in printed


def test_endless_waypoint_file_refused(capsys):
    """--path waypoints:/dev/zero is refused in one line, not read to MemoryError."""
    code, _, err = _run(["--path", "waypoints:/dev/zero"], capsys)
    assert code == 2
    assert err == (
        "error: --path: /dev/zero is larger than 16 MiB, more than a waypoint CSV "
        "file needs; give a smaller file\n"
    )


# One parse of the URDF per run --------------------------------------------------
def test_a_urdf_arm_is_parsed_once_per_run(tmp_path, capsys, monkeypatch):
    """--robot FILE.urdf with a waypoint file: scenario, --path and prepare share
    one Pinocchio model, so the URDF is parsed once."""
    from toolkit.robot.make_urdf import main as make_urdf
    from toolkit.robot.model import PinocchioModel

    urdf = tmp_path / "arm3.urdf"
    args = [str(urdf), "--lengths", "0.25", "0.2", "0.15", "--masses", "2", "1.5", "1"]
    assert make_urdf(args) == 0
    points = tmp_path / "wp.csv"
    points.write_text("x,y,z\n0.45,0.0,0.26\n0.47,0.0,0.24\n")
    parsed = []
    original = PinocchioModel.from_urdf.__func__

    def counting(cls, path, *rest, **options):
        parsed.append(str(path))
        return original(cls, path, *rest, **options)

    monkeypatch.setattr(PinocchioModel, "from_urdf", classmethod(counting))
    argv = ["--robot", str(urdf), "--ctrl", "smc", "--duration", "0.05"]
    code, printed, err = _run([*argv, "--path", f"waypoints:{points}"], capsys)
    assert code == 0, err
    assert parsed == [str(urdf)]
