import dataclasses
import os
import pty
import signal
import socket
import subprocess
import sys
import time
import tracemalloc
import urllib.request
import uuid
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tests.support.viewer_utils import listening_addresses, meshcat_servers, paper_runs
from toolkit.robot.source import load_robot
from toolkit.study.scenario import robot_scenario
from toolkit.viewer import (
    ViewerError,
    build_scene,
    check_host,
    check_visuals,
    open_live,
    viewing_axes,
    write_html,
)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "circle_tracking.py"


def port_of(url: str) -> int:
    return int(url.split(":")[2].split("/")[0])


@pytest.fixture(scope="module")
def short_runs(model, scenario, reference):
    return paper_runs(("smc", "ppsmc"), 501)


@dataclasses.dataclass
class Postures:
    """Stand-in for SimulationResult: a few postures, one per 1/30 s."""

    t: np.ndarray
    q: np.ndarray
    ee_position: np.ndarray | None = None
    ee_desired: np.ndarray | None = None
    controller: str = "test"
    divergence: object = None


class TestServer:
    def test_listens_on_loopback_only(self, short_runs):
        """The web and ZMQ servers listen on 127.0.0.1 and nowhere else."""
        with open_live({"ppsmc": short_runs["ppsmc"]}) as viewer:
            for port in (port_of(viewer.url), port_of(viewer.zmq_url)):
                addresses = listening_addresses(port)
                assert addresses == ["127.0.0.1"], (port, addresses)

    def test_close_stops_the_server(self, short_runs):
        """close() leaves no server process behind."""
        viewer = open_live({"ppsmc": short_runs["ppsmc"]})
        pid = viewer.server_pid
        assert pid in meshcat_servers(os.getpid())
        viewer.close()
        assert pid not in meshcat_servers()

    def test_busy_port_moves(self, short_runs):
        """With the default port taken, the viewer serves on the URL it reports."""
        blocker = socket.socket()
        blocker.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            blocker.bind(("127.0.0.1", 7000))
            blocker.listen()
        except OSError:
            pass  # already busy: the same situation
        try:
            with open_live({"ppsmc": short_runs["ppsmc"]}) as viewer:
                assert port_of(viewer.url) != 7000
                with urllib.request.urlopen(viewer.url, timeout=10) as response:
                    assert response.status == 200
                    assert b"meshcat" in response.read().lower()
        finally:
            blocker.close()


class TestCheckHost:
    @pytest.mark.parametrize("host", ["127.0.0.1", "localhost", "::1"])
    def test_loopback_passes(self, host):
        """Loopback names and addresses pass."""
        check_host(host)

    @pytest.mark.parametrize(
        "host, words",
        [("not.a.host", "does not resolve"), ("8.8.8.8", "not an address")],
    )
    def test_bad_host_fails_fast(self, host, words):
        """A name that does not resolve, or a foreign address, fails in < 1 s
        with one line naming the host and the fix."""
        start = time.monotonic()
        with pytest.raises(ViewerError) as caught:
            check_host(host)
        assert time.monotonic() - start < 1.0
        message = str(caught.value)
        assert host in message and words in message and "127.0.0.1" in message
        assert caught.value.fix == ("host", "127.0.0.1")
        assert "\n" not in message


class TestChecks:
    def test_check_visuals_missing_mesh(self, tmp_path):
        """A URDF whose mesh is missing fails check_visuals with one line."""
        from toolkit.exceptions import ToolkitError
        from toolkit.robot.model import PinocchioModel

        urdf = tmp_path / "arm.urdf"
        urdf.write_text(
            '<robot name="a"><link name="base"/><link name="l1">'
            '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" '
            'ixz="0" iyz="0"/></inertial><visual><geometry>'
            '<mesh filename="missing.stl"/></geometry></visual></link>'
            '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
            '<axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/>'
            "</joint></robot>"
        )
        model = PinocchioModel.from_urdf(urdf)
        with pytest.raises(ToolkitError) as caught:
            check_visuals(model)
        assert "\n" not in str(caught.value).strip()

    def test_playback_speed_must_be_positive(self, short_runs):
        """playback_speed <= 0 or not finite is refused."""
        for speed in (0.0, -1.0, float("nan"), float("inf")):
            with pytest.raises(ValueError, match="playback_speed"):
                build_scene(short_runs, speed)


