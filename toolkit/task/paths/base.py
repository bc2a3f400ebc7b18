"""The path contract: what any Cartesian task gives the IK, and its spec.

A path is a frozen, validated parameter object with the circle's methods:
``position(t)``, ``velocity(t)``, ``acceleration(t)`` (scalar t gives shape
(3,), an array t of shape (N,) gives (N, 3); [m], [m/s], [m/s^2] in the
robot's base frame), its ``duration`` [s] (None when periodic), an optional
orientation (``orientation(t)``: rotation matrices (3, 3) or (N, 3, 3), or
None for a position-only path; ``angular_velocity(t)`` [rad/s] and
``angular_acceleration(t)`` [rad/s^2] in the world frame), and ``spec()``, a
JSON-able dict of its kind and parameters that :func:`path_from_spec` turns
back into the same path. A new kind is one module and one
:func:`register_path`; a path drawn in a plane (:class:`PlanarPath`) that an
arm's placement can put in front of it also has a ``placed`` classmethod
(:mod:`toolkit.task.paths.placement`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...values import ArrayValue


@runtime_checkable
class CartesianPath(Protocol):
    """A Cartesian reference for a frame, with its time derivatives."""

    kind: ClassVar[str]

    @property
    def duration(self) -> float | None:
        """Time [s] after which the path rests at its end; None if periodic."""

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Position [m], (3,) for scalar t, (N, 3) for t of shape (N,)."""

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Velocity [m/s], shapes as :meth:`position`."""

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Acceleration [m/s^2], shapes as :meth:`position`."""

    def orientation(self, t: npt.ArrayLike) -> np.ndarray | None:
        """Rotation matrices (3, 3) or (N, 3, 3); None for position only."""

    def angular_velocity(self, t: npt.ArrayLike) -> np.ndarray | None:
        """World angular velocity [rad/s], shapes as :meth:`position`; or None."""

    def angular_acceleration(self, t: npt.ArrayLike) -> np.ndarray | None:
        """World angular acceleration [rad/s^2]; or None."""

    def spec(self) -> dict[str, Any]:
        """JSON-able kind and parameters (see :func:`path_from_spec`)."""


@runtime_checkable
class PlanarPath(CartesianPath, Protocol):
    """A Cartesian path drawn in a plane: a point of it and two in-plane axes."""

    @property
    def center(self) -> np.ndarray:
        """A point [m] of the plane (the path's centre), shape (3,)."""

    @property
    def axis_u(self) -> np.ndarray:
        """First in-plane unit axis, shape (3,)."""

    @property
    def axis_w(self) -> np.ndarray:
        """Second in-plane unit axis, orthogonal to u, shape (3,)."""


def plane_of(path: object) -> tuple[np.ndarray, np.ndarray] | None:
    """The in-plane axes (u, w) of a :class:`PlanarPath`; None for another path."""
    if isinstance(path, PlanarPath):
        return np.asarray(path.axis_u), np.asarray(path.axis_w)
    return None


#: Path classes by kind, filled by :func:`register_path`.
PATH_KINDS: dict[str, type] = {}

_T = TypeVar("_T", bound=type)


def register_path(cls: _T) -> _T:
    """Class decorator: make ``cls.kind`` known to :func:`path_from_spec`."""
    PATH_KINDS[cls.kind] = cls  # type: ignore[attr-defined]
    return cls


def _plain(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, tuple):
        return [_plain(x) for x in value]
    return value


def dataclass_spec(path: object) -> dict[str, Any]:
    """``{"kind": ..., field: value}`` of a path dataclass, arrays as lists."""
    spec: dict[str, Any] = {"kind": type(path).kind}  # type: ignore[attr-defined]
    for f in dataclasses.fields(path):  # type: ignore[arg-type]
        spec[f.name] = _plain(getattr(path, f.name))
    return spec


class PositionOnly:
    """Mixin of a path dataclass that prescribes a position only.

    Gives the contract's orientation members (all None) and ``spec()`` from
    the dataclass fields.
    """

    def orientation(self, t: npt.ArrayLike) -> np.ndarray | None:
        """None: position only (the IK may hold the tool's orientation)."""
        return None

    def angular_velocity(self, t: npt.ArrayLike) -> np.ndarray | None:
        """None: position only."""
        return None

    def angular_acceleration(self, t: npt.ArrayLike) -> np.ndarray | None:
        """None: position only."""
        return None

    def spec(self) -> dict[str, Any]:
        """``{"kind": ..., field: value, ...}``, arrays as lists."""
        return dataclass_spec(self)


def path_from_spec(spec: Mapping[str, Any]) -> CartesianPath:
    """The path a spec describes (the inverse of ``spec()``).

    Raises:
        InvalidParameter: unknown kind or parameter, or an invalid value.
    """
    kind = spec.get("kind")
    cls = PATH_KINDS.get(str(kind))
    if cls is None:
        raise InvalidParameter(
            f"unknown path kind {kind!r}; known kinds: {', '.join(sorted(PATH_KINDS))}"
        )
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(spec) - names - {"kind"})
    if unknown:
        raise InvalidParameter(
            f"{cls.__name__} has no parameter {', '.join(unknown)}; its parameters: "
            f"{', '.join(sorted(names))}"
        )
    params = {k: v for k, v in spec.items() if k != "kind"}
    return cls(**params)


