"""A fixed-rate control loop for a real arm, and two arms to test it against.

:func:`run_loop` drives a controller at a fixed rate on absolute deadlines
through an :class:`ArmIO` (read the state, write the torque). Two arms
implement it: :class:`InProcessArm` (a plant stepped inside the loop's
process, e.g. ``toolkit.mujoco.MuJoCoPlant``) and :class:`StandInArm`
(MuJoCo in another process, on its own clock, over shared memory, with a
watchdog), the shape of a real arm's driver. See docs/deploy.md.
"""

from .arm import ArmFault, ArmIO, InProcessArm, VelocityEstimator, VelocityFromPosition
from .loop import (
    Law,
    LoopOptions,
    LoopReport,
    LoopResult,
    OwnLaw,
    choose_law,
    run_loop,
)
from .scheduling import RealtimeSettings, realtime_settings
from .standin import StandInArm

__all__ = [
    "ArmFault",
    "ArmIO",
    "InProcessArm",
    "Law",
    "LoopOptions",
    "LoopReport",
    "LoopResult",
    "OwnLaw",
    "RealtimeSettings",
    "StandInArm",
    "VelocityEstimator",
    "VelocityFromPosition",
    "choose_law",
    "realtime_settings",
    "run_loop",
]
