"""Plant-side variations: model mismatch (masses, payload) and joint friction.

The controller keeps its nominal :class:`~toolkit.model.PinocchioModel`; the
simulator integrates a different one, so the controller's model is wrong the
way a real robot's is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .exceptions import InvalidParameter
from .model import PinocchioModel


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
            (1.2 = +20 %), positive.
        payload: Point mass [kg] added at the origin of ``frame``, >= 0.
        frame: Frame carrying the payload (the tracked frame).

    Raises:
        InvalidParameter: for a non-positive scale or a negative payload.
    """
    if not mass_scale > 0:
        raise InvalidParameter(f"mass_scale must be positive, got {mass_scale}")
    if not payload >= 0:
        raise InvalidParameter(f"payload must be >= 0 kg, got {payload}")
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
    result = PinocchioModel(changed)
    result.urdf_path, result.package_dirs = model.urdf_path, model.package_dirs
    result._full_model, result._lock_ids = model._full_model, model._lock_ids
    return result


@dataclass(frozen=True)
class Friction:
    """Joint friction τ_f = b q̇ + f_c sign(q̇), opposing motion (plant only).

    Attributes:
        viscous: b in [N m s/rad], shape (nv,) or scalar, >= 0.
        coulomb: f_c in [N m], shape (nv,) or scalar, >= 0.
    """

    viscous: np.ndarray
    coulomb: np.ndarray

    def __post_init__(self):
        """Validate: non-negative coefficients."""
        for name in ("viscous", "coulomb"):
            value = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if np.any(value < 0) or not np.all(np.isfinite(value)):
                raise InvalidParameter(
                    f"Friction.{name} must be >= 0, got {value.tolist()}"
                )
            object.__setattr__(self, name, value)


class FrictionPlant:
    """A :class:`~toolkit.model.RobotModel` whose forward dynamics feel friction.

    Everything but ``forward_dynamics`` is delegated to the wrapped model.
    """

    def __init__(self, model: PinocchioModel, friction: Friction):
        """Wrap ``model``."""
        self._model = model
        self._viscous = np.broadcast_to(friction.viscous, (model.nv,)).copy()
        self._coulomb = np.broadcast_to(friction.coulomb, (model.nv,)).copy()
        self._fd = model.forward_dynamics

    def __getattr__(self, name):
        """Delegate to the wrapped model."""
        return getattr(self._model, name)

    def forward_dynamics(self, q, v, tau):
        """Aba with tau - b v - f_c sign(v)."""
        return self._fd(q, v, tau - self._viscous * v - self._coulomb * np.sign(v))
