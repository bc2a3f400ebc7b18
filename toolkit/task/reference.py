"""Desired joint trajectories: what the controllers track."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
