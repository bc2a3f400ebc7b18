"""Meshcat viewer of circle-tracking runs (the only package importing meshcat).

The command-line program calls, in order: :func:`check_host` and
:func:`check_visuals` before simulating, then :func:`write_html` for a
standalone replay and/or :func:`open_live` for a live page, prints
``viewer.url`` and waits as it sees fit, and closes the viewer.
"""

from __future__ import annotations

try:
    import meshcat  # noqa: F401
except ImportError as err:  # pragma: no cover - meshcat is a dependency
    raise ImportError("the viewer needs meshcat: pip install meshcat") from err

from ..exceptions import ViewerError
from .layout import viewing_axes
from .output import LiveViewer, check_visuals, open_live, write_html
from .scene import COLORS, Scene, build_scene
from .server import LOOPBACK, check_host, start_server, stop_server

__all__ = [
    "COLORS",
    "LOOPBACK",
    "LiveViewer",
    "Scene",
    "ViewerError",
    "build_scene",
    "check_host",
    "check_visuals",
    "open_live",
    "start_server",
    "stop_server",
    "viewing_axes",
    "write_html",
]
