"""The run conditions, split by where they act.

:class:`Conditions` is the value a scenario holds (all off by default). For
one robot it becomes two values: :class:`PlantConditions`, what acts on the
plant (model mismatch, friction, disturbance; :func:`plant_conditions`), and
:class:`LoopConditions`, what acts between plant and controller (sensing:
measurement noise and where the velocity comes from; actuation: torque limit;
:func:`loop_conditions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidParameter
from ..robot.mismatch import mismatched_model
from ..robot.model import RobotModel
from ..values import ArrayValue
from .disturbances import Disturbance, DisturbanceValue, resolve_disturbance
from .friction import Friction
from .noise import MeasurementNoise
from .sensing import Sensing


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

    disturbance: DisturbanceValue | None = None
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
        try:
            array = np.atleast_1d(np.asarray(self.torque_limit))
            numbers = array.ndim == 1 and (array.size == 0 or array.dtype.kind in "iuf")
        except (TypeError, ValueError):
            numbers = False
        if not numbers:
            raise InvalidParameter(
                "torque_limit must be numbers (one, or one per joint) [N m], got "
                f"{self.torque_limit!r}"
            )
        limits = tuple(float(x) for x in array)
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


def torque_limits(limit: npt.ArrayLike | None, nv: int) -> np.ndarray | None:
    """Actuator limits as shape (nv,), from 1 or nv positive values (or None).

    Raises:
        DimensionMismatch: neither 1 nor nv values.
        InvalidParameter: a limit that is not positive (NaN included).
    """
    if limit is None:
        return None
    array = np.array(limit, dtype=float).reshape(-1)
    if array.size not in (1, nv):
        raise DimensionMismatch(
            f"torque_limit has {array.size} values for a {nv}-joint arm; give 1 or {nv}"
        )
    if not np.all(array > 0):
        raise InvalidParameter(f"torque_limit must be positive, got {array.tolist()}")
    return np.broadcast_to(array, (nv,)).copy()


@dataclass(frozen=True)
class PlantConditions:
    """What acts on the plant: the model it integrates, d(t) and friction.

    Attributes:
        model: Model integrated as the robot (the nominal one unless
            ``mismatched``).
        disturbance: d(t) in [N m], or None.
        friction: Plant friction, or None.
        mismatched: True when ``model`` is a copy with other masses (or a
            payload), which only a Pinocchio plant can integrate.
    """

    model: RobotModel
    disturbance: Disturbance | None = None
    friction: Friction | None = None
    mismatched: bool = False


@dataclass(frozen=True, eq=False)
class LoopConditions(ArrayValue):
    """What acts between the plant and the controller: sensing and actuation.

    Attributes:
        noise: Measurement noise seen by the controller (sensing), or None.
        torque_limit: Saturation |tau_i| <= limit_i [N m] of the controller's
            output (actuation): 1 or nv positive values (a read-only float
            array, shape (1,) or (nv,), checked against the arm when it is
            simulated), or None for ideal actuators.
        sensing: Where the controller's velocity comes from (sensing): the
            plant's (``exact``, the default) or an estimator fed the measured
            q (see :mod:`toolkit.sim.sensing`).

    Raises:
        InvalidParameter: a limit that is not a positive number (NaN
            included), or a ``sensing`` that is not a :class:`Sensing`.
    """

    noise: MeasurementNoise | None = None
    torque_limit: npt.ArrayLike | None = None
    sensing: Sensing = field(default_factory=Sensing)

    def __post_init__(self):
        """Validate the sensing and the limit: positive numbers, stored read-only."""
        if not isinstance(self.sensing, Sensing):
            raise InvalidParameter(
                f"sensing must be a Sensing (velocity exact, levant or fd), got "
                f"{self.sensing!r}"
            )
        if self.torque_limit is None:
            return
        try:
            limit = np.array(self.torque_limit, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"torque_limit must be numbers, got {self.torque_limit!r}"
            ) from None
        if limit.size == 0 or not np.all(limit > 0):
            raise InvalidParameter(
                f"torque_limit must be positive, got {limit.tolist()}"
            )
        limit.setflags(write=False)
        object.__setattr__(self, "torque_limit", limit)


def plant_conditions(
    model: RobotModel,
    conditions: Conditions,
    frame: str,
    paper_scale: npt.ArrayLike | None = None,
) -> PlantConditions:
    """Plant model, disturbance and friction of one robot.

    Args:
        model: The controller's (nominal) model.
        conditions: What differs from the nominal run.
        frame: Tracked frame (carries the payload).
        paper_scale: Per-joint scale of the ``paper`` disturbance, shape (nv,)
            (None: unscaled, the paper arm).

    Raises:
        InvalidParameter: a disturbance or mismatch that does not fit the robot.
    """
    plant = model
    mismatched = conditions.mass_scale != 1.0 or conditions.payload != 0.0
    if mismatched:
        plant = mismatched_model(
            model, conditions.mass_scale, conditions.payload, frame
        )
    friction = None
    if conditions.friction_viscous or conditions.friction_coulomb:
        friction = Friction(conditions.friction_viscous, conditions.friction_coulomb)
    disturbance = resolve_disturbance(conditions.disturbance, model.nv, paper_scale)
    return PlantConditions(plant, disturbance, friction, mismatched)


def loop_conditions(
    model: RobotModel, conditions: Conditions, sensing: Sensing | None = None
) -> LoopConditions:
    """Measurement noise, torque limit and velocity sensing of one robot.

    Args:
        model: The controller's model.
        conditions: The scenario's conditions (noise, limits).
        sensing: Where the controller's velocity comes from (None: exact).

    Raises:
        InvalidParameter, DimensionMismatch: a limit or a per-joint Levant L
            that does not fit the robot, velocity estimated on an arm whose
            q is not a vector.
    """
    sensing = Sensing() if sensing is None else sensing
    if not sensing.exact:
        sensing.lipschitz_for(model.nv)
        check_estimable(model)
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
    return LoopConditions(noise, limit, sensing)


def check_estimable(model: RobotModel) -> None:
    """Refuse a velocity estimate on an arm whose q is not a vector (nq != nv).

    Raises:
        InvalidParameter: naming the fix (exact velocity).
    """
    if not model.is_vector_space:
        raise InvalidParameter(
            "velocity estimation differentiates q element by element, and this "
            "arm's configuration is not a vector (continuous or free joints); "
            "use velocity exact"
        )
