"""What the command line asks of the viewer: checks, an HTML file, a live page.

None of these print, read stdin or install signal handlers: the program that
calls them does that (print :attr:`LiveViewer.url`, wait, then close).
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType
from typing import Any

from ..exceptions import ToolkitError, ViewerError
from ..outputs import atomic_open
from ..robot.model import PinocchioModel
from .geometry import meshcat_geometry
from .scene import Arms, Scene, build_scene
from .server import LOOPBACK, check_host, start_server, stop_server

_ZMQ_TIMEOUT = 20000  # [ms] never hang on a dead server


def check_visuals(model: PinocchioModel) -> None:
    """Load and convert the model's visual geometry, to fail before simulating.

    Raises:
        URDFLoadError: the URDF's meshes cannot be found or read.
        ViewerError: a geometry object cannot be drawn.
    """
    visual = model.visual_model()
    for geometry_object in visual.geometryObjects:
        meshcat_geometry(geometry_object)


def write_html(
    arms: Arms, path: str | os.PathLike[str], playback_speed: float = 1.0
) -> Path:
    """Write the standalone replay of ``arms`` to ``path``, atomically.

    The page is written to a temporary file in the same folder and renamed
    over ``path``, so a failure never leaves half a file. No server runs.

    Args:
        arms: Controller name -> (model, result), see :func:`build_scene`.
        path: Output file.
        playback_speed: Simulated seconds per second of playback.

    Returns:
        The path written.

    Raises:
        ViewerError: the folder cannot be written.
    """
    target = Path(path)
    html = build_scene(arms, playback_speed).recorder.static_html()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_open(target, "w") as file:
            file.write(html)
    except OSError as err:
        raise ViewerError(f"cannot write {target}: {err.strerror or err}") from err
    return target


class LiveViewer:
    """A running meshcat server showing a scene; close() stops it.

    Attributes:
        url: Web address of the page (the port moves if 7000 is busy).
        scene: The scene shown.
    """

    def __init__(self, scene: Scene, host: str = LOOPBACK):
        """Start a private server on ``host`` and send it ``scene``."""
        import zmq

        self.scene = scene
        self._proc, zmq_url, self.url = start_server(host)
        self._context: Any = None
        self._socket: Any = None
        try:
            self._context = zmq.Context()
            self._socket = self._context.socket(zmq.REQ)
            self._socket.setsockopt(zmq.RCVTIMEO, _ZMQ_TIMEOUT)
            self._socket.setsockopt(zmq.SNDTIMEO, _ZMQ_TIMEOUT)
            self._socket.setsockopt(zmq.LINGER, 0)
            self._socket.connect(zmq_url)
            scene.recorder.replay(self._socket)
        except Exception as err:
            self.close()
            if isinstance(err, ToolkitError):
                raise
            raise ViewerError(f"cannot send the scene to the viewer: {err}") from err

    @property
    def server_pid(self) -> int:
        """Process id of the meshcat server."""
        return self._proc.pid

    @property
    def zmq_url(self) -> str:
        """The server's ZMQ address (127.0.0.1)."""
        return str(self._socket.getsockopt_string(__import__("zmq").LAST_ENDPOINT))

    def close(self) -> None:
        """Stop the server (idempotent)."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._context is not None:
            self._context.term()
            self._context = None
        stop_server(self._proc)

    def __enter__(self) -> LiveViewer:
        """Use as a context manager that always stops the server."""
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        """Stop the server."""
        self.close()


def open_live(
    arms: Arms, host: str = LOOPBACK, playback_speed: float = 1.0
) -> LiveViewer:
    """Start a meshcat server on ``host`` and show ``arms``, animated.

    A host other than loopback exposes the viewer to whoever can reach it;
    the caller should say so (this function does not print).

    Args:
        arms: Controller name -> (model, result), see :func:`build_scene`.
        host: Interface the web server listens on (checked by check_host).
        playback_speed: Simulated seconds per second of playback.

    Returns:
        The running viewer; use it in a ``with`` block or close() it.

    Raises:
        ViewerError: bad host, or the server cannot start.
    """
    check_host(host)
    scene = build_scene(arms, playback_speed)
    return LiveViewer(scene, host)