def _clip(scene, suffix):
    return next(
        c for p, c in scene.animation.clips.items() if p.lower().endswith(suffix)
    )


def _animated_transform(clip, frame):
    track_p, track_q = clip.tracks["position"], clip.tracks["quaternion"]
    i = track_p.frames.index(frame)
    x, y, z, w = track_q.values[i]
    matrix = np.eye(4)
    matrix[:3, :3] = pin.Quaternion(w, x, y, z).matrix()
    matrix[:3, 3] = track_p.values[i]
    return matrix


class TestScene:
    def test_static_html_is_self_contained(self, short_runs, tmp_path):
        """The HTML replay carries the scene and animation, with no external URL,
        and is written without a server."""
        path = write_html(short_runs, tmp_path / "out" / "replay.html")
        html = path.read_text()
        assert "<html" in html.lower()
        assert 'src="http' not in html and "src='http" not in html
        assert "handle_command_bytearray" in html
        assert len(html) > 100_000
        assert [p.name for p in path.parent.iterdir()] == ["replay.html"]
        assert not meshcat_servers(os.getpid())

    def test_html_write_is_atomic(self, short_runs, tmp_path, monkeypatch):
        """A failure while writing leaves neither a half file nor a temp file."""
        target = tmp_path / "replay.html"
        target.write_text("old")

        def broken(*args, **kwargs):
            raise OSError(28, "No space left on device")

        monkeypatch.setattr(os, "replace", broken)
        with pytest.raises(ViewerError, match="No space left"):
            write_html(short_runs, target)
        assert target.read_text() == "old"
        assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]

    @pytest.mark.parametrize("speed", [1.0, 0.1])
    def test_animation_at_playback_speed(self, short_runs, speed):
        """30 frames per second of playback; frame i shows the target at
        simulated time i * speed / 30."""
        result = short_runs["ppsmc"][1]
        scene = build_scene(short_runs, speed)
        target = _clip(scene, "ppsmc/target")
        assert target.fps == 30
        track = target.tracks["position"]
        assert track.frames == list(range(round(0.5 / speed * 30) + 1))
        for frame, value in zip(track.frames, track.values):
            k = round(frame * speed / 30 / (result.t[1] - result.t[0]))
            np.testing.assert_allclose(value, result.ee_desired[k], atol=1e-6)

    def test_trail_is_revealed_progressively(self, short_runs):
        """Each piece of the actual path turns visible once, when the end
        effector reaches it, and is hidden before."""
        scene = build_scene(short_runs)
        pieces = sorted(
            (p.lower(), c)
            for p, c in scene.animation.clips.items()
            if "/ppsmc/trail/" in p.lower()
        )
        assert len(pieces) > 5
        starts = []
        for _, clip in pieces:
            track = clip.tracks["visible"]
            assert track.values[-1] is True
            starts.append(track.frames[track.values.index(True)])
        assert starts == sorted(starts) and starts[0] == 0 and starts[-1] > 10

    @pytest.mark.parametrize("robot", ["ur5", "panda"])
    def test_geometry_placements_match_pinocchio(self, robot):
        """Every geometry object's transform (arm offset composed with its
        animated node transform) equals offset @ oMg from
        pin.updateGeometryPlacements, at several postures."""
        model = load_robot(robot_scenario(robot).robot)
        rng = np.random.default_rng(7)
        low = np.where(np.isfinite(model.lower_limits), model.lower_limits, -np.pi)
        high = np.where(np.isfinite(model.upper_limits), model.upper_limits, np.pi)
        q = rng.uniform(low, high, (4, model.nq))
        t = np.arange(4) / 30.0
        ee = np.array(
            [model.frame_position(qi, model.model.frames[-1].name) for qi in q]
        )
        arms = {
            "smc": (model, Postures(t, q, ee, ee)),
            "ppsmc": (model, Postures(t, q[::-1].copy(), ee[::-1], ee[::-1])),
        }
        scene = build_scene(arms)
        visual = model.visual_model()
        data, gdata = model.model.createData(), visual.createData()
        checked = 0
        for name, (_, postures) in arms.items():
            offset = np.eye(4)
            offset[:3, 3] = scene.offsets[name]
            for frame, qf in enumerate(postures.q):
                pin.forwardKinematics(model.model, data, qf)
                pin.updateGeometryPlacements(model.model, data, visual, gdata)
                for g, geom in enumerate(visual.geometryObjects):
                    clip = _clip(scene, f"/{name}/visuals/{geom.name}".lower())
                    mine = offset @ _animated_transform(clip, frame)
                    expected = offset @ gdata.oMg[g].homogeneous
                    np.testing.assert_allclose(mine, expected, atol=1e-5)
                    checked += 1
        assert checked == 2 * 4 * len(visual.geometryObjects)
        assert np.linalg.norm(scene.offsets["smc"] - scene.offsets["ppsmc"]) > 0.3

    def test_long_run_memory(self, model, scenario, tmp_path):
        """A 50,000-sample run becomes an HTML file with a peak of traced
        memory under 200 MB (no N x N matrix, everything decimated)."""
        n = 50_000
        t = np.arange(n) * 1e-3
        q = np.column_stack([np.sin(t), np.cos(0.5 * t)])
        frame = scenario.robot.frame
        ee = np.array([model.frame_position(qi, frame) for qi in q[::50]])
        ee = np.repeat(ee, 50, axis=0)[:n]
        arms = {"smc": (model, Postures(t, q, ee, ee + 1e-3))}
        tracemalloc.start()
        try:
            write_html(arms, tmp_path / "long.html")
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 200e6, f"peak {peak / 1e6:.0f} MB"

    def test_viewing_axes_of_a_large_path(self):
        """viewing_axes of a 200,000-point circle gives its normal quickly."""
        angle = np.linspace(0, 2 * np.pi, 200_000)
        circle = np.column_stack(
            [0.1 * np.cos(angle), np.full_like(angle, 0.5), 0.4 + 0.1 * np.sin(angle)]
        )
        normal, side = viewing_axes(circle)
        np.testing.assert_allclose(np.abs(normal), [0, 1, 0], atol=1e-9)
        np.testing.assert_allclose(np.abs(side), [1, 0, 0], atol=1e-9)


