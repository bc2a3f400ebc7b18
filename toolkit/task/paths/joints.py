"""A joint-space trajectory from samples, interpolated with consistent derivatives."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from ...values import ArrayValue
from ..reference import JointTrajectory
from .base import frozen_array, increasing_times


def _names(value: object) -> tuple[str, ...]:
    """Joint names as a tuple of strings; a single string is refused."""
    names: tuple[object, ...] = ()
    if not isinstance(value, str):
        try:
            names = tuple(value)  # type: ignore[arg-type]
        except TypeError:
            names = ()
    if not names or not all(isinstance(n, str) for n in names):
        raise InvalidParameter(
            "JointPath.joint_names must be a sequence of joint names (strings, one "
            f"per column of q), got {value!r}"
        )
    return tuple(str(n) for n in names)


#: The most samples a :class:`JointPath` takes (100 s at 1 kHz).
MAX_SAMPLES = 100_000


@dataclass(frozen=True, eq=False)
class JointPath(ArrayValue):
    """Joint positions q(t) through samples, by a quintic spline.

    Between the samples q is the quintic interpolating spline (scipy
    ``make_interp_spline``, k = 5, C4) with zero velocity and acceleration at
    the first and the last sample, so q̇ and q̈ are its exact derivatives and
    resting before the first and after the last sample keeps q̈ continuous.
    No IK.

    Attributes:
        t: Sample times in [s], shape (N,), N >= 2, >= 0, strictly increasing.
        q: Joint positions in [rad] (or [m]), shape (N, nj).
        joint_names: Name of each column of ``q``, length nj.
    """

    t: np.ndarray
    q: np.ndarray
    joint_names: tuple[str, ...]

    #: Name of this path in a spec and on the command line.
    kind: ClassVar[str] = "joints"

    def __post_init__(self):
        """Validate and freeze the samples."""
        t = frozen_array(self.t, "JointPath.t", (None,))
        q = frozen_array(self.q, "JointPath.q", (len(t), None))
        names = _names(self.joint_names)
        if len(t) < 2:
            raise InvalidParameter(
                f"JointPath.t needs at least 2 samples, got {len(t)}"
            )
        if len(t) > MAX_SAMPLES:
            raise InvalidParameter(
                f"JointPath.t has {len(t)} samples, at most {MAX_SAMPLES} are taken; "
                "sample the trajectory more coarsely (the spline is C4)"
            )
        increasing_times(t, "JointPath.t")
        if len(names) != q.shape[1] or len(set(names)) != len(names):
            raise InvalidParameter(
                f"JointPath.joint_names must be {q.shape[1]} distinct names, got "
                f"{list(names)}"
            )
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "joint_names", names)
        self._spline  # noqa: B018 (built now, once)

    @functools.cached_property
    def _spline(self) -> Any:
        from scipy.interpolate import make_interp_spline  # heavy: imported when used

        rest = [(1, np.zeros(self.q.shape[1])), (2, np.zeros(self.q.shape[1]))]
        return make_interp_spline(self.t, self.q, k=5, bc_type=(rest, rest))

    @property
    def duration(self) -> float:
        """Time of the last sample [s]; the path rests there afterwards."""
        return float(self.t[-1])

    def _evaluate(self, t: npt.ArrayLike, order: int) -> np.ndarray:
        times = np.asarray(t, dtype=float)
        clipped = np.clip(times, self.t[0], self.t[-1])
        out = self._spline(clipped, order)
        if order:
            inside = (times >= self.t[0]) & (times <= self.t[-1])
            out = out * inside[..., None]
        return out

    def position(self, t: npt.ArrayLike) -> np.ndarray:
        """Joint positions, shape (nj,) for scalar t, (len(t), nj) otherwise."""
        return self._evaluate(t, 0)

    def velocity(self, t: npt.ArrayLike) -> np.ndarray:
        """Joint velocities [rad/s], shapes as :meth:`position`."""
        return self._evaluate(t, 1)

    def acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """Joint accelerations [rad/s^2], shapes as :meth:`position`."""
        return self._evaluate(t, 2)

    def sample(self, times: npt.ArrayLike) -> JointTrajectory:
        """The joint reference on a time grid (N,): q, q̇, q̈ of the spline."""
        times = np.asarray(times, dtype=float)
        return JointTrajectory(
            t=times,
            q=self.position(times),
            v=self.velocity(times),
            a=self.acceleration(times),
        )

    def limit_violation(
        self, lower: npt.ArrayLike, upper: npt.ArrayLike, per_interval: int = 16
    ) -> tuple[int, int, float] | None:
        """First (interval k, joint j, value) where the spline leaves [lower, upper].

        The spline is sampled ``per_interval`` times between samples k and
        k + 1; None when it stays within the limits (shape (nj,) each).
        """
        fractions = np.arange(1, per_interval) / per_interval
        grid = (self.t[:-1, None] + np.diff(self.t)[:, None] * fractions).reshape(-1)
        q = self.position(grid)
        outside = (q < np.asarray(lower)) | (q > np.asarray(upper))
        if not outside.any():
            return None
        m, j = (int(x) for x in np.argwhere(outside)[0])
        return m // (per_interval - 1), j, float(q[m, j])

    def spec(self) -> dict[str, Any]:
        """``{"kind": "joints", "t": [...], "q": [[...]], "joint_names": [...]}``."""
        return {
            "kind": self.kind,
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "joint_names": list(self.joint_names),
        }
