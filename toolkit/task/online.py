"""Deprecated: :class:`OnlineCircleIK` is now a thin wrapper of the stream.

Use :class:`~toolkit.task.ik.stream.StreamingReference` (``at(t)``, the
real-time loop's ``Reference``): the closed-loop IK of the grid reference
(:mod:`toolkit.task.ik.field`), one instant per call, for any Cartesian
path. ``OnlineCircleIK(model, frame, circle, q_init).sample(t)`` builds one
with the given gains and returns its ``at(t)``; it warns once at
construction and goes in the next release.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

from ..robot.model import RobotModel
from .ik.stream import StreamingReference, StreamingSettings
from .paths.circle import Circle


class OnlineCircleIK:
    """Deprecated wrapper: a :class:`StreamingReference` that follows a circle.

    Args:
        model: Robot model with q in R^nv (no continuous joints).
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        q_init: Configuration near which the first sample is sought, shape
            (nq,) (the posture of the redundant mode's null-space term).
        singular_tol: Smallest singular value counted as regular [m/rad].
        task_gain: K of the closed-loop IK [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term [1/s].

    Raises:
        DimensionMismatch, FrameNotFound, InvalidParameter, UnreachableTarget:
            as :class:`StreamingReference`.
    """

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        circle: Circle,
        q_init: npt.ArrayLike,
        singular_tol: float = 1e-3,
        task_gain: float = 50.0,
        posture_gain: float = 1.0,
    ):
        """Build the stream (warns: use StreamingReference)."""
        warnings.warn(
            "OnlineCircleIK is deprecated and goes in the next release; use "
            "toolkit.task.StreamingReference(model, frame, path, q_init).at(t)",
            DeprecationWarning,
            stacklevel=2,
        )
        self.circle = circle
        settings = StreamingSettings(
            singular_tol=singular_tol, task_gain=task_gain, posture_gain=posture_gain
        )
        self.stream = StreamingReference(model, frame, circle, q_init, settings)

    @property
    def redundant(self) -> bool:
        """True when the arm has more joints than the task's rank (CLIK mode)."""
        return self.stream.redundant

    @property
    def rank(self) -> int:
        """Rank of the task at ``q_init``."""
        return self.stream.rank

    def position(self, t: float) -> np.ndarray:
        """Desired world position of the frame at t [s], in [m], shape (3,)."""
        return self.circle.position(float(t))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) at time t [s]: :meth:`StreamingReference.at`."""
        return self.stream.at(t)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) at time t [s] (copies), as :meth:`at`."""
        q, v, a = self.stream.at(t)
        return q.copy(), v.copy(), a.copy()
