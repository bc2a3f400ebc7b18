"""Meshcat viewer of circle-tracking runs (the only module importing meshcat).

:class:`ArmViewer` starts its own meshcat server bound to loopback (see
:mod:`toolkit.meshcat_server`), loads each run's robot with Pinocchio's
``MeshcatVisualizer``, draws the desired circle, the path the end effector
took and a moving target point, and bakes the run into a meshcat animation the
browser can play, pause and scrub. Several runs are shown side by side, one
colour per controller, each with a label. ``static_html()`` gives one
self-contained file of the scene and its animation.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import logging
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence

import numpy as np

try:
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    import zmq
    from meshcat.animation import Animation
except ImportError as err:  # pragma: no cover - meshcat is a dependency
    raise ImportError("the viewer needs meshcat: pip install meshcat") from err

import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from .exceptions import ToolkitError
from .model import PinocchioModel
from .simulation import SimulationResult

logger = logging.getLogger(__name__)

#: Colour of each controller (RGB in [0, 1]), as in the plots.
COLORS = {
    "smc": (0.12, 0.47, 0.71),
    "ftsmc": (0.17, 0.63, 0.17),
    "ppsmc": (0.84, 0.15, 0.16),
}
_OTHER_COLORS = [(0.58, 0.40, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76)]
LOOPBACK = "127.0.0.1"
_SERVER_START_TIMEOUT = 20.0  # [s]


class ViewerError(ToolkitError):
    """The meshcat server could not be started or reached."""


def _hex(rgb: Sequence[float]) -> int:
    r, g, b = (int(round(255 * c)) for c in rgb[:3])
    return (r << 16) + (g << 8) + b


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Ask Linux to SIGTERM this process when its parent dies."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except OSError:
        pass


def start_server(host: str = LOOPBACK) -> tuple[subprocess.Popen, str, str]:
    """Start ``toolkit.meshcat_server`` and return (process, zmq_url, web_url).

    The server dies with this process (PR_SET_PDEATHSIG on Linux) and is
    killed by :func:`stop_server`; a busy port moves to the next one, so use
    the URLs returned.

    Raises:
        ViewerError: if the server does not report its URLs in time.
    """
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "toolkit.meshcat_server", "--host", host],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
    )
    urls: dict[str, str] = {}
    text = ""
    deadline = time.monotonic() + _SERVER_START_TIMEOUT
    fd = proc.stdout.fileno()
    while len(urls) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            stop_server(proc)
            err = proc.stderr.read().decode(errors="replace").strip()
            raise ViewerError(f"the meshcat server did not start: {err[-500:]}")
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            text += os.read(fd, 4096).decode(errors="replace")
            for line in text.splitlines():
                key, _, value = line.strip().partition("=")
                if key in ("zmq_url", "web_url") and value:
                    urls[key] = value
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen | None) -> None:
    """Kill the server process and reap it (idempotent)."""
    if proc is not None and proc.poll() is None:
        proc.kill()
    if proc is not None:
        proc.wait()


def _legend_texture(text: str, rgb: Sequence[float]) -> mg.ImageTexture:
    """A PNG label drawn with matplotlib, as a meshcat texture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(2.0, 0.5), dpi=100)
    fig.patch.set_facecolor("white")
    fig.text(
        0.5,
        0.5,
        text,
        color=rgb,
        fontsize=26,
        fontweight="bold",
        ha="center",
        va="center",
    )
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", facecolor="white")
    plt.close(fig)
    return mg.ImageTexture(image=mg.PngImage(buffer.getvalue()))


