"""How a joint reference is made from a path: IK at a sample, on a grid, streamed."""

from .grid import (
    ORIENTATION_MODES,
    check_reach,
    solve_position_ik,
    track_circle,
    track_path,
)
from .settings import PathIKSettings
from .solve import solve_pose_ik, solve_spd
from .stream import StreamingReference, StreamingSettings

__all__ = [
    "ORIENTATION_MODES",
    "PathIKSettings",
    "StreamingReference",
    "StreamingSettings",
    "check_reach",
    "solve_pose_ik",
    "solve_position_ik",
    "solve_spd",
    "track_circle",
    "track_path",
]
