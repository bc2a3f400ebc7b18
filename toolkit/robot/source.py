"""Where a robot comes from: the generated planar arm, example-robot-data, files.

:func:`resolve_robot` turns a name or a path into a :class:`RobotSource` (the
URDF, its mesh folders, the tracked frame and the locked joints), filling in
what the user left out from :data:`~toolkit.robot.presets.PRESETS` or from the
URDF itself (chain tip, mimic joints). :func:`load_robot` builds its model.
"""

from __future__ import annotations

from dataclasses import dataclass
from os.path import join
from pathlib import Path, PurePath
from xml.etree import ElementTree

from ..exceptions import URDFLoadError
from .model import PinocchioModel, check_urdf_file
from .planar_arm import END_EFFECTOR_FRAME, paper_urdf
from .presets import PRESETS

#: Name of the generated paper arm.
PLANAR_2DOF = "planar_2dof"


@dataclass(frozen=True)
class RobotSource:
    """Where a robot's URDF is and how to load it.

    Attributes:
        name: Robot name (example-robot-data name, planar_2dof, or file stem).
        urdf: URDF file.
        frame: Tracked frame.
        package_dirs: Folders where ``package://`` mesh paths resolve.
        lock: Joints to lock with Pinocchio's reduced model.
    """

    name: str
    urdf: Path
    frame: str
    package_dirs: tuple[str, ...] = ()
    lock: tuple[str, ...] = ()


def load_robot(source: RobotSource) -> PinocchioModel:
    """The Pinocchio model of a robot source, its tracked frame checked.

    Raises:
        URDFLoadError: unusable URDF (see :meth:`PinocchioModel.from_urdf`).
        FrameNotFound: the tracked frame is not in the model.
    """
    model = PinocchioModel.from_urdf(source.urdf, source.package_dirs, source.lock)
    model.frame_id(source.frame)
    return model


def _loaders() -> dict:
    from example_robot_data.robots_loader import ROBOTS

    return ROBOTS


def _aliases() -> dict[str, str]:
    """Names whose loader loads another arm's URDF, e.g. ur3 -> ur5.

    A name is an alias when its URDF file is shared with another name whose
    own name the file is named after.
    """
    by_file: dict[str, list[str]] = {}
    for name, loader in _loaders().items():
        if loader.urdf_filename:
            by_file.setdefault(join(loader.path, loader.urdf_filename), []).append(name)
    aliases = {}
    for path, names in by_file.items():
        stem = Path(path).stem
        owners = [n for n in names if stem.startswith(n)]
        for name in names:
            if owners and name not in owners and not name.startswith(owners[0]):
                aliases[name] = owners[0]
    return aliases


def example_robot_names() -> list[str]:
    """Fixed-base URDF arms of example-robot-data (aliases of others left out)."""
    aliases = _aliases()
    return sorted(
        name
        for name, loader in _loaders().items()
        if loader.urdf_filename
        and not loader.sdf_filename
        and not loader.free_flyer
        and name not in aliases
    )


def _example_robot(name: str) -> tuple[Path, tuple[str, ...]]:
    from example_robot_data.utils import getModelPath

    loader = _loaders()[name]
    relative = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    model_path = loader.model_path or getModelPath(relative)
    return Path(model_path, relative), (str(Path(model_path).parent.parent),)


def srdf_posture(name: str, urdf: Path) -> tuple[float, ...] | None:
    """The SRDF reference posture example-robot-data ships for a robot, if any.

    Returns a configuration of the full (unlocked) URDF model, or None.
    """
    import pinocchio as pin
    from example_robot_data.utils import readParamsFromSrdf

    loader = _loaders().get(name)
    if loader is None or not loader.srdf_filename:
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
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as err:
        raise URDFLoadError(f"cannot parse URDF {path}: {err}") from None
    if root.tag != "robot":
        raise URDFLoadError(
            f"{path} is not a URDF: its root element is <{root.tag}>, not <robot>"
        )
    return root


def mimic_joints(path: Path) -> tuple[str, ...]:
    """Joints of a URDF that mimic another one (locked by default)."""
    root = _urdf_tree(path)
    return tuple(
        str(j.get("name")) for j in root.findall("joint") if j.find("mimic") is not None
    )