# Validation helpers shared by the path classes --------------------------------
def frozen_array(value: object, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """Finite float array of the given shape (None: any length), read-only.

    Raises:
        InvalidParameter: naming ``name``, the shape wanted and the value.
    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{name} must be numbers of shape {_shape_text(shape)}, got {value!r}"
        ) from None
    if len(shape) == 1 and shape[0] is not None and array.size == shape[0]:
        array = array.reshape(-1)
    ok = array.ndim == len(shape) and all(
        want is None or have == want for have, want in zip(array.shape, shape)
    )
    if not ok:
        raise InvalidParameter(
            f"{name} must have shape {_shape_text(shape)}, got {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(f"{name} must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"


def positive(value: object, name: str) -> float:
    """``value`` as a positive finite float.

    Raises:
        InvalidParameter: naming ``name`` and the value.
    """
    number = _number(value, name)
    if not number > 0.0:
        raise InvalidParameter(f"{name} must be positive, got {value}")
    return number


def _number(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise InvalidParameter(f"{name} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise InvalidParameter(f"{name} must be finite, got {value}")
    return number


def plane_axes(u: object, w: object, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal in-plane axes (u, w), each (3,), validated.

    Raises:
        InvalidParameter: not unit vectors or not orthogonal.
    """
    axis_u = frozen_array(u, f"{owner}.axis_u", (3,))
    axis_w = frozen_array(w, f"{owner}.axis_w", (3,))
    for name, axis in (("axis_u", axis_u), ("axis_w", axis_w)):
        if abs(np.linalg.norm(axis) - 1.0) > 1e-9:
            raise InvalidParameter(
                f"{owner}.{name} must be a unit vector, got {axis.tolist()} "
                f"(norm {np.linalg.norm(axis):.6g})"
            )
    if abs(axis_u @ axis_w) > 1e-9:
        raise InvalidParameter(
            f"{owner}.axis_u and axis_w must be orthogonal, got u·w = "
            f"{axis_u @ axis_w:.3g}"
        )
    return axis_u, axis_w


def increasing_times(times: np.ndarray, name: str) -> None:
    """Refuse sample times that start before 0 or do not increase strictly.

    Raises:
        InvalidParameter: naming ``name`` (``Owner.field``) and the first
            sample out of order.
    """
    field = name.rsplit(".", 1)[-1]
    if times[0] < 0.0:
        raise InvalidParameter(f"{name} must be >= 0, got {times[0]}")
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise InvalidParameter(
            f"{name} must increase strictly, got {field}[{k}] = {times[k]} after "
            f"{field}[{k - 1}] = {times[k - 1]}"
        )


def normal_axes(normal: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """In-plane axes (u, w) of the plane of a normal: u = z × n, w = n × u.

    u is horizontal (x when n is vertical), so a vertical plane has w = z.

    Raises:
        InvalidParameter: not 3 finite numbers, or all zero.
    """
    n = np.asarray(normal, dtype=float).reshape(-1)
    if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) < 1e-9:
        raise InvalidParameter(
            f"Circle normal must be 3 finite numbers, not all zero, got "
            f"{np.asarray(normal).tolist()}"
        )
    n = n / np.linalg.norm(n)
    u = np.cross([0.0, 0.0, 1.0], n)
    if np.linalg.norm(u) < 1e-9:
        u = np.array([1.0, 0.0, 0.0])
    u = u / np.linalg.norm(u)
    return u, np.cross(n, u)


def set_fields(obj: object, **values: object) -> None:
    """Assign validated values to a frozen dataclass (in ``__post_init__``)."""
    for name, value in values.items():
        object.__setattr__(obj, name, value)


# Smooth rest-to-rest profile ---------------------------------------------------
def min_jerk(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend σ(x) = 10x³ - 15x⁴ + 6x⁵ and σ', σ'' on [0, 1].

    x is clipped to [0, 1], so σ is 0 before and 1 after (σ' = σ'' = 0 there,
    and at both ends): rest to rest with continuous acceleration.
    """
    x = np.clip(x, 0.0, 1.0)
    s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
    ds = 30.0 * x * x * (1.0 - x) ** 2
    dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return s, ds, dds


#: The largest σ'(x) of :func:`min_jerk`, at x = 1/2.
MIN_JERK_PEAK_RATE = 1.875


@dataclass(frozen=True, eq=False)
class Placement(ArrayValue):
    """Where a placed path goes: its start, plane, size and lap rate.

    Attributes:
        start: World position [m] where the path starts (a circle's or a
            figure eight's centre, a line's start), shape (3,).
        axis_u: First in-plane unit axis, shape (3,).
        axis_w: Second in-plane unit axis, orthogonal to u, shape (3,).
        size: Circle radius, figure-eight half-width, line length [m].
        frequency: Laps per second [Hz] of a periodic path (a figure eight's
            period is 1 / frequency).
    """

    start: np.ndarray
    axis_u: np.ndarray
    axis_w: np.ndarray
    size: float
    frequency: float = 0.1

    def __post_init__(self):
        """Validate and freeze."""
        for name in ("start", "axis_u", "axis_w"):
            value = frozen_array(getattr(self, name), f"Placement.{name}", (3,))
            object.__setattr__(self, name, value)
        object.__setattr__(self, "size", positive(self.size, "Placement.size"))
        frequency = positive(self.frequency, "Placement.frequency")
        object.__setattr__(self, "frequency", frequency)
