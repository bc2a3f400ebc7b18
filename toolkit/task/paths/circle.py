"""Cartesian reference trajectories with analytic derivatives."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...values import ArrayValue
from .base import PositionOnly, normal_axes, register_path

if TYPE_CHECKING:
    from .base import Placement


def _frozen_vector(value: npt.ArrayLike, name: str, size: int) -> np.ndarray:
    array = np.array(value, dtype=float).reshape(-1)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise InvalidParameter(
            f"{name} must be {size} finite numbers, got {np.asarray(value).tolist()}"
        )
    array.setflags(write=False)
    return array


@register_path
@dataclass(frozen=True, eq=False)
class Circle(PositionOnly, ArrayValue):
    r"""Circle p(t) = c + R (cos(ω t + φ) u + sin(ω t + φ) w), ω = 2π f.

    The default is the paper's eq. (66) in the world's x-z plane: center
    (0.3, 0.3) in the paper's (X, Y), i.e. world (0.3, 0, 0.3), radius 0.1 m,
    f = 0.1 Hz, counter-clockwise seen with x right and z up.

    Attributes:
        center: World position of the center in [m], shape (3,).
        radius: Radius in [m], positive.
        frequency: Laps per second in [Hz], positive.
        axis_u: Unit vector of the first in-plane axis (direction at t = 0).
        axis_w: Unit vector of the second in-plane axis, orthogonal to u.
        phase: Angle φ at t = 0 in [rad].
    """

    center: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.0, 0.3]))
    radius: float = 0.1
    frequency: float = 0.1
    axis_u: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    axis_w: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    phase: float = 0.0

    #: Name of this path in a spec and on the command line.
    kind: ClassVar[str] = "circle"

    def __post_init__(self):
        """Validate and freeze the parameters."""
        center = _frozen_vector(self.center, "Circle.center", 3)
        u = _frozen_vector(self.axis_u, "Circle.axis_u", 3)
        w = _frozen_vector(self.axis_w, "Circle.axis_w", 3)
        if not (math.isfinite(self.radius) and self.radius > 0.0):
            raise InvalidParameter(f"Circle.radius must be positive, got {self.radius}")
        if not (math.isfinite(self.frequency) and self.frequency > 0.0):
            raise InvalidParameter(
                f"Circle.frequency must be positive, got {self.frequency}"
            )
        if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(w) - 1) > 1e-9:
            raise InvalidParameter("Circle.axis_u and axis_w must be unit vectors")
        if abs(u @ w) > 1e-9:
            raise InvalidParameter("Circle.axis_u and axis_w must be orthogonal")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "axis_u", u)
        object.__setattr__(self, "axis_w", w)
        if not math.isfinite(self.phase):
            raise InvalidParameter(f"Circle.phase must be finite, got {self.phase}")
        object.__setattr__(self, "phase", float(self.phase))
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "frequency", float(self.frequency))

    @property
    def normal(self) -> np.ndarray:
        """Unit normal u × w of the circle's plane."""
        return np.cross(self.axis_u, self.axis_w)

    def with_normal(self, normal) -> Circle:
        """Same circle in the plane of the given normal (shape (3,)).

        The in-plane axes become u = z × n (horizontal; x when n is
        vertical) and w = n × u, so a vertical plane has w = z
        (:func:`~toolkit.task.paths.base.normal_axes`).
        """
        u, w = normal_axes(normal)
        return dataclasses.replace(self, axis_u=u, axis_w=w)

    @classmethod
    def placed(cls, placement: Placement) -> Circle:
        """The circle centred at the placement's start, radius its size."""
        return cls(
            center=placement.start,
            radius=placement.size,
            frequency=placement.frequency,
            axis_u=placement.axis_u,
            axis_w=placement.axis_w,
        )

    @property
    def omega(self) -> float:
        """Angular rate ω = 2π f in [rad/s]."""
        return 2.0 * math.pi * self.frequency

    def _basis(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        angle = self.omega * np.asarray(t, dtype=float) + self.phase
        return np.cos(angle)[..., None], np.sin(angle)[..., None]

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Position in [m]; shape (3,) for scalar t, (len(t), 3) otherwise."""
        cos, sin = self._basis(t)
        return self.center + self.radius * (cos * self.axis_u + sin * self.axis_w)

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Velocity in [m/s], same shapes as :meth:`position`."""
        cos, sin = self._basis(t)
        return self.radius * self.omega * (-sin * self.axis_u + cos * self.axis_w)

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Acceleration in [m/s^2], same shapes as :meth:`position`."""
        cos, sin = self._basis(t)
        return -self.radius * self.omega**2 * (cos * self.axis_u + sin * self.axis_w)

    # The path contract (toolkit.task.paths.base.CartesianPath) ---------------------
    @property
    def duration(self) -> float | None:
        """None: the circle is periodic, it never rests."""
        return None
