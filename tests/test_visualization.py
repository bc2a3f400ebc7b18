import os
import pty
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from toolkit.scenario import make_controller, run
from toolkit.visualization import ArmViewer, show_runs

from viewer_utils import listening_addresses, meshcat_servers

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "circle_tracking.py"


def port_of(url: str) -> int:
    return int(url.split(":")[2].split("/")[0])


@pytest.fixture(scope="module")
def short_runs(model, scenario, reference):
    ref = reference.head(501)
    return {
        name: (model, run(model, make_controller(name, model), scenario, ref).result)
        for name in ("smc", "ppsmc")
    }


class TestServer:
    def test_listens_on_loopback_only(self):
        """The web and ZMQ servers listen on 127.0.0.1 and nowhere else."""
        with ArmViewer() as viewer:
            web = port_of(viewer.url)
            zmq_port = int(viewer.vis.window.zmq_url.rsplit(":", 1)[1])
            for port in (web, zmq_port):
                addresses = listening_addresses(port)
                assert addresses == ["127.0.0.1"], (port, addresses)

    def test_close_stops_the_server(self):
        """close() leaves no server process behind."""
        viewer = ArmViewer()
        pid = viewer.server_pid
        assert pid in meshcat_servers()
        viewer.close()
        assert pid not in meshcat_servers()

    def test_busy_port_moves(self):
        """With the default port taken, the viewer serves on the URL it reports."""
        blocker = socket.socket()
        blocker.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            blocker.bind(("127.0.0.1", 7000))
            blocker.listen()
        except OSError:
            pass  # already busy: the same situation
        try:
            with ArmViewer() as viewer:
                assert port_of(viewer.url) != 7000
                with urllib.request.urlopen(viewer.url, timeout=10) as response:
                    assert response.status == 200
                    assert b"meshcat" in response.read().lower()
        finally:
            blocker.close()


class TestScene:
    def test_static_html_is_self_contained(self, short_runs):
        """The HTML replay carries the scene and animation, with no external URL."""
        viewer = show_runs(short_runs)
        try:
            html = viewer.static_html()
        finally:
            viewer.close()
        assert "<html" in html.lower()
        assert 'src="http' not in html and "src='http" not in html
        assert "animation" in html.lower()
        assert len(html) > 100_000

    def test_animation_at_real_speed(self, short_runs):
        """The baked animation has 30 frames per simulated second and moves
        each arm's target point along its desired path."""
        viewer = show_runs(short_runs)
        try:
            clips = viewer.animation.clips
        finally:
            viewer.close()
        result = short_runs["ppsmc"][1]
        target = next(
            c for path, c in clips.items() if path.lower().endswith("ppsmc/target")
        )
        assert target.fps == 30
        track = target.tracks["position"]
        assert track.frames == list(range(16))  # 0.5 s at 30 fps, both ends
        offset = np.asarray(track.values[0]) - result.ee_desired[0]
        for frame, value in zip(track.frames, track.values):
            k = round(frame / 30 / result.dt)
            np.testing.assert_allclose(
                np.asarray(value) - offset, result.ee_desired[k], atol=1e-6
            )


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
        proc = subprocess.run(
            [sys.executable, str(EXAMPLE), "--duration", "0.2"],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        assert "meshcat viewer: http://127.0.0.1:" in proc.stdout
        assert not meshcat_servers()

    def test_html_without_viewer(self, tmp_path):
        """--no-viewer --html writes the replay and starts no live viewer."""
        out = tmp_path / "replay.html"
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
        )
        assert proc.returncode == 0, proc.stderr
        assert "meshcat viewer:" not in proc.stdout
        assert out.stat().st_size > 100_000
        assert not meshcat_servers()


def test_no_server_leak_at_module_end():
    """No test of this module left a server running."""
    assert not meshcat_servers(), meshcat_servers()
