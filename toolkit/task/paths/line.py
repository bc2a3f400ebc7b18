"""Point to point along a straight line with minimum-jerk timing."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import numpy.typing as npt

from ...values import ArrayValue
from .base import (
    PositionOnly,
    frozen_array,
    min_jerk,
    positive,
    register_path,
    set_fields,
)

if TYPE_CHECKING:
    from .base import Placement


@register_path
@dataclass(frozen=True, eq=False)
class Line(PositionOnly, ArrayValue):
    r"""p(t) = p_0 + (p_1 - p_0) σ(t / T), σ(x) = 10x³ - 15x⁴ + 6x⁵.

    At rest (zero velocity and acceleration) at both ends; held at the goal
    after T and at the start before 0. The peak speed is 1.875 |p_1 - p_0| / T
    at t = T/2 and the peak acceleration 5.7735 |p_1 - p_0| / T^2.

    Attributes:
        start: World position at t = 0 in [m], shape (3,).
        goal: World position at t >= duration in [m], shape (3,).
        duration: Travel time T in [s], positive.
    """

    start: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.0, 0.3]))
    goal: np.ndarray = field(default_factory=lambda: np.array([0.4, 0.0, 0.2]))
    duration: float = 5.0

    #: Name of this path in a spec and on the command line.
    kind: ClassVar[str] = "line"

    def __post_init__(self):
        """Validate and freeze the parameters."""
        set_fields(
            self,
            start=frozen_array(self.start, "Line.start", (3,)),
            goal=frozen_array(self.goal, "Line.goal", (3,)),
            duration=positive(self.duration, "Line.duration"),
        )

    @classmethod
    def placed(cls, placement: Placement, duration: float = 5.0) -> Line:
        """The line from the placement's start along u - w/2, its size long."""
        u, w = placement.axis_u, placement.axis_w
        direction = (u - 0.5 * w) / np.linalg.norm(u - 0.5 * w)
        start = placement.start
        return cls(start, start + placement.size * direction, duration)

    def _blend(self, t: npt.ArrayLike) -> tuple[np.ndarray, ...]:
        s, ds, dds = min_jerk(np.asarray(t, dtype=float) / self.duration)
        return s[..., None], ds[..., None], dds[..., None]

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Position in [m]; shape (3,) for scalar t, (len(t), 3) otherwise."""
        return self.start + (self.goal - self.start) * self._blend(t)[0]

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Velocity in [m/s], same shapes as :meth:`position`."""
        return (self.goal - self.start) * self._blend(t)[1] / self.duration

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Acceleration in [m/s^2], same shapes as :meth:`position`."""
        return (self.goal - self.start) * self._blend(t)[2] / self.duration**2
