"""Gaussian measurement noise on the controller's view of q and q̇."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the controller's measurements of q and q̇.

    Attributes:
        std_q: Standard deviation on every joint position [rad], >= 0.
        std_v: Standard deviation on every joint velocity [rad/s], >= 0.
        seed: Seed of the generator (an integer >= 0): the same seed gives
            the same noise.
    """

    std_q: float = 0.0
    std_v: float = 0.0
    seed: int = 0

    def __post_init__(self):
        """Validate: finite non-negative deviations, a non-negative integer seed."""
        for name in ("std_q", "std_v"):
            value = getattr(self, name)
            number = isinstance(
                value, (int, float, np.integer, np.floating)
            ) and not isinstance(value, (bool, np.bool_))
            if not (number and math.isfinite(value) and value >= 0):
                raise InvalidParameter(
                    f"MeasurementNoise.{name} must be finite and >= 0, got {value}"
                )
        if (
            isinstance(self.seed, (bool, np.bool_))
            or not isinstance(self.seed, (int, float, np.integer, np.floating))
            or not math.isfinite(self.seed)
            or not float(self.seed).is_integer()
            or self.seed < 0
        ):
            raise InvalidParameter(
                f"MeasurementNoise.seed must be an integer >= 0, got {self.seed}"
            )

    def samples(self, count: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
        """Noise on q and q̇ for ``count`` instants, each (count, nv)."""
        rng = np.random.default_rng(int(self.seed))
        return (
            rng.normal(0.0, self.std_q, (count, nv)),
            rng.normal(0.0, self.std_v, (count, nv)),
        )
