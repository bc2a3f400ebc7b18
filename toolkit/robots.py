"""Robot selection: the generated planar arm, example-robot-data arms, files.

Per-robot defaults are data (:data:`PRESETS`), never code paths: the tracked
frame, a start posture that puts the tracked frame comfortably inside the
workspace, and the joints to lock (grippers). Any fixed-base serial arm that
example-robot-data ships can be named; a URDF path works too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from os.path import join
from pathlib import Path
from xml.etree import ElementTree

from .exceptions import FrameNotFound, URDFLoadError

#: Name of the generated paper arm.
PLANAR_2DOF = "planar_2dof"


@dataclass(frozen=True)
class RobotPreset:
    """Defaults for one known robot.

    Attributes:
        frame: Tracked frame (a tool or TCP frame).
        posture: Start posture of the unlocked joints, shape (nq,); None for
            Pinocchio's neutral configuration.
        lock: Joints locked out of the model (grippers, mimic joints).
        gains: Per-robot gain defaults as ``--set`` assignments, applied
            before the user's (e.g. a wider PPSMC envelope).
    """

    frame: str
    posture: tuple[float, ...] | None = None
    lock: tuple[str, ...] = ()
    gains: tuple[str, ...] = ()


_UR_POSTURE = (0.0, -1.3, 1.7, -1.97, -1.57, 0.0)
_PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")

#: Per-robot defaults, by example-robot-data name.
PRESETS: dict[str, RobotPreset] = {
    "xarm7": RobotPreset(
        "link_eef", (0.0, -0.3, 0.0, 0.9, 0.0, 1.2, 0.0), gains=("ppsmc.psi0=0.4",)
    ),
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
    "asr_twodof": RobotPreset("Tip", (0.0, -1.6), gains=("ppsmc.psi0=1.2",)),
    "ur3": RobotPreset("tool0", _UR_POSTURE),
    "ur5": RobotPreset("tool0", _UR_POSTURE),
    "ur10": RobotPreset("tool0", _UR_POSTURE),
    "ur3_limited": RobotPreset("tool0", _UR_POSTURE),
    "ur5_limited": RobotPreset("tool0", _UR_POSTURE),
    "ur10_limited": RobotPreset("tool0", _UR_POSTURE),
    "panda": RobotPreset(
        "panda_hand_tcp", (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785), _PANDA_FINGERS
    ),
    "panda_collision": RobotPreset(
        "panda_hand_tcp", (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785), _PANDA_FINGERS
    ),
}


@dataclass(frozen=True)
class RobotSource:
    """Where a robot's URDF is and how to load it.

    Attributes:
        name: Robot name (example-robot-data name, planar_2dof, or file stem).
        urdf: URDF file.
        package_dirs: Folders where ``package://`` mesh paths resolve.
        frame: Tracked frame.
        lock: Joints to lock with Pinocchio's reduced model.
        posture: Start posture of the reduced model, or None.
        srdf_posture: Reference posture of the full model from the robot's
            SRDF (example-robot-data), or None.
        gains: Per-robot gain defaults (``--set`` assignments).
    """

    name: str
    urdf: Path
    package_dirs: tuple[str, ...] = ()
    frame: str = ""
    lock: tuple[str, ...] = ()
    posture: tuple[float, ...] | None = field(default=None)
    srdf_posture: tuple[float, ...] | None = None
    gains: tuple[str, ...] = ()


def example_robot_names() -> list[str]:
    """Fixed-base URDF robots that example-robot-data's loader knows."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(
        name
        for name, loader in ROBOTS.items()
        if loader.urdf_filename and not loader.sdf_filename and not loader.free_flyer
    )


def _example_robot(name: str) -> tuple[Path, tuple[str, ...]]:
    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import getModelPath

    loader = ROBOTS[name]
    relative = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    model_path = loader.model_path or getModelPath(relative)
    return Path(model_path, relative), (str(Path(model_path).parent.parent),)


def _srdf_posture(name: str, urdf: Path) -> tuple[float, ...] | None:
    """The SRDF reference posture example-robot-data ships, if any."""
    import pinocchio as pin
    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import readParamsFromSrdf

    loader = ROBOTS[name]
    if not loader.srdf_filename:
        return None
    srdf = urdf.parents[1] / loader.srdf_subpath / loader.srdf_filename
    try:
        model = pin.buildModelFromUrdf(str(urdf))
        q = readParamsFromSrdf(
            model, str(srdf), False, loader.has_rotor_parameters, loader.ref_posture
        )
    except Exception:  # a posture is a convenience, never a requirement
        return None
    return tuple(float(x) for x in q)


