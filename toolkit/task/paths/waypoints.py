"""Cartesian waypoints joined by a C2 spline, timed by given times or limits.

Geometry: a spline c(u) through the points, at least C2 in its parameter u.
With given times u is the time itself and the spline is a quintic (scipy
``make_interp_spline``, k = 5) at rest at the first and the last point (zero
velocity and acceleration), so holding before and after is C2. Without times u
is the cumulative chord length, the spline is natural, and u(t) follows our
own rest-to-rest profile: a minimum-jerk ramp of u̇ from 0 to a cruise rate
r, a cruise, and the mirror ramp down. With g = max |c'| and k = max |c''|
over the spline, |ṗ| <= g u̇ and |p̈| <= k u̇² + g |ü|, so the rate
r = min(v / g, sqrt(a / 2k)) and the ramp time T_r = 1.875 g r / (a - k r²)
keep the speed below ``speed`` and the acceleration below ``accel`` by
construction (a short path lowers r until both ramps fit).

Why not toppra or ruckig (both have wheels here): toppra's time-optimal
parametrisation is bang-bang in the path acceleration, so p̈ and the joint
reference's q̈ jump at every switch, which a torque-level sliding-mode law
feels as spikes; it also needs the path gridded and a QP per grid point.
ruckig's community edition plans its own motion per axis between states and
does not follow a given geometric path through intermediate waypoints; on
the 1-D parameter it would ignore the curvature term k u̇². The profile here
is closed form, continuous in acceleration and jerk, within both limits by
construction, and adds no dependency; it is not time-optimal (it cruises at
the rate the tightest bend allows).

Orientation (optional roll-pitch-yaw per point): R(u) = R_i exp(σ(x) φ_i)
on segment i, φ_i = log(R_iᵀ R_i+1), x the segment's fraction of u and σ the
minimum-jerk blend, so the angular velocity σ̇ R_i φ_i keeps its axis on a
segment and comes to rest at each waypoint (C2 on SO(3)).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...values import ArrayValue
from ..so3 import exp3, log3, rpy_matrix
from .base import (
    MIN_JERK_PEAK_RATE,
    dataclass_spec,
    frozen_array,
    increasing_times,
    min_jerk,
    positive,
    register_path,
    set_fields,
)

#: The most points a :class:`Waypoints` takes (its spline bounds sample 257
#: points a segment: 10,000 points are about 60 MB).
MAX_POINTS = 10_000
#: The farthest a point may be from the base frame's origin [m] (no arm
#: reaches a kilometre; larger values overflow the spline's arithmetic).
MAX_DISTANCE = 1e3
#: Points per spline segment where max |c'| is sampled, and the margin on it.
_BOUND_SAMPLES = 256
_BOUND_MARGIN = 1.02


@dataclass(frozen=True)
class _RestToRest:
    """u(t) from 0 to ``length``: ramp up, cruise at ``rate``, ramp down."""

    length: float
    rate: float
    ramp: float

    @property
    def duration(self) -> float:
        """Time [s] from rest at 0 to rest at ``length``."""
        return self.length / self.rate + self.ramp

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """u, u̇, ü at times t (N,)."""
        r, tr, total = self.rate, self.ramp, self.duration
        t = np.clip(t, 0.0, total)
        down = t > total / 2
        tau = np.where(down, total - t, t)  # time from the nearer end
        x = tau / tr
        s, ds, _ = min_jerk(x)
        # On the ramp u̇ = r σ(x), u = r T_r ∫σ, ü = r σ'(x) / T_r.
        x_c = np.clip(x, 0.0, 1.0)
        integral = x_c**4 * (2.5 + x_c * (-3.0 + x_c))
        u_near = np.where(x < 1.0, r * tr * integral, r * tr / 2 + r * (tau - tr))
        du = np.where(x < 1.0, r * s, r)
        ddu = np.where(x < 1.0, r * ds / tr, 0.0)
        return (
            np.where(down, self.length - u_near, u_near),
            du,
            np.where(down, -ddu, ddu),
        )


def _fit_profile(length: float, g: float, k: float, speed: float, accel: float):
    rate = speed / g
    if k > 0.0:
        rate = min(rate, math.sqrt(accel / (2.0 * k)))
    ramp = MIN_JERK_PEAK_RATE * g * rate / (accel - k * rate * rate)
    if rate * ramp > length:  # the two ramps do not fit: slow down
        rate = math.sqrt(length * accel / (MIN_JERK_PEAK_RATE * g + length * k))
        ramp = MIN_JERK_PEAK_RATE * g * rate / (accel - k * rate * rate)
    return _RestToRest(length, rate, ramp)


@register_path
@dataclass(frozen=True, eq=False)
class Waypoints(ArrayValue):
    """Cartesian points joined smoothly (see the module docstring).

    Attributes:
        points: World positions in [m], shape (N, 3), N >= 2.
        times: Time of each point in [s], shape (N,), >= 0 and strictly
            increasing; None to time the path by ``speed`` and ``accel``.
        speed: Largest speed of the frame in [m/s] (without times).
        accel: Largest acceleration of the frame in [m/s^2] (without times).
        rpy: Roll, pitch, yaw of each point in [rad], shape (N, 3); None for
            a position-only path.
    """

    points: np.ndarray
    times: np.ndarray | None = None
    speed: float = 0.1
    accel: float = 0.5
    rpy: np.ndarray | None = None

    #: Name of this path in a spec and on the command line.
    kind: ClassVar[str] = "waypoints"

    def __post_init__(self):
        """Validate, freeze, and build the spline and its time law."""
        points = frozen_array(self.points, "Waypoints.points", (None, 3))
        count = len(points)
        if count < 2:
            raise InvalidParameter(
                f"Waypoints.points needs at least 2 points, got {count}"
            )
        if count > MAX_POINTS:
            raise InvalidParameter(
                f"Waypoints.points has {count} points, at most {MAX_POINTS} are "
                "taken; give fewer points (the spline joins them smoothly)"
            )
        far = np.flatnonzero(np.abs(points).max(axis=1) > MAX_DISTANCE)
        if far.size:
            k = int(far[0])
            raise InvalidParameter(
                f"Waypoints.points[{k}] = {points[k].tolist()} is more than "
                f"{MAX_DISTANCE:g} m from the base frame's origin; give positions "
                "in metres in the robot's base frame"
            )
        set_fields(
            self,
            points=points,
            speed=positive(self.speed, "Waypoints.speed"),
            accel=positive(self.accel, "Waypoints.accel"),
        )
        if self.rpy is not None:
            set_fields(self, rpy=frozen_array(self.rpy, "Waypoints.rpy", (count, 3)))
        if self.times is not None:
            set_fields(self, times=_check_times(self.times, count))
            limits = [
                f"{name} = {getattr(self, name):g}"
                for name in ("speed", "accel")
                if getattr(self, name) != _DEFAULT_LIMITS[name]
            ]
            if limits:
                raise InvalidParameter(
                    f"Waypoints with times take no speed or accel limits (got "
                    f"{', '.join(limits)}): the times set the timing; drop the times "
                    "or the limits"
                )
        self._geometry  # noqa: B018 (built now: a bad path fails at construction)

    @functools.cached_property
    def _geometry(self) -> _Geometry:
        return _build_geometry(self)

    @property
    def duration(self) -> float | None:
        """Time [s] at which the path reaches its last point and rests."""
        law = self._geometry.law
        return float(self._geometry.knots[-1]) if law is None else law.duration

    def _parameter(self, t: npt.ArrayLike):
        """(u, u̇, ü) at t, each flattened to (M,), and the shape of t."""
        times = np.asarray(t, dtype=float)
        flat = np.atleast_1d(times).reshape(-1)
        geometry = self._geometry
        if geometry.law is not None:
            return (*geometry.law.evaluate(flat), times.shape)
        knots = geometry.knots
        inside = (flat >= knots[0]) & (flat <= knots[-1])
        u = np.clip(flat, knots[0], knots[-1])
        return u, inside.astype(float), np.zeros_like(u), times.shape

    @staticmethod
    def _shape(out: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        return out.reshape(shape + out.shape[1:])

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Position in [m]; shape (3,) for scalar t, t.shape + (3,) otherwise."""
        u, _, _, shape = self._parameter(t)
        return self._shape(self._geometry.spline(u), shape)

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Velocity c'(u) u̇ in [m/s], same shapes as :meth:`position`."""
        u, du, _, shape = self._parameter(t)
        return self._shape(self._geometry.d1(u) * du[:, None], shape)

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Acceleration c''(u) u̇² + c'(u) ü in [m/s^2], shapes as :meth:`position`."""
        u, du, ddu, shape = self._parameter(t)
        geometry = self._geometry
        out = geometry.d2(u) * (du * du)[:, None] + geometry.d1(u) * ddu[:, None]
        return self._shape(out, shape)

    def _segments(self, t: npt.ArrayLike):
        u, du, ddu, shape = self._parameter(t)
        knots = self._geometry.knots
        i = np.clip(np.searchsorted(knots, u, side="right") - 1, 0, len(knots) - 2)
        width = knots[i + 1] - knots[i]
        s, ds, dds = min_jerk((u - knots[i]) / width)
        rate = ds * du / width
        accel = dds * (du / width) ** 2 + ds * ddu / width
        return i, s, rate, accel, shape

    def orientation(self, t: npt.ArrayLike) -> np.ndarray | None:
        """Rotation matrices (3, 3) or (N, 3, 3); None without ``rpy``."""
        if self.rpy is None:
            return None
        i, s, _, _, shape = self._segments(t)
        rotations, steps = self._geometry.rotations, self._geometry.steps
        out = np.array([rotations[j] @ exp3(x * steps[j]) for j, x in zip(i, s)])
        return self._shape(out, shape)

    def angular_velocity(self, t: npt.ArrayLike) -> np.ndarray | None:
        """World angular velocity [rad/s], (3,) or (N, 3); None without ``rpy``."""
        if self.rpy is None:
            return None
        i, _, rate, _, shape = self._segments(t)
        return self._shape(self._geometry.axes[i] * rate[:, None], shape)

    def angular_acceleration(self, t: npt.ArrayLike) -> np.ndarray | None:
        """World angular acceleration [rad/s^2]; None without ``rpy``."""
        if self.rpy is None:
            return None
        i, _, _, accel, shape = self._segments(t)
        return self._shape(self._geometry.axes[i] * accel[:, None], shape)

    def spec(self) -> dict[str, Any]:
        """``{"kind": "waypoints", "points": [[x, y, z], ...], ...}``."""
        return dataclass_spec(self)


