"""Where a built-in path goes for a given arm: at the tracked frame, in reach.

The paths of :mod:`toolkit.task` take positions in the robot's base frame and
use them as given; these helpers build one placed like the paper's circle
(:func:`~toolkit.task.placement.place_circle`): in the plane of motion of a
planar arm, otherwise in the vertical plane facing the base, starting at the
tracked frame's position at the start posture.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import InvalidParameter
from .circle import Circle
from .lemniscate import Lemniscate
from .line import Line
from .placement import ArmWithBase, horizontal_axes


def path_plane(
    model: ArmWithBase, frame: str, posture: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(start [m], axis u, axis w, distance from the base [m]) at ``posture``.

    u and w are orthonormal: a planar arm's (rank-2 linear Jacobian) motion
    plane with u horizontal, or the vertical plane facing the base
    (:func:`~toolkit.task.placement.horizontal_axes`).
    """
    start = model.frame_position(posture, frame)
    base = model.base_position(posture)
    u_jac, sigma, _ = np.linalg.svd(model.frame_jacobian(posture, frame))
    if np.sum(sigma > 1e-3) == 2:
        normal = u_jac[:, 2]
        u = np.cross([0.0, 0.0, 1.0], normal)
        if np.linalg.norm(u) < 1e-9:
            u = np.array([1.0, 0.0, 0.0])
        u = u / np.linalg.norm(u)
        w = np.cross(normal, u)
    else:
        axes = horizontal_axes(start - base)
        u, w = np.array(axes[0]), np.array(axes[1])
    return start, u, w, float(np.linalg.norm(start - base))


def place_lemniscate(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    size: float = 0.1,
    period: float = 10.0,
    curve: str = "gerono",
) -> Lemniscate:
    """Figure eight centred on the frame at ``posture``, in :func:`path_plane`.

    The size [m] is at most 0.3 times the distance from the base, as the
    circle's radius; the period is in [s].
    """
    start, u, w, distance = path_plane(model, frame, posture)
    size = min(size, 0.3 * distance)
    return Lemniscate(start, u, w, size, period, curve)


def place_line(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    length: float = 0.1,
    duration: float = 5.0,
) -> Line:
    """Line from the frame at ``posture`` along u - w/2 of :func:`path_plane`.

    The length [m] is at most 0.3 times the distance from the base; the
    duration is in [s].
    """
    start, u, w, distance = path_plane(model, frame, posture)
    length = min(length, 0.3 * distance)
    direction = (u - 0.5 * w) / np.linalg.norm(u - 0.5 * w)
    return Line(start, start + length * direction, duration)


#: The kinds :func:`placed_like` builds.
PLACED_KINDS = ("circle", "lemniscate", "line")


def placed_like(circle: Circle, kind: str) -> Circle | Lemniscate | Line:
    """A built-in path placed where (and as large as) a placed circle is.

    For a circle from :func:`~toolkit.task.placement.place_circle` (centred
    on the frame at the start posture, radius capped at 0.3 times the
    distance from the base) this is :func:`place_lemniscate` (size = radius,
    one figure eight per lap) or :func:`place_line` (length = radius, 5 s)
    at that posture, without the model: the circle holds the plane, the
    start and the cap.

    Raises:
        InvalidParameter: a kind not in :data:`PLACED_KINDS`.
    """
    if kind == "circle":
        return circle
    start, u, w = circle.center, circle.axis_u, circle.axis_w
    if kind == "lemniscate":
        return Lemniscate(start, u, w, circle.radius, 1.0 / circle.frequency)
    if kind == "line":
        direction = (u - 0.5 * w) / np.linalg.norm(u - 0.5 * w)
        return Line(start, start + circle.radius * direction, 5.0)
    raise InvalidParameter(
        f"path kind must be one of {', '.join(PLACED_KINDS)} here (a file path "
        f"is waypoints:FILE or joints:FILE), got {kind!r}"
    )
