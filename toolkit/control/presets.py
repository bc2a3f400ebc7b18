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
#: where the paper-like start is outside the default one, and PPSMC within the
#: URDF effort limits on the default circle for the UR5 and the Panda (Table 2
#: asks 370 N m of the UR5's 150 and 316 N m of the Panda's 87; SMC and FTSMC
#: already fit with their defaults). Tuned with (then rounded to 3 digits)::
#:
#:     python examples/tune_gains.py --robot ROBOT --ctrl ppsmc \
#:         --tune ppsmc.mu=0.5:40 --tune ppsmc.c=2:100 --tune ppsmc.k5=0.5:40 \
#:         --saturate --no-saturation --chattering-weight 2e-6 \
#:         --popsize 8 --maxiter 8 --workers 0
#:
#: (ur5: mu=12.217, c=9.3022, k5=19.486; panda: mu=5.8800, c=13.240,
#: k5=18.703); docs/deploy.md, "Torque limits", has the peaks before/after.
GAIN_PRESETS: Mapping[str, Mapping[str, Gains]] = MappingProxyType(
    {
        "xarm7": MappingProxyType({"ppsmc": PPSMCGains(psi0=0.4)}),
        "asr_twodof": MappingProxyType({"ppsmc": PPSMCGains(psi0=1.2)}),
        "ur5": MappingProxyType({"ppsmc": PPSMCGains(mu=12.2, c=9.3, k5=19.5)}),
        "panda": MappingProxyType({"ppsmc": PPSMCGains(mu=5.88, c=13.2, k5=18.7)}),
    }
)


def gain_presets(robot: str) -> dict[str, Gains]:
    """The gain defaults of robot ``robot`` by law name (empty if none), a copy."""
    return dict(GAIN_PRESETS.get(robot, {}))
