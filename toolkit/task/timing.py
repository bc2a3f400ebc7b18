"""The time grid of a run: duration, control period, integration substeps."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter


@dataclass(frozen=True)
class Timing:
    """Control instants t_k = k Ts, k = 0..N, and RK4 steps per period.

    Attributes:
        duration: Simulated time T in [s], a whole number of periods.
        dt: Control period Ts in [s] (zero-order hold).
        substeps: RK4 steps per control period, >= 1.
    """

    duration: float = 10.0
    dt: float = 1e-3
    substeps: int = 1

    def __post_init__(self):
        """Validate: positive finite times, whole periods, integer substeps."""
        for name in ("duration", "dt"):
            value = getattr(self, name)
            if not (
                isinstance(value, (int, float))
                and not isinstance(value, bool)
                and math.isfinite(value)
                and value > 0
            ):
                raise InvalidParameter(
                    f"{name} must be positive and finite, got {value}"
                )
        if (
            isinstance(self.substeps, bool)
            or not isinstance(self.substeps, (int, float))
            or not float(self.substeps).is_integer()
            or self.substeps < 1
        ):
            raise InvalidParameter(
                f"substeps must be a positive integer, got {self.substeps}"
            )
        object.__setattr__(self, "substeps", int(self.substeps))
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise InvalidParameter(
                f"duration {self.duration} s is not a whole number of control "
                f"periods dt = {self.dt} s"
            )

    @property
    def steps(self) -> int:
        """Number N of control periods."""
        return round(self.duration / self.dt)

    @property
    def times(self) -> np.ndarray:
        """Control instants t_k = k Ts, k = 0..N, shape (N + 1,)."""
        return np.arange(self.steps + 1) * self.dt
