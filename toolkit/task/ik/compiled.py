"""The reference on a time grid, compiled (``toolkit/native/reference.cpp``).

The grid's four ways to a joint reference (:mod:`.grid`: the exact position
IK, the position field, the exact pose IK, the pose field) have a compiled
twin in the native extension, written against Pinocchio's C++ API with the
Python code's expressions in its order. The Python code stays the
specification and the fallback: :func:`extension_for` gives the extension
only for a :class:`~toolkit.robot.model.PinocchioModel` when it imports,
the path is sampled here in Python (the compiled side takes arrays), the
checks before the IK (reach, plane) and after it (singular values, joint
limits) stay in :mod:`.grid`, and a sample whose Newton iteration fails
makes these functions return None, so that the grid runs its Python code and
raises the error with its message.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from ... import native
from ...robot.model import PinocchioModel, RobotModel
from .settings import PathIKSettings

#: Iterations and damping [m] of the Newton IK at each sample (the defaults
#: of :func:`~.solve.solve_position_ik` and :func:`~.solve.solve_pose_ik`).
_ITERATIONS, _DAMPING = 200, 1e-6
#: Tolerance of the exact pose IK at each sample (solve_pose_ik's default).
_POSE_TOL = 1e-12


def extension_for(model: RobotModel) -> ModuleType | None:
    """The compiled extension if it imports and the model is Pinocchio's, else None."""
    ext = native.extension()
    if ext is None or not isinstance(model, PinocchioModel):
        return None
    return ext


def _ext() -> ModuleType:
    ext = native.extension()
    if ext is None:  # the grid asked extension_for first
        raise RuntimeError("the compiled reference is not built")
    return ext


def _outputs(
    model: PinocchioModel, count: int, singular: int
) -> tuple[np.ndarray, ...]:
    nq, nv = model.nq, model.nv
    return (
        np.empty((count, nq)),
        np.empty((count, nv)),
        np.empty((count, nv)),
        np.empty((count, singular)),
    )


def _c(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def position_exact(
    model: PinocchioModel,
    frame: str,
    samples: tuple[np.ndarray, np.ndarray, np.ndarray],
    q_init: np.ndarray,
    tol: float,
    singular_tol: float,
) -> tuple[np.ndarray, ...] | None:
    """(q, q̇, q̈, σ) of the exact position IK, or None if a sample's IK fails.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        samples: p, ṗ, p̈ at the grid's times, each (N, 3).
        q_init: Start of the first sample's IK, (nq,).
        tol: Position residual [m] of each sample.
        singular_tol: The pseudo-inverse's cut-off [m/rad].

    Returns:
        q (N, nq), q̇ and q̈ (N, nv), and the linear Jacobian's singular
        values (N, min(3, nv)).
    """
    p, pd, pdd = (_c(x) for x in samples)
    out = _outputs(model, len(p), min(3, model.nv))
    failed = _ext().reference_position_exact(
        model.model.saveToString(),
        model.frame_id(frame),
        p,
        pd,
        pdd,
        _c(q_init),
        tol,
        _ITERATIONS,
        _DAMPING,
        model.is_vector_space,
        singular_tol,
        *out,
    )
    return None if failed >= 0 else out


def position_field(
    model: PinocchioModel,
    frame: str,
    stages: tuple[np.ndarray, np.ndarray],
    q0: np.ndarray,
    posture: np.ndarray,
    settings: PathIKSettings,
    basis: np.ndarray | None,
    h: float,
) -> tuple[np.ndarray, ...]:
    """(q, q̇, q̈, σ) of the position field (:class:`~.field.PositionField`) from q0.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        stages: p and ṗ at the stage times (:func:`~.field.stage_times`),
            each (4, N, 3).
        q0: The solution's start (the first sample's IK), (nq,).
        posture: q* of the null-space term, (nq,).
        settings: The gains.
        basis: Rows (r, 3) of the task space, None for R³.
        h: Step [s] of the grid.
    """
    stage_p, stage_v = (_c(x) for x in stages)
    out = _outputs(model, stage_p.shape[1], min(3, model.nv))
    rows = np.zeros((0, 3)) if basis is None else _c(basis)
    _ext().reference_position_field(
        model.model.saveToString(),
        model.frame_id(frame),
        stage_p,
        stage_v,
        _c(q0),
        _c(posture),
        settings.task_gain,
        settings.posture_gain,
        rows,
        h,
        *out,
    )
    return out


def pose_exact(
    model: PinocchioModel,
    frame: str,
    target: tuple[np.ndarray, ...],
    q_init: np.ndarray,
) -> tuple[np.ndarray, ...] | None:
    """(q, q̇, q̈, σ) of the exact pose IK (nv = 6), or None if a sample's IK fails.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        target: p (N, 3), R (N, 3, 3), [ṗ; ω] (N, 6) and [p̈; α] (N, 6).
        q_init: Start of the first sample's IK, (nq,).

    Returns:
        q (N, nq), q̇ and q̈ (N, nv), and the 6-D Jacobian's singular values
        (N, 6).
    """
    p, rotation, twist, accel = (_c(x) for x in target)
    out = _outputs(model, len(p), 6)
    failed = _ext().reference_pose_exact(
        model.model.saveToString(),
        model.frame_id(frame),
        p,
        rotation,
        twist,
        accel,
        _c(q_init),
        _POSE_TOL,
        _ITERATIONS,
        _DAMPING,
        model.is_vector_space,
        *out,
    )
    return None if failed >= 0 else out


def pose_field(
    model: PinocchioModel,
    frame: str,
    stages: tuple[np.ndarray, ...],
    q0: np.ndarray,
    posture: np.ndarray,
    settings: PathIKSettings,
    h: float,
) -> tuple[np.ndarray, ...]:
    """(q, q̇, q̈, σ) of the pose field (:class:`~.field.PoseField`) from q0.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        stages: p, ṗ, R, ω at the stage times (:func:`~.field.stage_times`),
            (4, N, 3) and R (4, N, 3, 3).
        q0: The solution's start (the first sample's IK), (nq,).
        posture: q* of the null-space term, (nq,).
        settings: The gains.
        h: Step [s] of the grid.

    Returns:
        q (N, nq), q̇ and q̈ (N, nv), and the 6-D Jacobian's singular values
        (N, min(6, nv)).
    """
    p, v, rotation, omega = (_c(x) for x in stages)
    out = _outputs(model, p.shape[1], min(6, model.nv))
    _ext().reference_pose_field(
        model.model.saveToString(),
        model.frame_id(frame),
        p,
        v,
        rotation,
        omega,
        _c(q0),
        _c(posture),
        settings.task_gain,
        settings.posture_gain,
        h,
        *out,
    )
    return out
