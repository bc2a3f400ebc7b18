"""What the plant does differently from the nominal model: the run conditions.

:class:`Conditions` is the value a scenario holds (all off by default);
:func:`plant_conditions` turns it, for one robot, into the arguments
:func:`~toolkit.sim.simulate` takes (:class:`PlantConditions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter
from ..robot.model import PinocchioModel
from .disturbances import Disturbance, DisturbanceSpec, resolve_disturbance
from .noise import MeasurementNoise
from .plant import Friction, mismatched_model
from .simulation import torque_limits


def _finite(value: float, name: str, minimum: float, strict: bool = False) -> float:
    ok = (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and (value > minimum if strict else value >= minimum)
    )
    if not ok:
        rule = f"> {minimum:g}" if strict else f">= {minimum:g}"
        raise InvalidParameter(f"{name} must be finite and {rule}, got {value}")
    return float(value)


@dataclass(frozen=True)
class Conditions:
    """Robustness conditions of a run, all off by default.

    Attributes:
        disturbance: Joint-torque disturbance (see :mod:`toolkit.sim.disturbances`),
            or None.
        mass_scale: Plant link masses and inertias over the model's (1.2 =
            +20 %); the controller keeps the nominal model.
        payload: Point mass [kg] at the tracked frame, in the plant only.
        noise_q: Std of Gaussian noise on measured q [rad].
        noise_v: Std of Gaussian noise on measured q̇ [rad/s].
        seed: Seed of the measurement noise, an integer >= 0.
        torque_limit: Actuator limit(s) [N m], 1 or nv values; empty for none
            (see ``saturate``).
        saturate: Saturate at the URDF effort limits when no ``torque_limit``
            is given.
        friction_viscous: Viscous friction b [N m s/rad], plant only.
        friction_coulomb: Coulomb friction f_c [N m], plant only.
    """

    disturbance: DisturbanceSpec | None = None
    mass_scale: float = 1.0
    payload: float = 0.0
    noise_q: float = 0.0
    noise_v: float = 0.0
    seed: int = 0
    torque_limit: tuple[float, ...] = ()
    saturate: bool = False
    friction_viscous: float = 0.0
    friction_coulomb: float = 0.0

    def __post_init__(self):
        """Validate every number: finite and in range."""
        set_ = object.__setattr__
        set_(self, "mass_scale", _finite(self.mass_scale, "mass_scale", 0.0, True))
        for name in (
            "payload",
            "noise_q",
            "noise_v",
            "friction_viscous",
            "friction_coulomb",
        ):
            set_(self, name, _finite(getattr(self, name), name, 0.0))
        seed = self.seed
        if (
            isinstance(seed, bool)
            or not isinstance(seed, (int, np.integer))
            or seed < 0
        ):
            raise InvalidParameter(f"seed must be an integer >= 0, got {seed}")
        limits = tuple(float(x) for x in np.atleast_1d(self.torque_limit))
        if not all(math.isfinite(x) and x > 0 for x in limits):
            raise InvalidParameter(
                f"torque_limit must be positive and finite, got {list(limits)}"
            )
        set_(self, "torque_limit", limits)
        if not isinstance(self.saturate, (bool, np.bool_)):
            raise InvalidParameter(
                f"saturate must be True or False, got {self.saturate}"
            )
        set_(self, "saturate", bool(self.saturate))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the fields, in order."""
        return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class PlantConditions:
    """The plant and what acts on it, as :func:`~toolkit.sim.simulate` takes them.

    Attributes:
        plant: Model integrated as the robot (the nominal one unless mismatched).
        disturbance: d(t) in [N m], or None.
        torque_limit: Saturation per joint [N m], shape (nv,), or None.
        noise: Measurement noise, or None.
        friction: Plant friction, or None.
    """

    plant: PinocchioModel
    disturbance: Disturbance | None = None
    torque_limit: np.ndarray | None = None
    noise: MeasurementNoise | None = None
    friction: Friction | None = None


def plant_conditions(
    model: PinocchioModel,
    conditions: Conditions,
    frame: str,
    paper_scale: npt.ArrayLike | None = None,
) -> PlantConditions:
    """Plant, disturbance, saturation, noise and friction for one robot.

    Args:
        model: The controller's (nominal) model.
        conditions: What differs from the nominal run.
        frame: Tracked frame (carries the payload).
        paper_scale: Per-joint scale of the ``paper`` disturbance, shape (nv,)
            (None: unscaled, the paper arm).

    Raises:
        InvalidParameter: a disturbance or limit that does not fit the robot.
    """
    plant = model
    if conditions.mass_scale != 1.0 or conditions.payload != 0.0:
        plant = mismatched_model(
            model, conditions.mass_scale, conditions.payload, frame
        )
    friction = None
    if conditions.friction_viscous or conditions.friction_coulomb:
        friction = Friction(conditions.friction_viscous, conditions.friction_coulomb)
    limit = None
    if conditions.torque_limit:
        limit = torque_limits(conditions.torque_limit, model.nv)
    elif conditions.saturate:
        limit = model.effort_limits
    noise = None
    if conditions.noise_q or conditions.noise_v:
        noise = MeasurementNoise(
            conditions.noise_q, conditions.noise_v, conditions.seed
        )
    disturbance = resolve_disturbance(conditions.disturbance, model.nv, paper_scale)
    return PlantConditions(plant, disturbance, limit, noise, friction)
