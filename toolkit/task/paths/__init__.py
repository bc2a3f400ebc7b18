"""What the tool follows: Cartesian paths, joint paths, their files, their placement.

One contract (:class:`~toolkit.task.paths.base.CartesianPath`, and the narrow
:class:`~toolkit.task.paths.base.PlanarPath` where a plane is needed), one
module per kind, the CSV readers (:mod:`~toolkit.task.paths.files`) and the
one placement rule (:mod:`~toolkit.task.paths.placement`).
"""

from .base import (
    PATH_KINDS,
    CartesianPath,
    PlanarPath,
    path_from_spec,
    plane_of,
    register_path,
)
from .circle import Circle
from .files import read_joint_trajectory, read_waypoints
from .joints import JointPath
from .lemniscate import Lemniscate
from .line import Line
from .placement import (
    PLACED_KINDS,
    Placement,
    paper_placement,
    path_plane,
    place_circle,
    place_lemniscate,
    place_line,
    placed_from,
    placed_like,
    placed_path,
    placement,
    placement_for,
    placement_of,
)
from .waypoints import Waypoints

__all__ = [
    "PATH_KINDS",
    "PLACED_KINDS",
    "CartesianPath",
    "Circle",
    "JointPath",
    "Lemniscate",
    "Line",
    "Placement",
    "PlanarPath",
    "Waypoints",
    "paper_placement",
    "path_from_spec",
    "path_plane",
    "place_circle",
    "place_lemniscate",
    "place_line",
    "placed_from",
    "placed_like",
    "placed_path",
    "placement",
    "placement_for",
    "placement_of",
    "plane_of",
    "read_joint_trajectory",
    "read_waypoints",
    "register_path",
]
