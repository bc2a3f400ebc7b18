"""Inverse kinematics: Cartesian reference to a desired joint trajectory.

Positions come from closed-loop IK (damped least squares on the frame's
linear Jacobian, steps applied with ``pin.integrate``), warm-started from the
previous sample so the solution stays on the branch of the initial
configuration. Velocities and accelerations come from differential
kinematics, q̇ = J⁺ ṗ and q̈ = J⁺ (p̈ - J̇ q̇).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import UnreachableTarget
from ..robot.model import RobotModel
from .circle import Circle
from .reference import JointTrajectory


def _fmt(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in point) + ")"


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
    eye = np.eye(3) * damping**2
    for _ in range(max_iterations):
        error = target - model.frame_position(q, frame)
        if error @ error < tol * tol:
            return q
        jac = model.frame_jacobian(q, frame)
        dq = jac.T @ np.linalg.solve(jac @ jac.T + eye, error)
        step = np.abs(dq).max()
        if step > 0.5:
            dq *= 0.5 / step
        q = model.integrate(q, dq)
    residual = np.linalg.norm(target - model.frame_position(q, frame))
    if residual < 1e-6:
        raise UnreachableTarget(
            f"IK for target {_fmt(target)} m of frame '{frame}' stalled at a "
            f"residual of {residual:.2e} m after {max_iterations} iterations "
            f"(tolerance {tol:g} m): the target is in reach but the Jacobian is "
            "ill-conditioned there; move the circle or the start posture"
        )
    raise UnreachableTarget(
        f"target {_fmt(target)} m is out of reach of frame '{frame}' "
        f"(closest residual {residual:.2e} m after {max_iterations} "
        "iterations)"
    )


def _limit_violation(
    model: RobotModel, q_traj: np.ndarray
) -> tuple[int, str, float, float, float] | None:
    """First (sample, joint name, value, lower, upper) outside the limits."""
    mask = model.bounded_coordinates
    if not mask.any():
        return None
    lower, upper = model.lower_limits, model.upper_limits
    hits = np.argwhere(((q_traj < lower) | (q_traj > upper)) & mask)
    if not hits.size:
        return None
    k, i = (int(x) for x in hits[0])  # row-major: the earliest sample first
    name = model.coordinate_joints[i]
    return k, name, float(q_traj[k, i]), float(lower[i]), float(upper[i])


def track_circle(
    model: RobotModel,
    frame: str,
    circle: Circle,
    times: npt.ArrayLike,
    q_init: npt.ArrayLike,
    singular_tol: float = 1e-3,
    task_gain: float = 50.0,
    posture_gain: float = 1.0,
) -> JointTrajectory:
    """Desired joint trajectory whose frame follows a circle.

    Non-redundant arms (rank of the linear Jacobian equal to nv, e.g. the
    planar 2-DoF arm): exact IK at every sample, warm-started from the
    previous one, and q̇ = J⁺ṗ, q̈ = J⁺(p̈ - J̇q̇).

    Redundant arms (rank < nv, e.g. UR5 or Panda for position only):
    closed-loop IK, the ODE q̇ = J⁺(ṗ_d + K (p_d - p(q))) + (I - J⁺J) K_n
    (q_posture - q) integrated with RK4 from the IK solution nearest q_init,
    with q_posture = q_init; q̇_d is that field at each sample and q̈_d its
    time derivative along the solution (central difference of the field).

    Args:
        model: Robot model.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        times: Sample times in [s], increasing, fixed step, shape (N,).
        q_init: Configuration near which the first sample is sought; the
            rank of the Jacobian there is the rank expected all along.
        singular_tol: Smallest singular value of the linear Jacobian that
            counts as regular, in [m/rad].
        task_gain: K of the closed-loop IK, in [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term, in [1/s].

    Raises:
        UnreachableTarget: naming the time and the reason, when a sample is
            out of reach, at a kinematic singularity, or outside the joint
            limits.
    """
    times = np.asarray(times, dtype=float)
    q_init = np.array(q_init, dtype=float)
    sigma = np.linalg.svd(model.frame_jacobian(q_init, frame), compute_uv=False)
    rank = max(1, int(np.sum(sigma > singular_tol)))
    if rank >= model.nv:
        traj = _track_exact(model, frame, circle, times, q_init, rank, singular_tol)
    else:
        traj = _track_redundant(
            model,
            frame,
            circle,
            times,
            q_init,
            rank,
            singular_tol,
            task_gain,
            posture_gain,
        )
    violation = _limit_violation(model, traj.q)
    if violation is not None:
        k, name, value, lower, upper = violation
        raise UnreachableTarget(
            f"reference at t = {times[k]:.3f} s: joint {name} reaches {value:+.3f}, "
            f"outside its limits [{lower:+.3f}, {upper:+.3f}]"
        )
    return traj


def _check_regular(sigma, rank, singular_tol, t, point, frame) -> None:
    if sigma[rank - 1] < singular_tol:
        raise UnreachableTarget(
            f"reference at t = {t:.3f} s: point {_fmt(point)} m "
            f"is at a kinematic singularity of frame '{frame}' "
            f"(singular value {sigma[rank - 1]:.1e} < {singular_tol:g})"
        )


def _solve_sample(model, frame, point, q_init, t) -> np.ndarray:
    try:
        return solve_position_ik(model, frame, point, q_init)
    except UnreachableTarget as err:
        raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None


def _track_exact(model, frame, circle, times, q_init, rank, singular_tol):
    positions = circle.position(times)
    velocities = circle.velocity(times)
    accelerations = circle.acceleration(times)
    count = len(times)
    q_out = np.empty((count, model.nq))
    v_out = np.empty((count, model.nv))
    a_out = np.empty((count, model.nv))
    q = q_init
    for k, t in enumerate(times):
        q = _solve_sample(model, frame, positions[k], q, t)
        jac = model.frame_jacobian(q, frame)
        sigma = np.linalg.svd(jac, compute_uv=False)
        _check_regular(sigma, rank, singular_tol, t, positions[k], frame)
        jac_pinv = np.linalg.pinv(jac, rcond=singular_tol / sigma[0])
        v = jac_pinv @ velocities[k]
        a = jac_pinv @ (accelerations[k] - model.frame_jdot_v(q, v, frame))
        q_out[k], v_out[k], a_out[k] = q, v, a
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=positions
    )


def _track_redundant(
    model, frame, circle, times, q_init, rank, singular_tol, task_gain, posture_gain
):
    nv = model.nv
    eye = np.eye(nv)
    positions = circle.position(times)

    def field(t, q):
        jac = model.frame_jacobian(q, frame)
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        _check_regular(sigma, rank, singular_tol, t, circle.position(t), frame)
        jac_pinv = (vt[:rank].T / sigma[:rank]) @ u[:, :rank].T
        task = circle.velocity(t) + task_gain * (
            circle.position(t) - model.frame_position(q, frame)
        )
        posture = posture_gain * model.difference(q, q_init)
        return jac_pinv @ task + (eye - jac_pinv @ jac) @ posture

    count = len(times)
    q_out = np.empty((count, model.nq))
    v_out = np.empty((count, nv))
    a_out = np.empty((count, nv))
    q = _solve_sample(model, frame, positions[0], q_init, times[0])
    h = float(times[1] - times[0]) if count > 1 else 1e-3
    eps = 1e-5  # [s] time step of the central difference for q̈_d
    integrate = model.integrate
    for k, t in enumerate(times):
        v = field(t, q)
        a = (
            field(t + eps, integrate(q, eps * v))
            - field(t - eps, integrate(q, -eps * v))
        ) / (2 * eps)
        q_out[k], v_out[k], a_out[k] = q, v, a
        if k == count - 1:
            break
        k2 = field(t + h / 2, integrate(q, h / 2 * v))
        k3 = field(t + h / 2, integrate(q, h / 2 * k2))
        k4 = field(t + h, integrate(q, h * k3))
        q = integrate(q, h / 6 * (v + 2 * k2 + 2 * k3 + k4))
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=positions
    )
