"""Generate the URDF of a planar n-link arm with point masses (yourdfpy).

The arm moves in the world's vertical x-z plane. Every joint turns about the
world's -y axis, so a positive angle turns the arm counter-clockwise when the
plane is seen with x to the right and z up (the paper's Figure 1, with the
paper's (X, Y) being world (x, z)). Link i lies along its frame's x axis and
carries a point mass at its far end; rotational inertia is zero, as the paper
assumes.

Regenerate the committed paper arm with::

    python -m toolkit.robot.make_urdf urdf/planar_2dof.urdf \
        toolkit/robot/urdf/planar_2dof.urdf
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidParameter

if TYPE_CHECKING:  # yourdfpy (and trimesh) load only when a URDF is generated
    import yourdfpy

#: Table 1 of the paper: link lengths in [m] and masses in [kg].
PAPER_LINK_LENGTHS = (0.3, 0.3)
PAPER_LINK_MASSES = (5.0, 3.0)

#: Name of the end-effector frame (a fixed joint's child link at the tip).
END_EFFECTOR_FRAME = "end_effector"

#: File name of the generated paper arm, shipped in the package and in urdf/.
PAPER_URDF_NAME = "planar_2dof.urdf"


def paper_urdf() -> Path:
    """Path of the paper's Table 1 arm, shipped inside the installed package."""
    return Path(str(resources.files("toolkit.robot") / "urdf" / PAPER_URDF_NAME))


_JOINT_AXIS = np.array([0.0, -1.0, 0.0])
_LINK_RADIUS = 0.012  # [m], visual only
_MASS_RADIUS_PER_CBRT_KG = 0.018  # [m / kg^(1/3)], visual only


def _transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous transform from a translation and roll-pitch-yaw angles."""
    roll, pitch, yaw = rpy
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rotation = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    transform = np.eye(4)
    transform[:3, :3] = np.round(rotation, 15) + 0.0
    transform[:3, 3] = xyz
    return transform


def _material(name: str, rgba: Sequence[float]) -> yourdfpy.Material:
    import yourdfpy

    return yourdfpy.Material(name=name, color=yourdfpy.Color(np.array(rgba)))


def planar_arm_urdf(
    lengths: Sequence[float] = PAPER_LINK_LENGTHS,
    masses: Sequence[float] = PAPER_LINK_MASSES,
    name: str = "planar_2dof",
    effort_limit: float = 500.0,
    velocity_limit: float = 20.0,
) -> yourdfpy.URDF:
    """Build the URDF model of a planar arm with point masses at link ends.

    Args:
        lengths: Link lengths in [m], one per joint, all positive.
        masses: Point masses in [kg] at the far end of each link, positive.
        name: Robot name written in the URDF.
        effort_limit: Joint effort limit written in the URDF, in [N m]. The
            paper states none; this is an illustrative value.
        velocity_limit: Joint velocity limit in [rad/s], illustrative too.

    Returns:
        The yourdfpy model (not yet written to disk).

    Raises:
        InvalidParameter: if lengths and masses differ in number or are not
            all positive and finite.
    """
    lengths = [float(x) for x in lengths]
    masses = [float(x) for x in masses]
    if len(lengths) != len(masses) or not lengths:
        raise InvalidParameter(
            f"planar_arm_urdf needs one mass per link, got {len(lengths)} "
            f"lengths and {len(masses)} masses"
        )
    for label, values in (("lengths", lengths), ("masses", masses)):
        if not all(math.isfinite(x) and x > 0.0 for x in values):
            raise InvalidParameter(
                f"planar_arm_urdf {label} must be positive and finite, got {values}"
            )

    link_material = _material("link_grey", (0.55, 0.57, 0.6, 1.0))
    mass_material = _material("mass_orange", (0.95, 0.45, 0.1, 1.0))
    joint_material = _material("joint_dark", (0.15, 0.15, 0.18, 1.0))
    import yourdfpy

    links = [yourdfpy.Link(name="base_link")]
    joints = []
    parent, offset = "base_link", 0.0
    for i, (length, mass) in enumerate(zip(lengths, masses), start=1):
        mass_radius = round(_MASS_RADIUS_PER_CBRT_KG * mass ** (1 / 3), 4)
        visuals = [
            yourdfpy.Visual(
                name=f"link{i}_rod",
                origin=_transform((length / 2, 0, 0), (0, math.pi / 2, 0)),
                geometry=yourdfpy.Geometry(
                    cylinder=yourdfpy.Cylinder(_LINK_RADIUS, length)
                ),
                material=link_material,
            ),
            yourdfpy.Visual(
                name=f"joint{i}_hub",
                origin=_transform(rpy=(math.pi / 2, 0, 0)),
                geometry=yourdfpy.Geometry(
                    cylinder=yourdfpy.Cylinder(2 * _LINK_RADIUS, 0.03)
                ),
                material=joint_material,
            ),
            yourdfpy.Visual(
                name=f"link{i}_mass",
                origin=_transform((length, 0, 0)),
                geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(mass_radius)),
                material=mass_material,
            ),
        ]
        links.append(
            yourdfpy.Link(
                name=f"link{i}",
                inertial=yourdfpy.Inertial(
                    origin=_transform((length, 0, 0)),
                    mass=mass,
                    inertia=np.zeros((3, 3)),
                ),
                visuals=visuals,
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=f"joint{i}",
                type="revolute",
                parent=parent,
                child=f"link{i}",
                origin=_transform((offset, 0, 0)),
                axis=_JOINT_AXIS.copy(),
                limit=yourdfpy.Limit(
                    effort=effort_limit,
                    velocity=velocity_limit,
                    lower=-math.pi,
                    upper=math.pi,
                ),
            )
        )
        parent, offset = f"link{i}", length
    links.append(yourdfpy.Link(name=END_EFFECTOR_FRAME))
    joints.append(
        yourdfpy.Joint(
            name=f"{END_EFFECTOR_FRAME}_joint",
            type="fixed",
            parent=parent,
            child=END_EFFECTOR_FRAME,
            origin=_transform((offset, 0, 0)),
        )
    )
    robot = yourdfpy.Robot(
        name=name,
        links=links,
        joints=joints,
        materials=[link_material, mass_material, joint_material],
    )
    return yourdfpy.URDF(robot=robot, load_meshes=False)


def planar_arm_urdf_string(**kwargs) -> str:
    """URDF text of :func:`planar_arm_urdf` (same keyword arguments)."""
    tree = planar_arm_urdf(**kwargs).write_xml()
    from lxml import etree

    text = etree.tostring(tree, pretty_print=True, encoding="unicode")
    return '<?xml version="1.0"?>\n' + text.rstrip("\n") + "\n"
