"""What the task is: Cartesian paths (the circle and others), joint paths, IK."""

from .circle import Circle
from .csv_paths import read_joint_trajectory, read_waypoints
from .ik_settings import PathIKSettings
from .inverse_kinematics import check_reach, solve_position_ik, track_circle, track_path
from .joint_path import JointPath
from .lemniscate import Lemniscate
from .line import Line
from .online import OnlineCircleIK
from .path import PATH_KINDS, CartesianPath, path_from_spec, register_path
from .path_placement import path_plane, place_lemniscate, place_line
from .placement import place_circle
from .pose_ik import solve_pose_ik
from .reference import JointTrajectory
from .timing import Timing
from .waypoints import Waypoints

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
