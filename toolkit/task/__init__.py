"""What the task is: the Cartesian circle, its joint reference, the time grid."""

from .circle import Circle
from .inverse_kinematics import solve_position_ik, track_circle
from .online import OnlineCircleIK
from .placement import place_circle
from .reference import JointTrajectory
from .timing import Timing

__all__ = [
    "Circle",
    "JointTrajectory",
    "OnlineCircleIK",
    "Timing",
    "place_circle",
    "solve_position_ik",
    "track_circle",
]
