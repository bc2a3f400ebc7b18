"""What the robot is: its model, where it comes from, its defaults."""

from .model import PinocchioModel, RobotModel
from .planar_arm import END_EFFECTOR_FRAME, paper_urdf
from .source import PLANAR_2DOF, RobotSource, load_robot, resolve_robot

__all__ = [
    "END_EFFECTOR_FRAME",
    "PLANAR_2DOF",
    "PinocchioModel",
    "RobotModel",
    "RobotSource",
    "load_robot",
    "paper_urdf",
    "resolve_robot",
]