class TestFraming:
    """Where the camera looks: centred on the scene, everything in view."""

    @staticmethod
    def _project(points, direction):
        """Normalised image coordinates (-1..1 inside) of points seen from
        the eye that layout places for them, around the orbit target."""
        from toolkit.viewer import layout

        target = layout.frame_target(points, direction)
        eye = layout.camera_eye(points - target, direction)
        right, up = layout.camera_axes(direction)
        rel = points - target - eye  # from the eye
        depth = -(rel @ direction)
        half_v = np.tan(np.radians(layout.CAMERA_FOV) / 2)
        x = (rel @ right) / depth / (half_v * layout.CAMERA_ASPECT)
        y = (rel @ up) / depth / half_v
        return x, y

    def test_points_fill_the_frame_centred(self):
        """A scene far from the origin is centred in the image and fills it
        in its limiting direction, with every point inside."""
        from toolkit.viewer import layout

        rng = np.random.default_rng(3)
        points = rng.uniform([2.0, 1.0, 0.5], [3.2, 1.1, 0.9], (200, 3))
        direction = layout.camera_direction(np.array([0.0, -1.0, 0.0]))
        x, y = self._project(points, direction)
        assert np.abs(x).max() < 1 and np.abs(y).max() < 1
        assert max(np.abs(x).max(), np.abs(y).max()) > 0.85
        assert abs(0.5 * (x.max() + x.min())) < 0.05
        assert abs(0.5 * (y.max() + y.min())) < 0.05

    def test_camera_axes_are_the_images(self):
        """Seen from -y, the image's right is +x and its up is +z."""
        from toolkit.viewer import layout

        right, up = layout.camera_axes(np.array([0.0, -1.0, 0.0]))
        np.testing.assert_allclose(right, [1, 0, 0], atol=1e-12)
        np.testing.assert_allclose(up, [0, 0, 1], atol=1e-12)

    def test_complete_circle_from_an_arc(self):
        """A 100° arc of a tilted circle gives the whole circle, from the arc's
        first point; a path that is not a circle gives None."""
        from toolkit.viewer import layout

        u = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
        w = np.array([0.0, 0.0, 1.0])
        center, radius = np.array([0.4, 0.3, 0.5]), 0.12
        angle = np.linspace(0.3, 0.3 + np.radians(100), 60)[:, None]
        arc = center + radius * (np.cos(angle) * u + np.sin(angle) * w)
        full = layout.complete_circle(arc)
        assert full is not None
        np.testing.assert_allclose(np.linalg.norm(full - center, axis=1), radius)
        np.testing.assert_allclose(full[0], arc[0], atol=1e-9)
        np.testing.assert_allclose(full[-1], arc[0], atol=1e-9)
        turn = np.unwrap(np.arctan2((full - center) @ w, (full - center) @ u))
        assert abs(abs(turn[-1] - turn[0]) - 2 * np.pi) < 1e-9
        line = np.column_stack([np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)])
        assert layout.complete_circle(line) is None
        ellipse = center + np.cos(angle) * 0.2 * u + np.sin(angle) * 0.1 * w
        assert layout.complete_circle(ellipse) is None

    def test_scene_shows_the_whole_desired_circle(self, short_runs):
        """A half-second run (a fraction of a lap) still draws its whole
        desired circle, and the scene is moved so that its centre is meshcat's
        fixed orbit target."""
        import umsgpack

        scene = build_scene(short_runs)
        commands = {
            (kind, path): umsgpack.unpackb(packed)
            for kind, path, packed in scene.recorder.commands()
        }
        dashed = commands[("set_object", "/meshcat/smc/desired")]["object"]
        packed = dashed["geometries"][0]["data"]["attributes"]["position"]["array"]
        points = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
        _, desired = short_runs["smc"]
        center = np.array([0.3, 0.0, 0.3])
        radii = np.linalg.norm(points - center, axis=1)
        np.testing.assert_allclose(radii, 0.1, atol=1e-5)
        angles = np.arctan2(points[:, 2] - 0.3, points[:, 0] - 0.3)
        assert np.ptp(angles) > 1.9 * np.pi  # all the way round

        def translation(path):
            matrix = np.array(commands[("set_transform", path)]["matrix"])
            return matrix.reshape(4, 4).T[:3, 3]  # column-major

        # Scene.offsets are world translations: the shift and the arm's root.
        world = translation("/meshcat") + translation("/meshcat/smc")
        np.testing.assert_allclose(world, scene.offsets["smc"], atol=1e-6)
        assert np.linalg.norm(translation("/meshcat")) > 0.05


