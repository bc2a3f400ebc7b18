"""Settings of the path IK: singularity threshold and closed-loop gains."""

from __future__ import annotations

from dataclasses import dataclass

from ..paths.base import positive


@dataclass(frozen=True)
class PathIKSettings:
    """How the joint reference of a path is computed.

    Attributes:
        singular_tol: Smallest singular value of the tracked frame's
            Jacobian that counts as regular, in [m/rad] (position) or
            [1] (the 6-D Jacobian, linear and angular rows).
        task_gain: K of the closed-loop IK, in [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term, in [1/s].
    """

    singular_tol: float = 1e-3
    task_gain: float = 50.0
    posture_gain: float = 1.0

    def __post_init__(self):
        """Validate: every setting positive and finite."""
        for name in ("singular_tol", "task_gain", "posture_gain"):
            value = positive(getattr(self, name), f"PathIKSettings.{name}")
            object.__setattr__(self, name, value)
