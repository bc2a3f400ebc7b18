"""The control laws: pure surface and envelope math, gains, controllers."""

from .computed_torque import ComputedTorque, ComputedTorqueGains
from .controller import Acceleration, Controller, ControlOutput
from .ftsmc import FTSMC, FTSMCGains
from .gains import Gains
from .ntsmc import NTSMC, NTSMCGains
from .ppsmc import PPSMC, PPSMCGains
from .registry import ALIASES, CONTROLLERS, PAPER_CONTROLLERS, controller_class
from .robust_ppsmc import RobustPPSMC, RobustPPSMCGains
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
    "ComputedTorque",
    "ComputedTorqueGains",
    "ControlOutput",
    "Controller",
    "FTSMCGains",
    "Gains",
    "NTSMCGains",
    "PPSMCGains",
    "RobustPPSMC",
    "RobustPPSMCGains",
    "SMCGains",
    "controller_class",
]
