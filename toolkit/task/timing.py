"""The time grid of a run: duration, control period, integration substeps."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter

#: Most RK4 steps per control period.
MAX_SUBSTEPS = 10_000


def check_substeps(substeps: object) -> int:
    """Substeps as an int in [1, MAX_SUBSTEPS] (an integral float is accepted).

    Raises:
        InvalidParameter: for anything else.
    """
    whole = isinstance(substeps, (int, np.integer)) or (
        isinstance(substeps, (float, np.floating))
        and math.isfinite(substeps)
        and float(substeps).is_integer()
    )
    count = int(substeps) if whole and not isinstance(substeps, bool) else 0  # type: ignore[call-overload]
    if not 1 <= count <= MAX_SUBSTEPS:
        raise InvalidParameter(
            f"substeps must be an integer from 1 to {MAX_SUBSTEPS}, got {substeps}"
        )
    return count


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
        object.__setattr__(self, "substeps", check_substeps(self.substeps))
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