def _urdf_tree(path: Path) -> ElementTree.Element:
    try:
        return ElementTree.parse(path).getroot()
    except ElementTree.ParseError as err:
        raise URDFLoadError(f"cannot parse URDF {path}: {err}") from None


def mimic_joints(path: Path) -> tuple[str, ...]:
    """Joints of a URDF that mimic another one (locked by default)."""
    root = _urdf_tree(path)
    return tuple(
        j.get("name") for j in root.findall("joint") if j.find("mimic") is not None
    )


def chain_tip(path: Path) -> str:
    """The single leaf link of a URDF's kinematic tree.

    Raises:
        URDFLoadError: if the tree branches (several leaves), naming them.
    """
    root = _urdf_tree(path)
    links = [link.get("name") for link in root.findall("link")]
    parents = {j.find("parent").get("link") for j in root.findall("joint")}
    leaves = [name for name in links if name not in parents]
    if len(leaves) != 1:
        raise URDFLoadError(
            f"the kinematic tree of {path.name} branches (leaves: "
            f"{', '.join(leaves)}); choose the tracked frame with --ee-frame"
        )
    return leaves[0]


def resolve_robot(
    robot: str,
    frame: str | None = None,
    lock: tuple[str, ...] | None = None,
    package_dirs: tuple[str, ...] = (),
) -> RobotSource:
    """Find a robot by name or URDF path and fill in its defaults.

    Args:
        robot: ``planar_2dof``, an example-robot-data arm name, or a path.
        frame: Tracked frame; default from :data:`PRESETS` or the chain tip.
        lock: Joints to lock; default from :data:`PRESETS` (or mimic joints).
        package_dirs: Extra folders for ``package://`` meshes.

    Raises:
        URDFLoadError: for an unknown name, a missing file, a free-flyer
            robot, or a branching tree without a frame.
    """
    from .planar_arm import END_EFFECTOR_FRAME
    from .scenario import URDF_DIR

    preset = PRESETS.get(robot)
    if robot == PLANAR_2DOF:
        source = RobotSource(
            robot, URDF_DIR / "planar_2dof.urdf", frame=frame or END_EFFECTOR_FRAME
        )
        return source
    path = Path(robot)
    if path.suffix.lower() == ".urdf" or path.exists():
        if not path.is_file():
            raise URDFLoadError(f"URDF file not found: {path}")
        default_lock = mimic_joints(path)
        return RobotSource(
            path.stem,
            path,
            tuple(package_dirs) + (str(path.parent),),
            frame=frame or chain_tip(path),
            lock=tuple(lock) if lock is not None else default_lock,
        )
    known = example_robot_names()
    if robot not in known:
        raise URDFLoadError(
            f"unknown robot '{robot}': give planar_2dof, a URDF path or a fixed-base "
            f"example-robot-data arm ({', '.join(known)})"
        )
    urdf, dirs = _example_robot(robot)
    if preset is None:
        tip = chain_tip(urdf) if frame is None else frame
        preset = RobotPreset(tip)
    return RobotSource(
        robot,
        urdf,
        tuple(package_dirs) + dirs,
        frame=frame or preset.frame,
        lock=tuple(lock) if lock is not None else preset.lock,
        posture=preset.posture,
        srdf_posture=_srdf_posture(robot, urdf),
        gains=preset.gains,
    )


def check_frame(model, frame: str) -> None:
    """Raise FrameNotFound (listing the frames) if ``frame`` is not in model."""
    if frame not in model.frame_names:
        raise FrameNotFound(frame, model.frame_names)


def horizontal_axes(point) -> tuple[tuple[float, float, float], ...]:
    """(u, w, n) of the vertical plane facing the base through ``point``.

    n is the horizontal direction from the base to the point (x if the point
    is above the base), u = z × n lies in the plane and is horizontal, and
    w = z is vertical.
    """
    x, y = float(point[0]), float(point[1])
    norm = math.hypot(x, y)
    n = (x / norm, y / norm, 0.0) if norm > 1e-6 else (1.0, 0.0, 0.0)
    u = (-n[1], n[0], 0.0)
    return u, (0.0, 0.0, 1.0), n
