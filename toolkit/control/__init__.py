"""The control laws: pure surface and envelope math, gains, controllers."""

from .asmc import ASMC, ASMCGains, ASMCState
from .computed_torque import ComputedTorque, ComputedTorqueGains
from .controller import Acceleration, Controller, ControlOutput, Held
from .description import BoundaryLayer, ControllerInfo
from .ftsmc import FTSMC, FTSMCGains
from .gains import Gains
from .ismc import ISMC, ISMCGains, ISMCState
from .ntsmc import NTSMC, NTSMCGains
from .observer import observed_gains, with_observer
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
from .saturation import TorqueLimit
from .smc import SMC, SMCGains
from .sta import STA, GainConditionWarning, STAGains, STAState, lyapunov_certified

__all__ = [
    "ASMC",
    "ISMC",
    "STA",
    "ASMCGains",
    "ASMCState",
    "GainConditionWarning",
    "Held",
    "ISMCGains",
    "ISMCState",
    "STAGains",
    "STAState",
    "lyapunov_certified",
    "observed_gains",
    "with_observer",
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
    "TorqueLimit",
    "controller_class",
    "describe",
    "register",
    "unregister",
]
