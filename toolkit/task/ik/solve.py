"""IK at one sample: a frame's position, or its pose, from a start configuration.

Damped least squares, iterated with ``model.integrate``, and the one small
symmetric positive definite solve (:func:`solve_spd`) that every IK of the
toolkit runs on the task space's 1 to 3 dimensions.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ...exceptions import UnreachableTarget
from ...robot.model import PoseModel, RobotModel
from ..so3 import rotation_error


def fmt_point(point: np.ndarray) -> str:
    """A point as ``(x, y, z)`` with 4 decimals, for messages."""
    return "(" + ", ".join(f"{x:.4f}" for x in point) + ")"


def solve_spd(
    g: np.ndarray, b: np.ndarray, damping_sq: float = 0.0
) -> tuple[np.ndarray, float, float]:
    """Solve (g + damping_sq I) x = b for a symmetric g of size 1 to 3.

    Cramer's rule in plain floats (``np.linalg.solve`` costs 5-15 µs a call
    on 3x3, more than the IK step): g must be positive definite once damped.

    Returns:
        x of shape (n,), and the damped matrix's determinant and trace (for
        a 3x3 one, λ_min >= 4 det / trace²: a regularity check without SVD).
    """
    size = len(b)
    if size == 3:
        (a00, a01, a02), (_, a11, a12), (_, _, a22) = g.tolist()
        a00, a11, a22 = a00 + damping_sq, a11 + damping_sq, a22 + damping_sq
        b0, b1, b2 = b.tolist()
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        det = a00 * c00 + a01 * c01 + a02 * c02
        c11 = a00 * a22 - a02 * a02
        c12 = a01 * a02 - a00 * a12
        c22 = a00 * a11 - a01 * a01
        x = np.array(
            [
                (c00 * b0 + c01 * b1 + c02 * b2) / det,
                (c01 * b0 + c11 * b1 + c12 * b2) / det,
                (c02 * b0 + c12 * b1 + c22 * b2) / det,
            ]
        )
        return x, det, a00 + a11 + a22
    if size == 2:
        (g00, g01), (_, g11) = g.tolist()
        g00, g11 = g00 + damping_sq, g11 + damping_sq
        b0, b1 = b.tolist()
        det = g00 * g11 - g01 * g01
        x = np.array([(g11 * b0 - g01 * b1) / det, (g00 * b1 - g01 * b0) / det])
        return x, det, g00 + g11
    g00 = float(g[0, 0]) + damping_sq
    return b / g00, g00, g00


def solve_position_ik(
    model: RobotModel,
    frame: str,
    target: npt.ArrayLike,
    q_init: npt.ArrayLike,
    tol: float = 1e-11,
    max_iterations: int = 200,
    damping: float = 1e-6,
) -> np.ndarray:
    """Configuration that puts a frame's origin at a target point.

    Damped least squares, dq = Jᵀ (J Jᵀ + λ² I)⁻¹ (p* - p(q)), iterated
    from ``q_init`` with ``model.integrate``; the step is capped at 0.5 rad.

    Args:
        model: Robot model.
        frame: Name of the frame to place.
        target: World position in [m], shape (3,).
        q_init: Start of the iteration, shape (nq,).
        tol: Position residual accepted, in [m].
        max_iterations: Iterations before giving up.
        damping: Damping λ in [m].

    Returns:
        The configuration, shape (nq,).

    Raises:
        UnreachableTarget: if the residual is still above ``tol``.
    """
    target = np.asarray(target, dtype=float)
    q = np.array(q_init, dtype=float)
    damping_sq = damping**2
    for _ in range(max_iterations):
        error = target - model.frame_position(q, frame)
        if error @ error < tol * tol:
            return q
        jac = model.frame_jacobian(q, frame)
        dq = jac.T @ solve_spd(jac @ jac.T, error, damping_sq)[0]
        step = np.abs(dq).max()
        if step > 0.5:
            dq *= 0.5 / step
        q = model.integrate(q, dq)
    residual = np.linalg.norm(target - model.frame_position(q, frame))
    if residual < 1e-6:
        raise UnreachableTarget(
            f"IK for target {fmt_point(target)} m of frame '{frame}' stalled at a "
            f"residual of {residual:.2e} m after {max_iterations} iterations "
            f"(tolerance {tol:g} m): the target is in reach but the Jacobian is "
            "ill-conditioned there; move the circle or the start posture"
        )
    raise UnreachableTarget(
        f"target {fmt_point(target)} m is out of reach of frame '{frame}' "
        f"(closest residual {residual:.2e} m after {max_iterations} "
        "iterations)"
    )


def pose_error(
    model: PoseModel, frame: str, q: np.ndarray, rotation: np.ndarray, position
) -> np.ndarray:
    """Pose error [p_d - p(q); log(R_d R(q)ᵀ)], shape (6,), [m] and [rad]."""
    r, p = model.frame_placement(q, frame)
    return np.concatenate([position - p, rotation_error(rotation, r)])


def solve_pose_ik(
    model: PoseModel,
    frame: str,
    rotation: npt.ArrayLike,
    position: npt.ArrayLike,
    q_init: npt.ArrayLike,
    tol: float = 1e-12,
    max_iterations: int = 200,
    damping: float = 1e-6,
) -> np.ndarray:
    """Configuration that puts a frame at a pose (position and orientation).

    Damped least squares dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e on the 6-D error, from
    ``q_init``, steps capped at 0.5 rad.

    Args:
        model: Robot model with orientations.
        frame: Frame to place.
        rotation: World orientation, shape (3, 3).
        position: World position [m], shape (3,).
        q_init: Start of the iteration, shape (nq,).
        tol: Norm of the error accepted ([m] and [rad] together).
        max_iterations: Iterations before giving up.
        damping: Damping λ.

    Raises:
        UnreachableTarget: if the error is still above ``tol``.
    """
    rotation = np.asarray(rotation, dtype=float)
    position = np.asarray(position, dtype=float)
    q = np.array(q_init, dtype=float)
    eye = damping**2 * np.eye(6)
    for _ in range(max_iterations):
        error = pose_error(model, frame, q, rotation, position)
        if error @ error < tol * tol:
            return q
        jac = model.frame_jacobian6(q, frame)
        dq = jac.T @ np.linalg.solve(jac @ jac.T + eye, error)
        step = np.abs(dq).max()
        if step > 0.5:
            dq *= 0.5 / step
        q = model.integrate(q, dq)
    error = pose_error(model, frame, q, rotation, position)
    raise UnreachableTarget(
        f"pose at {fmt_point(position)} m of frame '{frame}' is out of reach "
        f"(position residual {np.linalg.norm(error[:3]):.2e} m, orientation "
        f"{np.linalg.norm(error[3:]):.2e} rad after {max_iterations} iterations)"
    )


def solve_samples(
    model: RobotModel,
    solve: Callable[[int, np.ndarray], np.ndarray],
    count: int,
    q_init: np.ndarray,
) -> np.ndarray:
    """IK at ``count`` samples, each warm-started from the ones before, (count, nq).

    ``solve(k, q_start)`` is the IK of sample k. Sample k >= 3 starts from
    the quadratic extrapolation of the three before it (error O(Ts³ q⃛), so
    one Newton step reaches the tolerance) when q is a vector space, else
    from the previous sample; sample 0 from ``q_init``.
    """
    q_out = np.empty((count, model.nq))
    q = q_init
    extrapolate = model.is_vector_space
    for k in range(count):
        if k >= 3 and extrapolate:
            q = 3.0 * (q_out[k - 1] - q_out[k - 2]) + q_out[k - 3]
        q = solve(k, q)
        q_out[k] = q
    return q_out