class ArmViewer:
    """A meshcat scene with one or more animated arms.

    Args:
        host: Interface the web server listens on. Anything but loopback
            exposes the viewer to the network (a warning is logged).
    """

    def __init__(self, host: str = LOOPBACK):
        """Start a private meshcat server and connect to it."""
        if host not in (LOOPBACK, "localhost", "::1"):
            logger.warning(
                "the meshcat viewer listens on %s: anyone who can reach this "
                "address can see it",
                host,
            )
        self._proc, zmq_url, self.url = start_server(host)
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception:
            stop_server(self._proc)
            raise
        self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, 20000)  # never hang
        self._arms: list[tuple[str, MeshcatVisualizer, SimulationResult]] = []
        self.animation: Animation | None = None
        self.vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.vis["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])

    @property
    def server_pid(self) -> int:
        """Process id of the meshcat server."""
        return self._proc.pid

    def close(self) -> None:
        """Stop the server; meshcat 0.3.2's Visualizer.close() is broken."""
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        stop_server(self._proc)

    def __enter__(self) -> ArmViewer:
        """Use as a context manager that always stops the server."""
        return self

    def __exit__(self, *exc) -> None:
        """Stop the server."""
        self.close()

    # Scene ----------------------------------------------------------------
    def add_run(
        self,
        name: str,
        model: PinocchioModel,
        result: SimulationResult,
        offset: Sequence[float] = (0.0, 0.0, 0.0),
        color: Sequence[float] | None = None,
        facing: Sequence[float] = (0.0, -1.0, 0.0),
    ) -> None:
        """Add one arm with its desired circle, actual path and label.

        Args:
            name: Scene node name and label (the controller's name).
            model: Robot model (its URDF gives the visual geometry).
            result: Run to animate; needs ``ee_position``/``ee_desired``.
            offset: World translation of this arm's copy [m], shape (3,).
            color: RGB in [0, 1]; default by controller name.
            facing: Horizontal direction toward the camera, for the label.
        """
        rgb = tuple(color or COLORS.get(name) or _OTHER_COLORS[len(self._arms) % 3])
        offset = np.asarray(offset, dtype=float)
        visual = model.visual_model()
        viz = MeshcatVisualizer(model.model, visual, visual)
        viz.initViewer(viewer=self.vis)
        try:
            viz.loadViewerModel(rootNodeName=name, visual_color=[*rgb, 1.0])
        except TypeError:  # Pinocchio < 3.4 has only ``color``
            viz.loadViewerModel(rootNodeName=name, color=[*rgb, 1.0])
        root = self.vis[name]
        root.set_transform(mtf.translation_matrix(offset))
        viz.display(result.q[0])
        if result.ee_desired is not None:
            self._line(root["desired_circle"], result.ee_desired, 0x222222)
        if result.ee_position is not None:
            self._line(root["end_effector_path"], result.ee_position, _hex(rgb))
            root["target"].set_object(
                mg.Sphere(0.008), mg.MeshLambertMaterial(color=0x111111)
            )
            root["end_effector"].set_object(
                mg.Sphere(0.02), mg.MeshLambertMaterial(color=_hex(rgb))
            )
        path = (
            result.ee_desired if result.ee_desired is not None else result.ee_position
        )
        anchor = path.mean(axis=0) if path is not None else np.zeros(3)
        top = path[:, 2].max() if path is not None else 0.5
        # Above the robot too: its geometry origins at the start, plus margin.
        origins = [m.translation[2] for m in viz.visual_data.oMg]
        top = max([top, *origins]) + 0.05
        label = root["label"]
        label.set_object(
            mg.Box([0.2, 0.001, 0.05]),
            mg.MeshBasicMaterial(map=_legend_texture(name.upper(), rgb)),
        )
        # Turn the label's -y face toward the camera.
        yaw = np.arctan2(facing[0], -facing[1])
        label.set_transform(
            mtf.translation_matrix([0.5 * anchor[0], 0.5 * anchor[1], top + 0.1])
            @ mtf.rotation_matrix(yaw, [0.0, 0.0, 1.0])
        )
        self._arms.append((name, viz, result))

    @staticmethod
    def _line(node, points: np.ndarray, color: int) -> None:
        node.set_object(
            mg.Line(
                mg.PointsGeometry(np.asarray(points, dtype=np.float32).T),
                mg.LineBasicMaterial(color=color, linewidth=2),
            )
        )

    def frame_camera(
        self, direction: Sequence[float], distance: float, elevation: float = 0.15
    ) -> None:
        """Look at the scene origin from ``distance`` metres along ``direction``.

        meshcat's orbit controls always target the origin, so
        :func:`show_runs` centres the scene there instead of moving the
        camera's target. ``elevation`` raises the eye by that fraction of the
        distance, so the floor grid is not seen edge-on.
        """
        eye = distance * (np.asarray(direction, dtype=float) + [0.0, 0.0, elevation])
        # The "rotated" node is three.js's y-up frame: (x, z, -y) of the world.
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(eye[0]), float(eye[2]), float(-eye[1])]
        )

    def animate(self, fps: float = 30.0, play: bool = True) -> None:
        """Bake every added run into one animation at real speed."""
        animation = Animation(default_framerate=fps)
        duration = max((r.t[-1] for _, _, r in self._arms), default=0.0)
        for i in range(int(np.floor(duration * fps)) + 1):
            t = i / fps
            with animation.at_frame(self.vis, i) as frame:
                for name, viz, result in self._arms:
                    k = min(int(round(t / result.dt)), len(result.t) - 1)
                    pin.forwardKinematics(viz.model, viz.data, result.q[k])
                    pin.updateGeometryPlacements(
                        viz.model, viz.data, viz.visual_model, viz.visual_data
                    )
                    for g, geom in enumerate(viz.visual_model.geometryObjects):
                        node = viz.getViewerNodeName(geom, pin.GeometryType.VISUAL)
                        transform = applyScalingOnHomegeneousTransform(
                            viz.visual_data.oMg[g].homogeneous, geom.meshScale
                        )
                        frame[node].set_transform(transform)
                    if result.ee_desired is not None:
                        frame[f"{name}/target"].set_transform(
                            mtf.translation_matrix(result.ee_desired[k])
                        )
                    if result.ee_position is not None:
                        frame[f"{name}/end_effector"].set_transform(
                            mtf.translation_matrix(result.ee_position[k])
                        )
        self.animation = animation
        self.vis.set_animation(animation, play=play, repetitions=1)
        self.vis["/ready"].set_object(mg.Sphere(1e-4), mg.MeshBasicMaterial(opacity=0))

    def static_html(self) -> str:
        """One self-contained HTML file of the scene and its animation."""
        return self.vis.static_html()