def chain_tip(path: Path) -> str:
    """The single leaf link of a URDF's kinematic tree.

    Raises:
        URDFLoadError: if the URDF has no link, a loop, or the tree branches
            (several leaves, named).
    """
    root = _urdf_tree(path)
    links = [str(link.get("name")) for link in root.findall("link")]
    if not links:
        raise URDFLoadError(f"URDF {path.name} has no <link>")
    parents = set()
    for joint in root.findall("joint"):
        parent = joint.find("parent")
        if parent is None or parent.get("link") is None:
            raise URDFLoadError(
                f"joint '{joint.get('name')}' of {path.name} has no <parent link>"
            )
        parents.add(parent.get("link"))
    leaves = [name for name in links if name not in parents]
    if not leaves:
        raise URDFLoadError(
            f"the kinematic tree of {path.name} has no leaf link (a joint loop?); "
            "a URDF must be a tree"
        )
    if len(leaves) != 1:
        raise URDFLoadError(
            f"the kinematic tree of {path.name} branches (leaves: "
            f"{', '.join(leaves)}); name the tracked frame",
            fix=("frame", leaves[0]),
        )
    return leaves[0]


def _package_dirs(package_dirs: tuple[str, ...]) -> tuple[str, ...]:
    """The mesh folders, each an existing folder (a typo is not ignored).

    Raises:
        URDFLoadError: a folder that is missing, a file, or not text.
    """
    if not isinstance(package_dirs, (tuple, list)):
        raise URDFLoadError(
            f"package_dirs must be a sequence of folders, got {package_dirs!r}"
        )
    dirs = tuple(package_dirs)
    for folder in dirs:
        if not isinstance(folder, str) or not folder.strip():
            raise URDFLoadError(
                f"package folder {folder!r} is not a folder name",
                fix=("package_dirs", "FOLDER"),
            )
        if not Path(folder).is_dir():
            why = "is not a folder" if Path(folder).exists() else "does not exist"
            raise URDFLoadError(
                f"package folder {folder} {why}; give the folder that holds "
                "the package:// meshes",
                fix=("package_dirs", "FOLDER"),
            )
    return dirs


def resolve_robot(
    robot: str,
    frame: str | None = None,
    lock: tuple[str, ...] | None = None,
    package_dirs: tuple[str, ...] = (),
) -> RobotSource:
    """Find a robot by name or URDF path and fill in its defaults.

    Args:
        robot: ``planar_2dof``, an example-robot-data arm name, or a path.
        frame: Tracked frame; default from the preset or the chain tip.
        lock: Joints to lock; default from the preset (or mimic joints).
        package_dirs: Extra folders for ``package://`` meshes.

    Raises:
        URDFLoadError: for an unknown name, an alias of another arm, a missing
            or unusable file, a branching tree without a frame, or a package
            folder that is not a folder.
    """
    dirs = _package_dirs(package_dirs)
    if not isinstance(robot, (str, PurePath)) or not str(robot).strip():
        raise URDFLoadError(
            f"give a robot: planar_2dof, an example-robot-data arm or a URDF path, "
            f"got {robot!r}"
        )
    robot = str(robot)
    if frame is not None and (not isinstance(frame, str) or not frame.strip()):
        raise URDFLoadError(
            f"the tracked frame must be a frame name, got {frame!r}",
            fix=("frame", "FRAME"),
        )
    if lock is not None and (
        not isinstance(lock, (tuple, list)) or not all(isinstance(j, str) for j in lock)
    ):
        raise URDFLoadError(f"lock must be a sequence of joint names, got {lock!r}")
    if robot == PLANAR_2DOF:
        return RobotSource(
            robot,
            paper_urdf(),
            frame or END_EFFECTOR_FRAME,
            dirs,
            tuple(lock or ()),
        )
    path = Path(robot)
    if path.suffix.lower() == ".urdf" or path.exists() or "/" in robot:
        check_urdf_file(path)
        return RobotSource(
            path.stem,
            path,
            frame or chain_tip(path),
            dirs + (str(path.parent),),
            tuple(lock) if lock is not None else mimic_joints(path),
        )
    aliases = _aliases()
    if robot in aliases:
        raise URDFLoadError(
            f"example-robot-data's '{robot}' loads the URDF of '{aliases[robot]}'; "
            f"use '{aliases[robot]}' (or another arm)",
            fix=("robot", aliases[robot]),
        )
    known = example_robot_names()
    if robot not in known:
        raise URDFLoadError(
            f"unknown robot '{robot}': give planar_2dof, a URDF path or a fixed-base "
            f"example-robot-data arm ({', '.join(known)})"
        )
    urdf, robot_dirs = _example_robot(robot)
    preset = PRESETS.get(robot)
    default_frame = preset.frame if preset else None
    return RobotSource(
        robot,
        urdf,
        frame or default_frame or chain_tip(urdf),
        dirs + robot_dirs,
        tuple(lock) if lock is not None else (preset.lock if preset else ()),
    )
