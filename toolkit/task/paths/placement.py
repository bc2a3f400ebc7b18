"""Where a built-in path goes for a given arm: at the tracked frame, in reach.

The paths take positions in the robot's base frame and use them as given.
One rule places them (:func:`placement`): they start at the tracked frame's
position at the start posture, in the plane of motion of a planar arm
(rank-2 linear Jacobian), otherwise in the vertical plane facing the base,
their size capped at 0.3 times the distance from the base. Each placeable
kind builds itself from a :class:`Placement` with its ``placed`` classmethod
(:data:`PLACED_KINDS`), so the paper's circle and the other paths are placed
alike.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...robot.model import RobotModel
from .base import (
    PATH_KINDS,
    CartesianPath,
    Placement,
    normal_axes,
)
from .circle import Circle
from .lemniscate import Lemniscate
from .line import Line


class ArmWithBase(RobotModel, Protocol):
    """A :class:`~toolkit.robot.RobotModel` that also locates its base."""

    def base_position(self, q: np.ndarray) -> np.ndarray:
        """World position [m] of the base (the root link's frame), shape (3,)."""


def horizontal_axes(point: npt.ArrayLike) -> tuple[tuple[float, float, float], ...]:
    """(u, w, n) of the vertical plane facing the base through ``point``.

    n is the horizontal direction from the base to the point (x if the point
    is above the base), u = z × n lies in the plane and is horizontal, and
    w = z is vertical.
    """
    p = np.asarray(point, dtype=float)
    x, y = float(p[0]), float(p[1])
    norm = math.hypot(x, y)
    n = (x / norm, y / norm, 0.0) if norm > 1e-6 else (1.0, 0.0, 0.0)
    u = (-n[1], n[0], 0.0)
    return u, (0.0, 0.0, 1.0), n


def path_plane(
    model: ArmWithBase, frame: str, posture: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(start [m], axis u, axis w, distance from the base [m]) at ``posture``.

    The one plane rule: u and w are orthonormal, a planar arm's (rank-2
    linear Jacobian) motion plane (:func:`normal_axes`, u horizontal) or the
    vertical plane facing the base (:func:`horizontal_axes`).
    """
    start = model.frame_position(posture, frame)
    base = model.base_position(posture)
    u_jac, sigma, _ = np.linalg.svd(model.frame_jacobian(posture, frame))
    if np.sum(sigma > 1e-3) == 2:
        u, w = normal_axes(u_jac[:, 2])
    else:
        axes = horizontal_axes(start - base)
        u, w = np.array(axes[0]), np.array(axes[1])
    return start, u, w, float(np.linalg.norm(start - base))


class PlaceablePath(CartesianPath, Protocol):
    """A path kind that an arm's :class:`Placement` can put in front of it."""

    @classmethod
    def placed(cls, placement: Placement) -> PlaceablePath:
        """The path of this kind at ``placement``."""


#: The kinds :func:`placed_like` builds (those with a ``placed`` classmethod).
PLACED_KINDS = tuple(kind for kind, cls in PATH_KINDS.items() if hasattr(cls, "placed"))


def placement(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    size: float = 0.1,
    frequency: float = 0.1,
) -> Placement:
    """The arm's :class:`Placement` at ``posture`` (:func:`path_plane`).

    The size [m] is at most 0.3 times the distance from the base.
    """
    start, u, w, distance = path_plane(model, frame, posture)
    return Placement(start, u, w, min(size, 0.3 * distance), frequency)


def placement_of(circle: Circle) -> Placement:
    """The placement a circle stands at (centre, plane, radius, frequency)."""
    return Placement(
        circle.center, circle.axis_u, circle.axis_w, circle.radius, circle.frequency
    )


def placed_path(kind: str, where: Placement) -> CartesianPath:
    """The built-in path ``kind`` at ``where`` (its ``placed`` classmethod).

    Raises:
        InvalidParameter: a kind not in :data:`PLACED_KINDS`.
    """
    if kind not in PLACED_KINDS:
        raise InvalidParameter(
            f"path kind must be one of {', '.join(PLACED_KINDS)} here (a file path "
            f"is waypoints:FILE or joints:FILE), got {kind!r}"
        )
    return PATH_KINDS[kind].placed(where)  # type: ignore[attr-defined]


def placement_for(path: object, fallback: Placement) -> Placement:
    """Where a scenario tracking ``path`` places the built-in kinds.

    A circle's own placement (centre, plane, radius, frequency: a circle is
    what the paper places); for any other path ``fallback``, the placement
    the scenario kept from its arm.
    """
    return placement_of(path) if isinstance(path, Circle) else fallback


def placed_from(path: object, fallback: Placement, kind: str) -> CartesianPath:
    """The built-in path ``kind`` placed as :func:`placement_for` says.

    The circle itself for ``"circle"`` when ``path`` is one (its phase kept).

    Raises:
        InvalidParameter: a kind not in :data:`PLACED_KINDS`.
    """
    if isinstance(path, Circle):
        return placed_like(path, kind)
    return placed_path(kind, fallback)


def paper_placement() -> Placement:
    """The placement of the paper's circle (eq. (66), the x-z plane)."""
    return placement_of(Circle())


def placed_like(circle: Circle, kind: str) -> CartesianPath:
    """A built-in path placed where (and as large as) a placed circle is.

    For a circle from :func:`place_circle` this is :func:`place_lemniscate`
    (size = radius, one figure eight per lap) or :func:`place_line` (length
    = radius, 5 s) at that posture, without the model: the circle holds the
    plane, the start and the cap. The circle itself for ``"circle"``.

    Raises:
        InvalidParameter: a kind not in :data:`PLACED_KINDS`.
    """
    if kind == Circle.kind:
        return circle
    return placed_path(kind, placement_of(circle))


def place_circle(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    radius: float = 0.1,
    frequency: float = 0.1,
) -> Circle:
    """Circle centred on the tracked frame at ``posture`` (:func:`placement`)."""
    return Circle.placed(placement(model, frame, posture, radius, frequency))


def place_lemniscate(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    size: float = 0.1,
    period: float = 10.0,
    curve: str = "gerono",
) -> Lemniscate:
    """Figure eight centred on the frame at ``posture`` (:func:`placement`).

    The size [m] is at most 0.3 times the distance from the base, as the
    circle's radius; the period is in [s].
    """
    start, u, w, distance = path_plane(model, frame, posture)
    return Lemniscate(start, u, w, min(size, 0.3 * distance), period, curve)


def place_line(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    length: float = 0.1,
    duration: float = 5.0,
) -> Line:
    """Line from the frame at ``posture`` along u - w/2 (:func:`placement`).

    The length [m] is at most 0.3 times the distance from the base; the
    duration is in [s].
    """
    return Line.placed(placement(model, frame, posture, length), duration)
