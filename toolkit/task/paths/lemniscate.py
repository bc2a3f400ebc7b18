"""A figure eight in a plane: the lemniscate of Gerono or of Bernoulli."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...values import ArrayValue
from .base import (
    PositionOnly,
    frozen_array,
    plane_axes,
    positive,
    register_path,
    set_fields,
)

if TYPE_CHECKING:
    from .base import Placement

#: The curves a :class:`Lemniscate` draws.
CURVES = ("gerono", "bernoulli")


@register_path
@dataclass(frozen=True, eq=False)
class Lemniscate(PositionOnly, ArrayValue):
    r"""Figure eight p(t) = c + x(θ) u + y(θ) w, θ = 2π t / period.

    Gerono: x = a sin θ, y = a sin θ cos θ. Bernoulli: the same numerators
    over 1 + cos² θ. Both start at the center, heading along u, cross it
    again at half a period, and reach x = ±a at θ = π/2, 3π/2.

    Attributes:
        center: World position of the crossing point in [m], shape (3,).
        axis_u: Unit vector of the long in-plane axis, shape (3,).
        axis_w: Unit vector of the short in-plane axis, orthogonal to u.
        size: Half-width a along u in [m], positive.
        period: Time of one figure eight in [s], positive.
        curve: ``"gerono"`` or ``"bernoulli"``.
    """

    center: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.0, 0.3]))
    axis_u: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    axis_w: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    size: float = 0.1
    period: float = 10.0
    curve: str = "gerono"

    #: Name of this path in a spec and on the command line.
    kind: ClassVar[str] = "lemniscate"

    def __post_init__(self):
        """Validate and freeze the parameters."""
        u, w = plane_axes(self.axis_u, self.axis_w, "Lemniscate")
        if self.curve not in CURVES:
            raise InvalidParameter(
                f"Lemniscate.curve must be one of {', '.join(CURVES)}, got "
                f"{self.curve!r}"
            )
        set_fields(
            self,
            center=frozen_array(self.center, "Lemniscate.center", (3,)),
            axis_u=u,
            axis_w=w,
            size=positive(self.size, "Lemniscate.size"),
            period=positive(self.period, "Lemniscate.period"),
        )

    @classmethod
    def placed(cls, placement: Placement) -> Lemniscate:
        """The figure eight at the placement's start, half-width its size.

        One figure eight per lap of the placement's frequency.
        """
        return cls(
            placement.start,
            placement.axis_u,
            placement.axis_w,
            placement.size,
            1.0 / placement.frequency,
        )

    @property
    def omega(self) -> float:
        """Rate of θ in [rad/s]."""
        return 2.0 * math.pi / self.period

    def _plane(self, t: npt.ArrayLike, order: int) -> tuple[np.ndarray, np.ndarray]:
        """In-plane (x, y) or their ``order``-th time derivative, each (...,)."""
        theta = self.omega * np.asarray(t, dtype=float)
        a, om = self.size, self.omega
        s, c = np.sin(theta), np.cos(theta)
        s2, c2 = np.sin(2 * theta), np.cos(2 * theta)
        # Numerators and their θ-derivatives up to the second.
        nx = (a * s, a * c, -a * s)
        ny = (a / 2 * s2, a * c2, -2 * a * s2)
        if self.curve == "gerono":
            return nx[order] * om**order, ny[order] * om**order
        den = (1.5 + 0.5 * c2, -s2, -2 * c2)
        out = []
        for num in (nx, ny):
            f = num[0] / den[0]
            df = (num[1] - f * den[1]) / den[0]
            ddf = (num[2] - 2 * df * den[1] - f * den[2]) / den[0]
            out.append((f, df, ddf)[order] * om**order)
        return out[0], out[1]

    def _world(self, t: npt.ArrayLike, order: int) -> np.ndarray:
        x, y = self._plane(t, order)
        return x[..., None] * self.axis_u + y[..., None] * self.axis_w

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Position in [m]; shape (3,) for scalar t, (len(t), 3) otherwise."""
        return self.center + self._world(t, 0)

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Velocity in [m/s], same shapes as :meth:`position`."""
        return self._world(t, 1)

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Acceleration in [m/s^2], same shapes as :meth:`position`."""
        return self._world(t, 2)

    @property
    def duration(self) -> float | None:
        """None: the figure eight is periodic."""
        return None
