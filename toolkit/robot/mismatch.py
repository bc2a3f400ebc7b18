"""Plant-side model mismatch: the same arm with other masses (and a payload).

The controller keeps its nominal model; the simulator integrates the copy
made here, so the controller's model is wrong the way a real robot's is.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidParameter
from .model import PinocchioModel, RobotModel


def mismatched_model(
    model: RobotModel,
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
        InvalidParameter: for a bad scale or payload, a payload without
            frame, or a model that is not a :class:`PinocchioModel`.
    """
    if not isinstance(model, PinocchioModel):
        raise InvalidParameter(
            f"a model mismatch needs a PinocchioModel (its inertias), got "
            f"{type(model).__name__}; load the robot with PinocchioModel.from_urdf"
        )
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
