"""Joint friction felt by the plant only (the controller does not model it)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter
from ..values import ArrayValue


@dataclass(frozen=True, eq=False)
class Friction(ArrayValue):
    """Joint friction τ_f = b q̇ + f_c sign(q̇), opposing motion (plant only).

    Attributes:
        viscous: b in [N m s/rad], scalar or shape (nv,), finite, >= 0.
        coulomb: f_c in [N m], scalar or shape (nv,), finite, >= 0.
    """

    viscous: npt.ArrayLike = 0.0
    coulomb: npt.ArrayLike = 0.0

    def __post_init__(self):
        """Validate: finite, non-negative coefficients."""
        for name in ("viscous", "coulomb"):
            given = getattr(self, name)
            try:
                value = np.atleast_1d(np.array(given, dtype=float))
                numbers = np.asarray(given).dtype.kind in "iuf"
            except (TypeError, ValueError):
                value, numbers = np.atleast_1d(np.nan), False
            if not numbers:
                raise InvalidParameter(
                    f"Friction.{name} must be numbers (scalar or per joint), "
                    f"got {given!r}"
                )
            if np.any(value < 0) or not np.all(np.isfinite(value)):
                raise InvalidParameter(
                    f"Friction.{name} must be finite and >= 0, got {value.tolist()}"
                )
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def torque(self, v: np.ndarray) -> np.ndarray:
        """Friction torque b v + f_c sign(v) [N m] at joint velocity v (nv,)."""
        return self.viscous * v + self.coulomb * np.sign(v)