#: The limits of a path timed by them; a path with times keeps these values.
_DEFAULT_LIMITS = {"speed": 0.1, "accel": 0.5}


@dataclass(frozen=True)
class _Geometry:
    """What a :class:`Waypoints` computes once: spline, time law, rotations."""

    knots: np.ndarray  # (N,) parameter u of each point
    spline: Any  # c(u), (M,) -> (M, 3)
    d1: Any
    d2: Any
    law: _RestToRest | None  # None: u is the time
    rotations: np.ndarray  # (N, 3, 3), or (0, 3, 3) without rpy
    steps: np.ndarray  # (N - 1, 3) body rotation vector of each segment
    axes: np.ndarray  # (N - 1, 3) the same in world axes


def _build_geometry(path: Waypoints) -> _Geometry:
    from scipy.interpolate import CubicSpline, make_interp_spline  # heavy: when used

    points = path.points
    if path.times is not None:
        knots = path.times
        rest = [(1, np.zeros(3)), (2, np.zeros(3))]
        spline = make_interp_spline(knots, points, k=5, bc_type=(rest, rest))
        law = None
    else:
        knots = _chord_knots(points)
        spline = CubicSpline(knots, points, bc_type="natural", axis=0)
        g, k = _spline_bounds(spline, knots)
        law = _fit_profile(float(knots[-1]), g, k, path.speed, path.accel)
    rotations = np.zeros((0, 3, 3))
    steps = axes = np.zeros((0, 3))
    if path.rpy is not None:
        rotations = np.array([rpy_matrix(*angles) for angles in path.rpy])
        steps = np.array([log3(a.T @ b) for a, b in zip(rotations[:-1], rotations[1:])])
        axes = np.einsum("kij,kj->ki", rotations[:-1], steps)
    return _Geometry(
        knots,
        spline,
        spline.derivative(1),
        spline.derivative(2),
        law,
        rotations,
        steps,
        axes,
    )


