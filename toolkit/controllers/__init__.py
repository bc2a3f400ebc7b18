"""Joint-space controllers: the paper's SMC, FTSMC, PPSMC and variants."""

from .computed_torque import ComputedTorque, ComputedTorqueGains
from .controller import Controller, ControlOutput
from .ftsmc import FTSMC, FTSMCGains
from .nftsmc import NFTSMC, NFTSMCGains
from .ppsmc import PPSMC, PPSMCGains
from .robust_ppsmc import RobustPPSMC, RobustPPSMCGains
from .smc import SMC, SMCGains

__all__ = [
    "FTSMC",
    "NFTSMC",
    "PPSMC",
    "SMC",
    "ComputedTorque",
    "ComputedTorqueGains",
    "ControlOutput",
    "Controller",
    "FTSMCGains",
    "NFTSMCGains",
    "PPSMCGains",
    "RobustPPSMC",
    "RobustPPSMCGains",
    "SMCGains",
]
