"""Plant-side variations: model mismatch (masses, payload) and joint friction.

The controller keeps its nominal :class:`~toolkit.robot.PinocchioModel`; the
simulator integrates a different one, so the controller's model is wrong the
way a real robot's is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ..exceptions import InvalidParameter
from ..robot.model import PinocchioModel
from ..values import ArrayValue


def mismatched_model(
    model: PinocchioModel,
    mass_scale: float = 1.0,
    payload: float = 0.0,
    frame: str | None = None,
) -> PinocchioModel:
    """Copy of ``model`` with every link's inertia scaled and a payload added.

    Args:
        model: Nominal model.
        mass_scale: Factor on every link's mass and rotational inertia
            (1.2 = +20 %), positive and finite.
        payload: Point mass [kg] added at the origin of ``frame``, finite, >= 0.
        frame: Frame carrying the payload (the tracked frame).

    Raises:
        InvalidParameter: for a bad scale or payload, or a payload without frame.
    """
    if not (math.isfinite(mass_scale) and mass_scale > 0):
        raise InvalidParameter(
            f"mass_scale must be positive and finite, got {mass_scale}"
        )
    if not (math.isfinite(payload) and payload >= 0):
        raise InvalidParameter(f"payload must be finite and >= 0 kg, got {payload}")
    changed = model.model.copy()
    for i in range(1, changed.njoints):
        inertia = changed.inertias[i]
        changed.inertias[i] = pin.Inertia(
            inertia.mass * mass_scale, inertia.lever, inertia.inertia * mass_scale
        )
    if payload > 0:
        if frame is None:
            raise InvalidParameter("a payload needs the frame that carries it")
        f = changed.frames[model.frame_id(frame)]
        point = pin.Inertia(payload, np.zeros(3), np.zeros((3, 3)))
        changed.inertias[f.parentJoint] = changed.inertias[f.parentJoint] + (
            f.placement.act(point)
        )
    return model.with_model(changed)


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
            value = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if np.any(value < 0) or not np.all(np.isfinite(value)):
                raise InvalidParameter(
                    f"Friction.{name} must be finite and >= 0, got {value.tolist()}"
                )
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def torque(self, v: np.ndarray) -> np.ndarray:
        """Friction torque b v + f_c sign(v) [N m] at joint velocity v (nv,)."""
        return self.viscous * v + self.coulomb * np.sign(v)