def _start_live(tmp_path, duration="0.2"):
    """Run the example in live mode with a terminal as stdin."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, str(EXAMPLE), "--ctrl", "ppsmc", "--duration", duration],
        stdin=slave,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
    )
    os.close(slave)
    deadline = time.monotonic() + 60
    while not meshcat_servers(proc.pid):
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the viewer did not start"
        time.sleep(0.1)
    line = b""
    while b"Press Enter" not in line:  # the viewer is up and waiting
        line = proc.stdout.readline()
        assert line, proc.stderr.read().decode()
    return proc, master, meshcat_servers(proc.pid)[0]


def _gone(pid, timeout=10.0):
    deadline = time.monotonic() + timeout
    while pid in meshcat_servers() and time.monotonic() < deadline:
        time.sleep(0.05)
    return pid not in meshcat_servers()


def test_bad_viewer_host_fails_before_simulating():
    """--viewer-host 8.8.8.8 exits with status 2 and one line, at once."""
    start = time.monotonic()
    proc = subprocess.run(
        [sys.executable, str(EXAMPLE), "--viewer-host", "8.8.8.8"],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "8.8.8.8" in proc.stderr and "Circle tracking" not in proc.stdout
    assert time.monotonic() - start < 30


@pytest.mark.slow
class TestLifecycle:
    @pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
    def test_signal_stops_server(self, tmp_path, sig):
        """SIGTERM or Ctrl+C during live mode leaves no server process."""
        proc, master, server = _start_live(tmp_path)
        proc.send_signal(sig)
        proc.wait(timeout=20)
        os.close(master)
        assert _gone(server)
        assert b"Traceback" not in proc.stderr.read()

    def test_enter_stops_server(self, tmp_path):
        """Pressing Enter ends live mode with status 0 and no server left."""
        proc, master, server = _start_live(tmp_path)
        os.write(master, b"\n")
        assert proc.wait(timeout=20) == 0
        os.close(master)
        assert _gone(server)

    def test_kill_stops_server(self, tmp_path):
        """Even SIGKILL of the example takes the server down (parent-death signal)."""
        proc, master, server = _start_live(tmp_path)
        proc.kill()
        proc.wait(timeout=20)
        os.close(master)
        assert _gone(server)

    def test_no_terminal_no_wait(self, tmp_path):
        """With stdin not a terminal, live mode shows and returns by itself."""
        tag = uuid.uuid4().hex
        proc = subprocess.run(
            [sys.executable, str(EXAMPLE), "--duration", "0.2"],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "SMC_TEST_TAG": tag},
        )
        assert proc.returncode == 0, proc.stderr
        assert "meshcat viewer: http://127.0.0.1:" in proc.stdout
        assert "not waiting" in proc.stdout and "--html" in proc.stdout
        assert not meshcat_servers(tag=tag)  # only what this test started

    def test_html_without_viewer(self, tmp_path):
        """--no-viewer --html writes the replay and starts no live viewer."""
        out = tmp_path / "replay.html"
        tag = uuid.uuid4().hex
        proc = subprocess.run(
            [
                sys.executable,
                str(EXAMPLE),
                "--duration",
                "0.2",
                "--no-viewer",
                "--html",
                str(out),
            ],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "SMC_TEST_TAG": tag},
        )
        assert proc.returncode == 0, proc.stderr
        assert "meshcat viewer:" not in proc.stdout
        assert out.stat().st_size > 100_000
        assert not meshcat_servers(tag=tag)  # only what this test started


def test_no_server_leak_at_module_end():
    """No test of this module left a server of its own running."""
    assert not meshcat_servers(os.getpid()), meshcat_servers(os.getpid())


def test_arm_colours_come_from_the_descriptions():
    """Each arm is tinted in its law's description colour (the plots' colour),
    aliases included, and an unknown name gets a spare colour, not an error."""
    from toolkit.control import CONTROLLERS, describe
    from toolkit.viewer.scene import arm_color

    for name, cls in CONTROLLERS.items():
        assert arm_color(name) == cls.description().rgb
    assert arm_color("NFTSMC") == CONTROLLERS["ntsmc"].description().rgb
    spare = arm_color("my_law")
    assert spare == describe("my_law").rgb and all(0 <= c <= 1 for c in spare)
