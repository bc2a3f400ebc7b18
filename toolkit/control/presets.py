"""Per-robot gain defaults as data: a robot's name -> a law's name -> gains.

A preset only fills in gains a user would otherwise pass (``ppsmc.psi0=0.4``);
:func:`toolkit.study.robot_scenario` starts from them. The robot presets
(frame, posture, locked joints) are :data:`toolkit.robot.presets.PRESETS`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from .gains import Gains
from .ppsmc import PPSMCGains

#: Per-robot gain defaults by robot and controller name: a wider PPSMC envelope
#: where the paper-like start is outside the default one.
GAIN_PRESETS: Mapping[str, Mapping[str, Gains]] = MappingProxyType(
    {
        "xarm7": MappingProxyType({"ppsmc": PPSMCGains(psi0=0.4)}),
        "asr_twodof": MappingProxyType({"ppsmc": PPSMCGains(psi0=1.2)}),
    }
)


def gain_presets(robot: str) -> dict[str, Gains]:
    """The gain defaults of robot ``robot`` by law name (empty if none), a copy."""
    return dict(GAIN_PRESETS.get(robot, {}))
