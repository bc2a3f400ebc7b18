"""Where the circle goes for a given arm: in front of it, in reach."""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np
import numpy.typing as npt

from ..robot.model import RobotModel
from .circle import Circle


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


def place_circle(
    model: ArmWithBase,
    frame: str,
    posture: np.ndarray,
    radius: float = 0.1,
    frequency: float = 0.1,
) -> Circle:
    """Circle centred on the tracked frame at ``posture``, facing the base.

    The radius is at most 0.3 times the distance from the base. A planar arm
    (rank-2 linear Jacobian) gets the circle in its plane of motion; others
    the vertical plane facing the base (:func:`horizontal_axes`).
    """
    center = model.frame_position(posture, frame)
    base = model.base_position(posture)
    radius = min(radius, 0.3 * float(np.linalg.norm(center - base)))
    u_jac, sigma, _ = np.linalg.svd(model.frame_jacobian(posture, frame))
    circle = Circle(center=center, radius=radius, frequency=frequency)
    if np.sum(sigma > 1e-3) == 2:  # planar arm: the circle in its motion plane
        return circle.with_normal(u_jac[:, 2])
    u, w, _ = horizontal_axes(center - base)
    return dataclasses.replace(circle, axis_u=np.array(u), axis_w=np.array(w))
