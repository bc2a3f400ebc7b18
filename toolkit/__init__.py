"""Sliding mode trajectory tracking for URDF robot arms, on Pinocchio."""

from .controllers import (
    FTSMC,
    PPSMC,
    SMC,
    Controller,
    ControlOutput,
    FTSMCGains,
    PPSMCGains,
    SMCGains,
)
from .exceptions import (
    DimensionMismatch,
    FrameNotFound,
    InitialConditionError,
    InvalidGains,
    InvalidParameter,
    SimulationDiverged,
    ToolkitError,
    UnreachableTarget,
    URDFLoadError,
)
from .inverse_kinematics import JointTrajectory, solve_position_ik, track_circle
from .metrics import TrackingMetrics, tracking_metrics
from .model import PinocchioModel, RobotModel
from .planar_arm import planar_arm_urdf
from .scenario import Scenario, paper_scenario
from .simulation import SimulationResult, simulate
from .trajectory import Circle

__version__ = "0.1.0"

__all__ = [
    "Circle",
    "ControlOutput",
    "Controller",
    "DimensionMismatch",
    "FTSMC",
    "FTSMCGains",
    "FrameNotFound",
    "InitialConditionError",
    "InvalidGains",
    "InvalidParameter",
    "JointTrajectory",
    "PPSMC",
    "PPSMCGains",
    "PinocchioModel",
    "RobotModel",
    "SMC",
    "SMCGains",
    "Scenario",
    "SimulationDiverged",
    "SimulationResult",
    "ToolkitError",
    "TrackingMetrics",
    "URDFLoadError",
    "UnreachableTarget",
    "paper_scenario",
    "planar_arm_urdf",
    "simulate",
    "solve_position_ik",
    "track_circle",
    "tracking_metrics",
]
