"""Desired joint trajectories: what the controllers track.

A :class:`JointTrajectory` is sampled on a time grid; :meth:`JointTrajectory.at`
looks it up at any time inside it, for loops that run at their own rate.
Between two samples it is the quintic Hermite polynomial through q, q̇ and
q̈ at both ends, so the q̇ and q̈ it returns are the exact first and second
derivatives of the q it returns, and all three are continuous across the
samples. For a reference whose q has a bounded sixth derivative, on an
interval of length h,

    |q - q_true| <= h^6 / 46080 max|q^(6)|,

(the Hermite remainder f^(6)(ξ)/6! (t - t_k)^3 (t - t_k+1)^3, largest at the
middle of the interval), and the errors of q̇ and q̈ are O(h^5) and O(h^4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import DimensionMismatch, InvalidParameter


@dataclass(frozen=True)
class JointTrajectory:
    """Desired joint trajectory sampled at times ``t``.

    Attributes:
        t: Sample times in [s], shape (N,).
        q: Configurations, shape (N, nq).
        v: Joint velocities in [rad/s], shape (N, nv).
        a: Joint accelerations in [rad/s^2], shape (N, nv).
        frame: Name of the tracked frame, if the trajectory comes from IK.
        position: Desired world position of that frame in [m], (N, 3).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    frame: str | None = None
    position: np.ndarray | None = None

    def head(self, count: int) -> JointTrajectory:
        """The first ``count`` samples."""
        return JointTrajectory(
            self.t[:count],
            self.q[:count],
            self.v[:count],
            self.a[:count],
            self.frame,
            None if self.position is None else self.position[:count],
        )

    def _locate(self, t: float) -> tuple[int, float]:
        """Sample k with t_k <= t < t_k+1 (the last interval at the end), and t."""
        times = self.t
        t = float(t)
        if not times[0] <= t <= times[-1]:
            raise InvalidParameter(
                f"t = {t!r} s is outside the reference, which spans "
                f"[{times[0]:g}, {times[-1]:g}] s"
            )
        k = int(np.searchsorted(times, t, side="right")) - 1
        return min(k, len(times) - 2), t

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) at any time inside the trajectory.

        Exact (the stored samples) at a sample time; in between, the quintic
        Hermite interpolation of the module docstring, whose q̇ and q̈ are the
        derivatives of its q.

        Args:
            t: Time in [s], t_0 <= t <= t_N-1.

        Returns:
            q_d of shape (nq,), v_d [rad/s] and a_d [rad/s^2] of shape (nv,)
            (new arrays).

        Raises:
            InvalidParameter: t outside the trajectory (or not a number), or
                fewer than two samples.
            DimensionMismatch: t between samples of a trajectory with
                nq != nv (continuous joints), which has no per-coordinate
                interpolation.
        """
        if len(self.t) < 2:
            raise InvalidParameter("a lookup needs a trajectory of two samples")
        k, t = self._locate(t)
        for j in (k, k + 1):
            if t == self.t[j]:
                return self.q[j].copy(), self.v[j].copy(), self.a[j].copy()
        if self.q.shape[1] != self.v.shape[1]:
            raise DimensionMismatch(
                f"the trajectory has nq = {self.q.shape[1]} != nv = "
                f"{self.v.shape[1]}: it can be looked up at its samples only"
            )
        h = float(self.t[k + 1] - self.t[k])
        s = (t - float(self.t[k])) / h
        q0, v0, a0 = self.q[k], self.v[k] * h, self.a[k] * h * h
        d = self.q[k + 1] - q0 - v0 - a0 / 2
        e = self.v[k + 1] * h - v0 - a0
        f = self.a[k + 1] * h * h - a0
        c3 = 10 * d - 4 * e + f / 2
        c4 = -15 * d + 7 * e - f
        c5 = 6 * d - 3 * e + f / 2
        q = q0 + s * (v0 + s * (a0 / 2 + s * (c3 + s * (c4 + s * c5))))
        v = v0 + s * (a0 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        a = a0 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        return q, v / h, a / (h * h)

    def position_at(self, t: float) -> np.ndarray:
        """Desired world position of the tracked frame at time t [m], (3,).

        Exact at a sample time; in between, linear interpolation of the
        samples, within h^2/8 max|p̈| of the true path (r ω^2 h^2 / 8 on a
        circle of radius r [m] at ω [rad/s]).

        Raises:
            InvalidParameter: t outside the trajectory, or no positions.
        """
        if self.position is None:
            raise InvalidParameter("the trajectory has no frame positions")
        if len(self.t) < 2:
            raise InvalidParameter("a lookup needs a trajectory of two samples")
        k, t = self._locate(t)
        s = (t - float(self.t[k])) / float(self.t[k + 1] - self.t[k])
        if s == 0.0:
            return self.position[k].copy()
        if s == 1.0:
            return self.position[k + 1].copy()
        return (1 - s) * self.position[k] + s * self.position[k + 1]
