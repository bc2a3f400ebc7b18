"""An arm's visual geometry as meshcat objects, and where each one goes.

Meshes are sent as the triangles Pinocchio itself loaded (the coal BVH of
each geometry object, already scaled by its ``meshScale``), with vertex
normals, so the browser draws exactly what ``pin.updateGeometryPlacements``
places and each arm can be tinted in one colour. Primitives (boxes,
cylinders, spheres) use Pinocchio's own meshcat conversion.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from pinocchio.visualize.meshcat_visualizer import loadPrimitive

try:
    import coal
except ImportError:  # pragma: no cover - pin >= 3 ships coal
    coal = None

from ..exceptions import ViewerError

#: msgpack extension codes of the typed arrays meshcat's viewer unpacks.
_EXT_CODES = {
    np.dtype(np.int8): ("Int8Array", 0x11),
    np.dtype(np.uint16): ("Uint16Array", 0x14),
    np.dtype(np.uint32): ("Uint32Array", 0x16),
    np.dtype(np.float32): ("Float32Array", 0x17),
}


def _pack(array: np.ndarray, normalized: bool = False) -> dict[str, Any]:
    """A typed buffer attribute of shape (count, item_size)."""
    typename, code = _EXT_CODES[array.dtype]
    return {
        "itemSize": int(array.shape[1]),
        "type": typename,
        "array": umsgpack.Ext(code, np.ascontiguousarray(array).tobytes()),
        "normalized": normalized,
    }


class ShadedMesh(mg.Geometry):
    """Triangles with per-vertex normals, compactly encoded.

    Args:
        vertices: Vertex positions [m], shape (n, 3).
        faces: Vertex indices of each triangle, shape (m, 3).
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        super().__init__()
        self.vertices = np.asarray(vertices, dtype=np.float32)
        index_type = np.uint16 if len(self.vertices) <= 65535 else np.uint32
        self.faces = np.asarray(faces).astype(index_type)
        self.normals = vertex_normals(self.vertices, self.faces)

    def lower(self, object_data: Any) -> dict[str, Any]:
        """The three.js BufferGeometry JSON."""
        normals = np.round(self.normals * 127).astype(np.int8)
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {
                "attributes": {
                    "position": _pack(self.vertices),
                    "normal": _pack(normals, normalized=True),
                },
                "index": _pack(self.faces.reshape(-1, 1)),
            },
        }


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals, shape (n, 3)."""
    corners = vertices[faces.astype(np.int64)]  # (m, 3, 3)
    face_normals = np.cross(
        corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    )
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k].astype(np.int64), face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def _bvh_triangles(geometry: Any) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.asarray(geometry.vertices(), dtype=np.float32)
    faces = np.array(
        [
            [t[0], t[1], t[2]]
            for t in map(geometry.tri_indices, range(geometry.num_tris))
        ],
        dtype=np.int64,
    ).reshape(-1, 3)
    return vertices, faces


def meshcat_geometry(geometry_object: pin.GeometryObject) -> Any:
    """The meshcat geometry of one Pinocchio geometry object.

    Raises:
        ViewerError: the object is neither a loaded mesh nor a primitive.
    """
    shape = geometry_object.geometry
    if coal is not None and isinstance(shape, coal.BVHModelBase):
        if shape.num_tris == 0:
            raise ViewerError(f"mesh of '{geometry_object.name}' has no triangles")
        return ShadedMesh(*_bvh_triangles(shape))
    if coal is not None and isinstance(shape, coal.ShapeBase):
        primitive = loadPrimitive(geometry_object)
        if primitive is not None:
            return primitive
    raise ViewerError(
        f"cannot draw geometry '{geometry_object.name}' ({type(shape).__name__})"
    )


def arm_geometries(visual_model: pin.GeometryModel) -> list[tuple[str, Any]]:
    """(node name, meshcat geometry) of every geometry object, in order.

    Meshes shared by several objects (the Panda's two fingers) are converted
    once.
    """
    cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    geometries = []
    for geometry_object in visual_model.geometryObjects:
        path = geometry_object.meshPath
        shape = geometry_object.geometry
        if path and coal is not None and isinstance(shape, coal.BVHModelBase):
            key = f"{path}|{np.asarray(geometry_object.meshScale).tolist()}"
            if key not in cache:
                cache[key] = _bvh_triangles(shape)
            geometry: Any = ShadedMesh(*cache[key])
        else:
            geometry = meshcat_geometry(geometry_object)
        geometries.append((node_name(geometry_object), geometry))
    return geometries


def node_name(geometry_object: pin.GeometryObject) -> str:
    """Scene node of a geometry object, below its arm's node."""
    return "visuals/" + geometry_object.name.replace("/", "_")


class VisualRobot(Protocol):
    """What the viewer needs of a robot model: its visuals and their placements."""

    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry of the robot."""

    def visual_placements(
        self, visual: pin.GeometryModel, qs: np.ndarray
    ) -> list[list[np.ndarray]]:
        """Per configuration of ``qs`` (K, nq), one (4, 4) transform per object."""


def shade(rgb: Sequence[float], factor: float) -> int:
    """``rgb`` (in [0, 1]) scaled by ``factor`` toward black (<1) or white (>1)."""
    base = np.asarray(rgb[:3], dtype=float)
    if factor <= 1.0:
        mixed = base * factor
    else:
        mixed = base + (1.0 - base) * (factor - 1.0)
    r, g, b = (int(round(255 * c)) for c in np.clip(mixed, 0.0, 1.0))
    return (r << 16) + (g << 8) + b
