"""A meshcat window that records the scene instead of sending it.

The scene is built once into a :class:`SceneRecorder`, exactly as meshcat's
server keeps it (one tree node per path, the last object, transform and
animation of each, every property). The recording then becomes a standalone
HTML file without any server (:meth:`SceneRecorder.static_html`, the same
page as meshcat's ``static_html()``), or is replayed to a live server
(:meth:`SceneRecorder.replay`).
"""

from __future__ import annotations

import base64
import os
from collections.abc import Iterator
from typing import Any

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

_VIEWER_JS = os.path.join(os.path.dirname(meshcat.__file__), "viewer", "dist")

#: One recorded command: (type, path, msgpack payload).
Command = tuple[str, str, bytes]


class SceneRecorder:
    """Stands in for ``meshcat.visualizer.ViewerWindow`` and records.

    Use as ``meshcat.Visualizer(window=SceneRecorder())``.
    """

    def __init__(self) -> None:
        self.tree: Any = SceneTree()

    def send(self, command: Any) -> None:
        """Record a meshcat command (what the server does on ``send``)."""
        data = command.lower()
        kind, path = data["type"], data["path"]
        packed = umsgpack.packb(data)
        node = find_node(self.tree, [p for p in path.split("/") if p])
        if kind == "set_object":
            node.object = (kind, path, packed)
            node.properties = []
        elif kind == "set_transform":
            node.transform = (kind, path, packed)
        elif kind == "set_property":
            node.properties.append((kind, path, packed))
        elif kind == "set_animation":
            node.animation = (kind, path, packed)
        else:
            raise ValueError(f"SceneRecorder cannot record '{kind}'")

    def commands(self) -> Iterator[Command]:
        """The scene as commands, in meshcat's replay order."""
        for node in walk(self.tree):
            if node.object is not None:
                yield node.object
            yield from node.properties
            if node.transform is not None:
                yield node.transform
            if node.animation is not None:
                yield node.animation

    def static_html(self) -> str:
        """The standalone page: meshcat's JavaScript and the scene, inlined."""
        with open(os.path.join(_VIEWER_JS, "main.min.js"), encoding="utf-8") as f:
            script = f.read()
        calls = "".join(
            'fetch("data:application/octet-binary;base64,'
            + base64.b64encode(packed).decode("ascii")
            + '").then(r => r.arrayBuffer())'
            + ".then(b => viewer.handle_command_bytearray(new Uint8Array(b)));\n"
            for _, _, packed in self.commands()
        )
        return (
            "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8>"
            "<title>MeshCat</title>\n"
            "<style>body {margin: 0;} #meshcat-pane {width: 100vw; "
            "height: 100vh; overflow: hidden;}</style></head>\n<body>\n"
            '<div id="meshcat-pane"></div>\n<script>\n'
            + script
            + "\n</script>\n<script>\n"
            "var viewer = new MeshCat.Viewer("
            'document.getElementById("meshcat-pane"));\n'
            + calls
            + "</script>\n</body>\n</html>\n"
        )

    def replay(self, zmq_socket: Any) -> None:
        """Send the recorded scene to a meshcat server's ZMQ socket."""
        for kind, path, packed in self.commands():
            zmq_socket.send_multipart([kind.encode(), path.encode(), packed])
            zmq_socket.recv()
