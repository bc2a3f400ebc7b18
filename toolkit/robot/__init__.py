"""What the robot is: its model, where it comes from, its defaults."""

from .mismatch import mismatched_model
from .model import JointSlice, PinocchioModel, RobotModel, URDFRobot
from .planar_arm import END_EFFECTOR_FRAME, paper_urdf
from .source import PLANAR_2DOF, RobotSource, load_robot, resolve_robot

__all__ = [
    "END_EFFECTOR_FRAME",
    "JointSlice",
    "PLANAR_2DOF",
    "PinocchioModel",
    "RobotModel",
    "RobotSource",
    "URDFRobot",
    "load_robot",
    "mismatched_model",
    "paper_urdf",
    "resolve_robot",
]
