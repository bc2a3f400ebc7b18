"""Per-robot defaults as data: tracked frame, start posture, locked joints.

A preset never changes code paths; it only fills in what a user would
otherwise pass (``--ee-frame``, ``--lock``, a posture). Per-robot gain
defaults are control data (:data:`toolkit.control.presets.GAIN_PRESETS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType


@dataclass(frozen=True)
class RobotPreset:
    """Defaults for one known robot.

    Attributes:
        frame: Tracked frame (a tool or TCP frame).
        posture: Start posture of the unlocked joints, shape (nq,); None for
            the SRDF posture or Pinocchio's neutral configuration.
        lock: Joints locked out of the model (grippers, mimic joints).
    """

    frame: str
    posture: tuple[float, ...] | None = None
    lock: tuple[str, ...] = ()


_UR_POSTURE = (0.0, -1.3, 1.7, -1.97, -1.57, 0.0)
_PANDA_POSTURE = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")

#: Per-robot defaults, by example-robot-data name.
PRESETS: Mapping[str, RobotPreset] = MappingProxyType(
    {
        "xarm7": RobotPreset("link_eef", (0.0, -0.3, 0.0, 0.9, 0.0, 1.2, 0.0)),
        "z1": RobotPreset(
            "gripperStator", (0.0, 1.2, -1.0, -0.2, 0.0, 0.0), ("jointGripper",)
        ),
        "kinova": RobotPreset("j2s6s200_end_effector"),
        "talos_arm": RobotPreset(
            "gripper_left_base_link",
            (0.6, 0.3, -0.5, -1.2, 0.0, 0.0),
            ("gripper_left_joint",),
        ),
        "ur5_gripper": RobotPreset("tool0", _UR_POSTURE),
        "asr_twodof": RobotPreset("Tip", (0.0, -1.6)),
        "ur5": RobotPreset("tool0", _UR_POSTURE),
        "ur10": RobotPreset("tool0", _UR_POSTURE),
        "ur3_limited": RobotPreset("tool0", _UR_POSTURE),
        "ur5_limited": RobotPreset("tool0", _UR_POSTURE),
        "ur10_limited": RobotPreset("tool0", _UR_POSTURE),
        "panda": RobotPreset("panda_hand_tcp", _PANDA_POSTURE, _PANDA_FINGERS),
        "panda_collision": RobotPreset(
            "panda_hand_tcp", _PANDA_POSTURE, _PANDA_FINGERS
        ),
    }
)
