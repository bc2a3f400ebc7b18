"""Actuator saturation, |tau_i| <= limit_i: the simulator's, for any loop.

:class:`TorqueLimit` is what ``toolkit.simulate`` applies to the law's torque
before the plant gets it (``--saturate``, ``--torque-limit``), as an object
a loop of your own calls once a cycle: built from the URDF effort limits
(:meth:`TorqueLimit.from_model`) or a budget (one value or one per joint),
validated once, then :meth:`~TorqueLimit.apply` clips and
:meth:`~TorqueLimit.clips` tells whether it would, for a count or a warning::

    limit = TorqueLimit.from_model(model)  # or TorqueLimit.from_model(model, 50.0)
    clipped += limit.clips(tau)
    tau = limit.apply(tau)

Semantics (the simulator's, one function): each joint is clipped on its own
to [-limit_i, limit_i], the direction of tau is not kept; an infinite limit
leaves its joint free; a NaN torque stays NaN (the loop's divergence check
sees it first).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidParameter
from ..robot.model import RobotModel


def _numbers(value: npt.ArrayLike, name: str, example: str) -> np.ndarray:
    """``value`` as a new float array; refuse text, None, booleans, objects."""
    raw = np.asarray(value) if not isinstance(value, np.ndarray) else value
    if raw.dtype.kind not in "iuf":  # b: True is no torque; U/S/O: text, None
        raise InvalidParameter(
            f"{name} must be numbers [N m], got {value!r:.60}", fix=(name, example)
        )
    return np.asarray(raw, dtype=float)


def _limits(limit: npt.ArrayLike, name: str) -> np.ndarray:
    """``limit`` as a read-only float array, each value > 0 (inf allowed)."""
    try:
        array = np.array(_numbers(limit, name, "50.0"))  # a copy, made read-only
    except (TypeError, ValueError) as err:
        if isinstance(err, InvalidParameter):
            raise
        raise InvalidParameter(
            f"{name} must be numbers [N m], got {limit!r:.60}", fix=(name, "50.0")
        ) from None
    if array.ndim > 2:
        raise DimensionMismatch(
            f"{name} must be one limit per joint, shape (nv,) or (B, nv), got "
            f"shape {array.shape}"
        )
    if array.ndim == 0 or array.size == 0:
        raise DimensionMismatch(
            f"{name} must be one limit per joint, shape (nv,) or (B, nv), got "
            f"shape {array.shape}; use TorqueLimit.from_model(model, {name}) for "
            "one value"
        )
    if not np.all(array > 0):  # NaN fails too
        raise InvalidParameter(
            f"{name} must be > 0 N m (inf for no limit), got {array.tolist()}",
            fix=(name, "inf"),
        )
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class TorqueLimit:
    """The saturation |tau_i| <= limit_i [N m] of each joint.

    Attributes:
        limit: Per-joint limits [N m], shape (nv,) (or (B, nv): one row per
            run of a batch), each > 0 or inf (no limit); read-only.

    Raises:
        InvalidParameter: a limit that is not a number > 0 (NaN, 0, < 0,
            text, a boolean).
        DimensionMismatch: a scalar or empty ``limit`` (use
            :meth:`from_model` for one budget on every joint), or one of more
            than two dimensions.
    """

    limit: np.ndarray
    _lower: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        """Validate and store the limits read-only, with their negatives."""
        limit = _limits(self.limit, "limit")
        object.__setattr__(self, "limit", limit)
        object.__setattr__(self, "_lower", -limit)

    @classmethod
    def from_model(
        cls, model: RobotModel, budget: npt.ArrayLike | None = None
    ) -> TorqueLimit:
        """The arm's limits: its URDF effort limits, or a budget.

        Args:
            model: The controlled arm.
            budget: None for the URDF effort limits (a URDF's 0 reads as no
                limit), or a budget [N m]: one value for every joint or nv
                values, each > 0 or inf.

        Raises:
            InvalidParameter: a budget value that is not a number > 0 (a
                boolean such as True is refused, not read as 1 N m).
            DimensionMismatch: a budget of neither 1 nor nv values.
        """
        if budget is None:
            return cls(model.effort_limits)
        array = np.array(_limits(np.atleast_1d(budget), "budget")).reshape(-1)
        if array.size not in (1, model.nv):
            raise DimensionMismatch(
                f"budget has {array.size} values for a {model.nv}-joint arm; give "
                f"1 or {model.nv}"
            )
        return cls(np.broadcast_to(array, (model.nv,)).copy())

    @property
    def nv(self) -> int:
        """Number of joints limited."""
        return int(self.limit.shape[-1])

    def _check(self, tau: npt.ArrayLike) -> np.ndarray:
        """``tau`` as a float array whose last axis is nv long, or the error."""
        try:
            array = _numbers(tau, "tau", "an array of nv torques")
        except InvalidParameter:
            raise
        except (TypeError, ValueError):  # ragged lists and the like
            raise InvalidParameter(
                f"tau must be numbers [N m], got {tau!r:.60}",
                fix=("tau", "an array of nv torques"),
            ) from None
        if array.shape[-1:] != (self.nv,):
            raise DimensionMismatch(
                f"tau has shape {array.shape}; the limit is for {self.nv} joints"
            )
        return array

    def apply(self, tau: npt.ArrayLike) -> np.ndarray:
        """The torque tau [N m], shape (nv,) (or (B, nv)), clipped joint by joint.

        Raises:
            InvalidParameter: tau is not numbers (text, None, booleans).
            DimensionMismatch: tau's last axis is not nv long.
        """
        return self.clip(self._check(tau))

    def clip(self, tau: np.ndarray) -> np.ndarray:
        """:meth:`apply` without its checks, for a loop that checked tau.

        ``tau`` must already be a float array whose last axis is nv long
        (the simulator's loop checks the law's torque on its first step).
        """
        return np.clip(tau, self._lower, self.limit)

    def clips(self, tau: npt.ArrayLike) -> bool:
        """Whether :meth:`apply` changes tau: some |tau_i| above its limit."""
        return bool(np.any(np.abs(self._check(tau)) > self.limit))

    def clipped_joints(self, tau: npt.ArrayLike) -> np.ndarray:
        """Which joints of tau, shape (nv,) (or (B, nv)), exceed their limit."""
        return np.abs(self._check(tau)) > self.limit
