"""What the task is: the paths (:mod:`.paths`) and the IK (:mod:`.ik`).

The names of both subpackages are re-exported here (``toolkit.task.Circle``,
``toolkit.task.track_path``, ...): import them from ``toolkit.task``.
"""

from .ik import (
    PathIKSettings,
    StreamingReference,
    StreamingSettings,
    check_reach,
    solve_pose_ik,
    solve_position_ik,
    track_circle,
    track_path,
)
from .online import OnlineCircleIK
from .paths import (
    PATH_KINDS,
    CartesianPath,
    Circle,
    JointPath,
    Lemniscate,
    Line,
    Placement,
    PlanarPath,
    Waypoints,
    path_from_spec,
    path_plane,
    place_circle,
    place_lemniscate,
    place_line,
    read_joint_trajectory,
    read_waypoints,
    register_path,
)
from .reference import JointTrajectory
from .timing import Timing

__all__ = [
    "PATH_KINDS",
    "CartesianPath",
    "Circle",
    "JointPath",
    "JointTrajectory",
    "Lemniscate",
    "Line",
    "OnlineCircleIK",
    "PathIKSettings",
    "Placement",
    "PlanarPath",
    "StreamingReference",
    "StreamingSettings",
    "Timing",
    "Waypoints",
    "check_reach",
    "path_from_spec",
    "path_plane",
    "place_circle",
    "place_lemniscate",
    "place_line",
    "read_joint_trajectory",
    "read_waypoints",
    "register_path",
    "solve_pose_ik",
    "solve_position_ik",
    "track_circle",
    "track_path",
]
