"""A URDF arm as a MuJoCo model with the same rigid-body dynamics as Pinocchio.

MuJoCo's URDF importer changes the dynamics unless told otherwise, so
:func:`mujoco_model` edits the URDF and the model before compiling:

- ``<visual>`` and ``<collision>`` are dropped (the dynamics need only the
  ``<inertial>`` elements, so ``package://`` meshes never have to resolve);
- ``<compiler inertiafromgeom="false" balanceinertia="false" boundmass="0"
  boundinertia="1e-14" fusestatic="false" discardvisual="true"/>``: inertias
  are the URDF's, fixed links stay bodies (the tool frame is kept), and
  point masses (zero inertia, which MuJoCo rejects) get 1e-14 kg m²;
- joints the Pinocchio model locked (grippers, mimic joints) become fixed at
  zero, which is Pinocchio's neutral position where they were locked, and
  ``<mimic>`` is dropped (Pinocchio ignores it too);
- damping, stiffness, armature, friction loss and joint limits are zero or
  off, contacts and every other constraint are disabled, gravity is the
  Pinocchio model's, the integrator is RK4.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.etree import ElementTree

import numpy as np

from ..exceptions import InvalidParameter, URDFLoadError

if TYPE_CHECKING:
    from ..robot.model import URDFRobot

#: Diagonal inertia [kg m^2] given to bodies with none (MuJoCo needs > 1e-15).
BOUND_INERTIA = 1e-14

#: MuJoCo integrators by the name :func:`mujoco_model` takes.
INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")

COMPILER = {
    "inertiafromgeom": "false",
    "balanceinertia": "false",
    "boundmass": "0",
    "boundinertia": repr(BOUND_INERTIA),
    "fusestatic": "false",
    "discardvisual": "true",
}


def import_mujoco() -> Any:
    """The ``mujoco`` module, or an ImportError saying how to install it."""
    try:
        import mujoco
    except ImportError as err:  # pragma: no cover - depends on the install
        raise ImportError(
            'MuJoCo is not installed; install the extra: pip install -e ".[mujoco]"'
        ) from err
    return mujoco


def dynamics_urdf(urdf: str | Path, fixed: Sequence[str] = ()) -> str:
    """URDF text for MuJoCo: no geometry, ``fixed`` joints fixed, compiler set.

    Args:
        urdf: URDF file.
        fixed: Names of the joints to make fixed (locked joints).

    Raises:
        URDFLoadError: unreadable file, not a URDF, or an unknown joint.
    """
    try:
        root = ElementTree.parse(urdf).getroot()
    except (OSError, ElementTree.ParseError) as err:
        raise URDFLoadError(f"cannot read URDF {urdf}: {err}") from None
    if root.tag != "robot":
        raise URDFLoadError(f"{urdf} is not a URDF (root <{root.tag}>)")
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    joints = {str(j.get("name")): j for j in root.findall("joint")}
    for name in fixed:
        if name not in joints:
            raise URDFLoadError(f"cannot fix unknown joint '{name}' of {urdf}")
        joints[name].set("type", "fixed")
    for joint in joints.values():
        for tag in ("mimic", "dynamics", "calibration", "safety_controller"):
            for element in joint.findall(tag):
                joint.remove(element)
    for element in root.findall("mujoco"):
        root.remove(element)
    ElementTree.SubElement(
        ElementTree.SubElement(root, "mujoco"), "compiler", attrib=COMPILER
    )
    return ElementTree.tostring(root, encoding="unicode")


def _zero(value: Any) -> Any:
    return np.zeros_like(value) if isinstance(value, np.ndarray) else 0.0


def mujoco_spec(model: URDFRobot, integrator: str = "rk4") -> Any:
    """The editable ``mujoco.MjSpec`` of :func:`mujoco_model` (not compiled).

    Args:
        model: A model loaded from a URDF (``PinocchioModel.from_urdf``).
        integrator: One of :data:`INTEGRATORS`.

    Raises:
        InvalidParameter: a model without URDF file, or an unknown integrator.
        URDFLoadError: a URDF MuJoCo cannot read.
    """
    mujoco = import_mujoco()
    if model.urdf_path is None:
        raise InvalidParameter(
            "the MuJoCo model is built from the URDF file: load the robot with "
            "PinocchioModel.from_urdf"
        )
    if integrator not in INTEGRATORS:
        raise InvalidParameter(
            f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}"
        )
    text = dynamics_urdf(model.urdf_path, model.locked_joints)
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as err:
        raise URDFLoadError(f"MuJoCo cannot read {model.urdf_path}: {err}") from None
    for joint in spec.joints:
        joint.damping = _zero(joint.damping)  # an array in MuJoCo >= 3.4
        joint.stiffness = _zero(joint.stiffness)
        joint.armature = 0.0
        joint.frictionloss = 0.0
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    option = spec.option
    option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    option.gravity = model.gravity_vector
    disable = mujoco.mjtDisableBit
    option.disableflags |= (
        disable.mjDSBL_CONSTRAINT | disable.mjDSBL_SPRING | disable.mjDSBL_DAMPER
    )
    return spec


def mujoco_model(model: URDFRobot, integrator: str = "rk4") -> Any:
    """Compile the MuJoCo model of a Pinocchio model's URDF (same dynamics).

    Args:
        model: A model loaded from a URDF (``PinocchioModel.from_urdf``);
            its locked joints become fixed joints.
        integrator: MuJoCo integrator, one of :data:`INTEGRATORS`; ``rk4``
            matches :func:`~toolkit.sim.simulate`.

    Returns:
        The ``mujoco.MjModel``; its joints have the URDF names.

    Raises:
        InvalidParameter: a model without URDF file, or an unknown integrator.
        URDFLoadError: a URDF MuJoCo cannot compile.
    """
    spec = mujoco_spec(model, integrator)
    try:
        return spec.compile()
    except ValueError as err:
        raise URDFLoadError(f"MuJoCo cannot compile {model.urdf_path}: {err}") from None
