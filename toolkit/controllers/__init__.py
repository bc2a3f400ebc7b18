"""Joint-space sliding mode controllers: SMC, FTSMC and PPSMC."""

from .controller import Controller, ControlOutput
from .ftsmc import FTSMC, FTSMCGains
from .ppsmc import PPSMC, PPSMCGains
from .smc import SMC, SMCGains

__all__ = [
    "FTSMC",
    "PPSMC",
    "SMC",
    "ControlOutput",
    "Controller",
    "FTSMCGains",
    "PPSMCGains",
    "SMCGains",
]
