"""The reference on a time grid, compiled (``toolkit/native/reference.cpp``).

The grid's four ways to a joint reference (:mod:`.grid`: the exact position
IK, the position field, the exact pose IK, the pose field) have a compiled
twin in the native extension, written against Pinocchio's C++ API with the
Python code's expressions in its order. The exact paths take only their
sequential part from it (the Newton IK of each sample, the Jacobians and
J̇q̇ at the solutions) and keep numpy's batched pinv and solve, so that the
exact position IK gives the Python reference bit for bit (the 6-D one
within ~1e-15: its Newton steps solve 6 x 6 systems with Eigen's LU); the
fields run whole. The Python code stays the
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
    positions: np.ndarray,
    q_init: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(q, J) of the exact position IK, or None if a sample's IK fails.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        positions: p at the grid's times, (N, 3).
        q_init: Start of the first sample's IK, (nq,).
        tol: Position residual [m] of each sample.

    Returns:
        q (N, nq) and the linear Jacobians there (N, 3, nv), Pinocchio's.
    """
    p = _c(positions)
    q_out, jac = np.empty((len(p), model.nq)), np.empty((len(p), 3, model.nv))
    failed = _ext().reference_position_exact(
        model.model.saveToString(),
        model.frame_id(frame),
        p,
        _c(q_init),
        tol,
        _ITERATIONS,
        _DAMPING,
        model.is_vector_space,
        q_out,
        jac,
    )
    return None if failed >= 0 else (q_out, jac)


def jdot_v(
    model: PinocchioModel, frame: str, q: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """J̇q̇ (N, 6) of the frame at N (q, v): [m/s^2; rad/s^2], world axes.

    ``model.frame_jdot_v6`` at each sample (its first 3 columns are
    ``frame_jdot_v``).
    """
    out = np.empty((len(q), 6))
    _ext().reference_jdot_v(
        model.model.saveToString(), model.frame_id(frame), _c(q), _c(v), out
    )
    return out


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
    target: tuple[np.ndarray, np.ndarray],
    q_init: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(q, J) of the exact pose IK (nv = 6), or None if a sample's IK fails.

    Args:
        model: The robot's model.
        frame: The tracked frame.
        target: p (N, 3) and R (N, 3, 3).
        q_init: Start of the first sample's IK, (nq,).

    Returns:
        q (N, nq) and the 6-D Jacobians there (N, 6, nv), Pinocchio's.
    """
    p, rotation = (_c(x) for x in target)
    q_out, jac = np.empty((len(p), model.nq)), np.empty((len(p), 6, model.nv))
    failed = _ext().reference_pose_exact(
        model.model.saveToString(),
        model.frame_id(frame),
        p,
        rotation,
        _c(q_init),
        _POSE_TOL,
        _ITERATIONS,
        _DAMPING,
        model.is_vector_space,
        q_out,
        jac,
    )
    return None if failed >= 0 else (q_out, jac)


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