def viewing_axes(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(toward camera, side) unit vectors for a path lying in a plane.

    The camera looks along the plane's normal: from in front of the robot
    (the side away from the base at the origin) when the plane faces the
    base, from -y when the base lies in the plane (the planar arm). Several
    arms are spread along ``side``, horizontal and in the plane.
    """
    center = path.mean(axis=0)
    normal = np.linalg.svd(path - center)[2][2]
    if abs(normal @ center) > 0.3 * np.linalg.norm(center):
        normal = normal if normal @ center > 0 else -normal
    elif normal[1] > 0 or (normal[1] == 0 and normal[0] < 0):
        normal = -normal
    side = np.cross([0.0, 0.0, 1.0], normal)
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    if side @ [1.0, 1.0, 0.0] < 0:
        side = -side
    return normal, side


def show_runs(
    runs: Mapping[str, tuple[PinocchioModel, SimulationResult]],
    host: str = LOOPBACK,
) -> ArmViewer:
    """Viewer with every run side by side, camera framed, animation baked."""
    viewer = ArmViewer(host)
    try:
        first = next(iter(runs.values()))[1]
        points = np.vstack([first.ee_position, first.ee_desired, np.zeros((1, 3))])
        reach = float(np.max(np.linalg.norm(points, axis=1)))
        spacing = max(0.6, 1.6 * reach)
        toward_camera, side = viewing_axes(first.ee_desired)
        # Centre the scene on the origin (see ArmViewer.frame_camera).
        center = 0.5 * (points.min(axis=0) + points.max(axis=0))
        count = len(runs)
        for i, (name, (model, result)) in enumerate(runs.items()):
            shift = (i - (count - 1) / 2) * spacing * side
            viewer.add_run(
                name, model, result, offset=shift - center, facing=toward_camera
            )
        viewer.vis["/Grid"].set_transform(mtf.translation_matrix(-center))
        viewer.vis["/Axes"].set_property("visible", False)
        width = spacing * (count - 1) + 2 * reach
        viewer.frame_camera(toward_camera, distance=0.5 * width + 0.3)
        viewer.animate()
    except Exception:
        viewer.close()
        raise
    return viewer


def wait_for_user() -> None:
    """Serve until Enter or Ctrl+C when stdin is a terminal, else return."""
    if not (sys.stdin is not None and os.isatty(sys.stdin.fileno())):
        return
    print("Press Enter (or Ctrl+C) to stop the viewer.", flush=True)
    with contextlib.suppress(KeyboardInterrupt, EOFError):
        sys.stdin.readline()


def present(
    runs: Mapping[str, tuple[PinocchioModel, SimulationResult]],
    live: bool = True,
    html: str | os.PathLike | None = None,
    host: str = LOOPBACK,
) -> None:
    """Show runs live (until Enter/Ctrl+C on a terminal) and/or export HTML.

    The server is stopped before returning, whatever happens.
    """
    viewer = show_runs(runs, host)
    try:
        if html is not None:
            with open(html, "w", encoding="utf-8") as file:
                file.write(viewer.static_html())
            print(f"wrote {html}")
        if live:
            print(f"meshcat viewer: {viewer.url}", flush=True)
            wait_for_user()
    finally:
        viewer.close()
