"""The control laws: pure surface and envelope math, gains, controllers."""

from .computed_torque import ComputedTorque, ComputedTorqueGains
from .controller import Acceleration, BoundaryLayer, Controller, ControlOutput
from .description import ControllerInfo
from .ftsmc import FTSMC, FTSMCGains
from .gains import Gains
from .ntsmc import NTSMC, NTSMCGains
from .ppsmc import PPSMC, PPSMCGains
from .registry import (
    ALIASES,
    CONTROLLERS,
    PAPER_CONTROLLERS,
    controller_class,
    describe,
    register,
    unregister,
)
from .robust_ppsmc import RobustPPSMC, RobustPPSMCGains
from .sampled_layer import DiscreteTimeWarning, LayerCondition
from .smc import SMC, SMCGains

__all__ = [
    "ALIASES",
    "CONTROLLERS",
    "FTSMC",
    "NTSMC",
    "PAPER_CONTROLLERS",
    "PPSMC",
    "SMC",
    "Acceleration",
    "BoundaryLayer",
    "ComputedTorque",
    "ComputedTorqueGains",
    "ControlOutput",
    "Controller",
    "ControllerInfo",
    "DiscreteTimeWarning",
    "FTSMCGains",
    "Gains",
    "LayerCondition",
    "NTSMCGains",
    "PPSMCGains",
    "RobustPPSMC",
    "RobustPPSMCGains",
    "SMCGains",
    "controller_class",
    "describe",
    "register",
    "unregister",
]
