"""Base class of the joint-space sliding mode controllers.

Every controller here computes a commanded joint acceleration a* from the
tracking error and turns it into torque with the model's inverse dynamics,
tau = M(q) a* + C(q, v) v + G(q) (one ``rnea`` call, equal to
``crba(q) @ a* + nonLinearEffects(q, v)``). The paper's laws (eqs. 35, 44,
61-62) all have this form, with g(x) = M^-1 and f(x) = -M^-1 (C v + G).
"""

from __future__ import annotations

import abc
import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidGains
from ..model import RobotModel
from ..sliding_surfaces import SwitchingFunction, switching_function


class ControlOutput(NamedTuple):
    """What a controller returns at one control instant."""

    tau: np.ndarray
    """Joint torque in [N m], shape (nv,)."""
    s: np.ndarray
    """Sliding variable, shape (nv,)."""
    bound: np.ndarray | None
    """Error bound δψ(t) per joint for prescribed performance, else None."""


def gain_vector(value: npt.ArrayLike, owner: str, name: str) -> np.ndarray:
    """Read-only float array of a positive, finite gain (scalar or per joint).

    Raises:
        InvalidGains: naming ``owner.name`` and the value received.
    """
    array = np.array(value, dtype=float).reshape(-1)
    if array.size == 0 or not np.all(np.isfinite(array)) or np.any(array <= 0):
        raise InvalidGains(
            f"{owner}.{name} must be positive and finite, got "
            f"{np.asarray(value).tolist()}"
        )
    array.setflags(write=False)
    return array


def positive_scalar(value: float, owner: str, name: str) -> float:
    """Validated positive finite float."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidGains(
            f"{owner}.{name} must be a positive number, got {value!r}"
        ) from None
    if not (math.isfinite(number) and number > 0.0):
        raise InvalidGains(f"{owner}.{name} must be positive, got {value}")
    return number


def odd_integer(value, owner: str, name: str) -> int:
    """Validated positive odd integer (FTSMC's a, b; NFTSMC's p, q)."""
    if (
        isinstance(value, bool)
        or not float(value).is_integer()
        or value <= 0
        or int(value) % 2 == 0
    ):
        raise InvalidGains(
            f"{owner}.{name} must be a positive odd integer, got {value}"
        )
    return int(value)


def check_switching(gains, owner: str) -> None:
    """Validate and freeze the ``switching``/``phi`` fields of a gains object."""
    from ..sliding_surfaces import SWITCHING_LAWS

    if gains.switching not in SWITCHING_LAWS:
        raise InvalidGains(
            f"{owner}.switching must be one of {', '.join(SWITCHING_LAWS)}, got "
            f"{gains.switching!r}"
        )
    object.__setattr__(gains, "phi", gain_vector(gains.phi, owner, "phi"))


def per_joint(gain: np.ndarray, nv: int, owner: str, name: str) -> np.ndarray:
    """Broadcast a gain of length 1 or nv to shape (nv,).

    Raises:
        DimensionMismatch: for any other length.
    """
    if gain.size == 1:
        return np.full(nv, gain[0])
    if gain.size != nv:
        raise DimensionMismatch(
            f"{owner}.{name} has {gain.size} values but the robot has "
            f"nv = {nv} joints; give 1 or {nv} values"
        )
    return gain.copy()


class Controller(abc.ABC):
    """Joint-space tracking controller over a :class:`RobotModel`.

    Args:
        model: Model the controller uses (need not be the plant's).
        gains: Frozen gains object of the concrete controller.
        switching: Switching law applied to s; default: the one the gains
            name (``sign``, as the paper, unless ``switching``/``phi`` are set).
    """

    #: Short name used in tables and on the command line.
    name: str = "controller"

    def __init__(
        self,
        model: RobotModel,
        gains,
        switching: SwitchingFunction | None = None,
    ):
        """Bind the gains to the model's dimension."""
        self.model = model
        self.gains = gains
        if switching is None:
            kind = getattr(gains, "switching", "sign")
            phi = getattr(gains, "phi", 0.05)
            phi = phi if np.size(phi) <= 1 else per_joint(phi, model.nv, "gains", "phi")
            switching = switching_function(kind, phi)
        self.switching = switching
        self._inverse_dynamics = model.inverse_dynamics
        self._vector_space = bool(getattr(model, "is_vector_space", False))
        self._bind(model.nv)

    @abc.abstractmethod
    def _bind(self, nv: int) -> None:
        """Store per-joint gain arrays of shape (nv,)."""

    @abc.abstractmethod
    def acceleration(
        self, t: float, e: np.ndarray, de: np.ndarray, a_d: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Commanded acceleration, sliding variable and bound (or None).

        Args:
            t: Time in [s].
            e: Position error q - q_d, shape (nv,).
            de: Velocity error v - v_d, shape (nv,).
            a_d: Desired acceleration, shape (nv,).
        """

    def check_initial_state(self, e0: np.ndarray, de0: np.ndarray) -> None:  # noqa: B027
        """Raise if the control law is undefined at t = 0 (default: never)."""

    def error(self, q: np.ndarray, q_d: np.ndarray) -> np.ndarray:
        """Position error e = q - q_d (a ``difference`` on non-flat joints)."""
        if self._vector_space:
            return q - q_d
        return self.model.difference(q_d, q)

    def compute(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
    ) -> ControlOutput:
        """Joint torque for state (q, v) and reference (q_d, v_d, a_d).

        Args:
            t: Time in [s].
            q: Configuration, shape (nq,).
            v: Joint velocity in [rad/s], shape (nv,).
            q_d: Desired configuration, shape (nq,).
            v_d: Desired velocity in [rad/s], shape (nv,).
            a_d: Desired acceleration in [rad/s^2], shape (nv,).
        """
        # self.error(q, q_d), inlined: this runs at every control step.
        e = q - q_d if self._vector_space else self.model.difference(q_d, q)
        a, s, bound = self.acceleration(t, e, v - v_d, a_d)
        return ControlOutput(self._inverse_dynamics(q, v, a), s, bound)