def _check_times(value: object, count: int) -> np.ndarray:
    times = frozen_array(value, "Waypoints.times", (count,))
    increasing_times(times, "Waypoints.times")
    return times


def _chord_knots(points: np.ndarray) -> np.ndarray:
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if np.any(chords < 1e-9):
        k = int(np.argmax(chords < 1e-9))
        raise InvalidParameter(
            f"Waypoints.points[{k}] and points[{k + 1}] are the same point; remove "
            "one, or give times to pause there"
        )
    knots = np.concatenate([[0.0], np.cumsum(chords)])
    knots.setflags(write=False)
    return knots


def _spline_bounds(spline: Any, knots: np.ndarray) -> tuple[float, float]:
    """(g, k): bounds of |c'(u)| (sampled, with a margin) and |c''(u)| (exact).

    c'' is piecewise linear, so its largest norm is at a knot.
    """
    fractions = np.linspace(0.0, 1.0, _BOUND_SAMPLES + 1)
    grid = (knots[:-1, None] + np.diff(knots)[:, None] * fractions).reshape(-1)
    g = float(np.linalg.norm(spline.derivative(1)(grid), axis=1).max())
    k = float(np.linalg.norm(spline.derivative(2)(knots), axis=1).max())
    return _BOUND_MARGIN * g, k
