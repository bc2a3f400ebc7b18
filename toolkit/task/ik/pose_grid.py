"""6-D inverse kinematics: a frame's position and orientation along a path.

The error of a pose is e = [p_d - p(q); log(R_d R(q)ᵀ)] (world axes, [m] and
[rad]); its Jacobian is the frame's 6 x nv Jacobian in LOCAL_WORLD_ALIGNED
axes (:meth:`~toolkit.robot.model.PoseModel.frame_jacobian6`). A 6-DoF arm
gets exact IK at every sample (damped least squares, warm-started from the
samples before) and q̇ = J⁻¹[ṗ; ω], q̈ = J⁻¹([p̈; α] - J̇q̇); a redundant arm
(nv > 6) the closed-loop IK field q̇ = P + J⁺([ṗ_d; ω_d] + K e - J P) with the
null-space posture term P = K_n (q_posture - q), integrated with RK4, q̈ its
time derivative along the solution (central difference of the field).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...exceptions import UnreachableTarget
from ...robot.model import PoseModel
from ..reference import JointTrajectory
from .settings import PathIKSettings
from .solve import fmt_point as _fmt
from .solve import pose_error, solve_pose_ik


@dataclass(frozen=True)
class PoseSamples:
    """A desired pose and its derivatives at N times (world axes).

    Attributes:
        p: Positions [m], (N, 3).
        v: Velocities [m/s], (N, 3).
        a: Accelerations [m/s^2], (N, 3).
        rotation: Orientations, (N, 3, 3).
        omega: Angular velocities [rad/s], (N, 3).
        alpha: Angular accelerations [rad/s^2], (N, 3).
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    rotation: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray


def track_pose(
    model: PoseModel,
    frame: str,
    reference: Callable[[np.ndarray], PoseSamples],
    times: np.ndarray,
    q_init: np.ndarray,
    gains: PathIKSettings,
) -> JointTrajectory:
    """Joint trajectory whose frame follows a pose reference (6-D IK).

    Args:
        model: Robot model with orientations, nv >= 6.
        frame: Tracked frame.
        reference: Callable times (M,) -> :class:`PoseSamples`.
        times: Sample times [s], increasing, fixed step, shape (N,).
        q_init: Configuration near which the first sample is sought, and the
            null-space posture of a redundant arm.
        gains: Singularity threshold and closed-loop gains.

    Raises:
        UnreachableTarget: a sample out of reach or at a singularity of the
            6-D Jacobian, naming the time.
    """
    if model.nv == 6:
        traj = _track_exact(model, frame, reference(times), times, q_init)
    else:
        traj = _track_redundant(model, frame, reference, times, q_init, gains)
    _check_singular(model, frame, traj, gains.singular_tol)
    return traj


def _solve_sample(model, frame, rotation, position, q, t) -> np.ndarray:
    try:
        return solve_pose_ik(model, frame, rotation, position, q)
    except UnreachableTarget as err:
        raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None


def _track_exact(model, frame, target: PoseSamples, times, q_init):
    count = len(times)
    q_out = np.empty((count, model.nq))
    q = q_init
    extrapolate = model.is_vector_space
    for k in range(count):
        if k >= 3 and extrapolate:
            q = 3.0 * (q_out[k - 1] - q_out[k - 2]) + q_out[k - 3]
        q = _solve_sample(model, frame, target.rotation[k], target.p[k], q, times[k])
        q_out[k] = q
    jacobians = np.array([model.frame_jacobian6(x, frame) for x in q_out])
    twist = np.concatenate([target.v, target.omega], axis=1)
    v_out = _batched_solve(jacobians, twist)
    jdot_v = np.array([model.frame_jdot_v6(x, v, frame) for x, v in zip(q_out, v_out)])
    accel = np.concatenate([target.a, target.alpha], axis=1) - jdot_v
    a_out = _batched_solve(jacobians, accel)
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=target.p
    )


def _batched_solve(matrices: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x_k = A_k⁻¹ b_k for (N, 6, 6) and (N, 6); the pseudo-inverse if singular."""
    try:
        return np.linalg.solve(matrices, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.einsum("kij,kj->ki", np.linalg.pinv(matrices), rhs)


def _track_redundant(model, frame, reference, times, q_init, gains):
    count = len(times)
    h = float(times[1] - times[0]) if count > 1 else 1e-3
    eps = 1e-5  # [s] time step of the central difference for q̈_d
    stages = [reference(x) for x in (times, times + h / 2, times + eps, times - eps)]
    task_gain, posture_gain = gains.task_gain, gains.posture_gain

    def field(s: PoseSamples, k: int, q: np.ndarray) -> np.ndarray:
        jac = model.frame_jacobian6(q, frame)
        error = pose_error(model, frame, q, s.rotation[k], s.p[k])
        task = np.concatenate([s.v[k], s.omega[k]]) + task_gain * error
        posture = posture_gain * model.difference(q, q_init)
        return posture + jac.T @ np.linalg.solve(jac @ jac.T, task - jac @ posture)

    now, mid, ahead, behind = stages
    q_out = np.empty((count, model.nq))
    v_out = np.empty((count, model.nv))
    a_out = np.empty((count, model.nv))
    q = _solve_sample(model, frame, now.rotation[0], now.p[0], q_init, times[0])
    integrate = model.integrate
    for k in range(count):
        v = field(now, k, q)
        a = (
            field(ahead, k, integrate(q, eps * v))
            - field(behind, k, integrate(q, -eps * v))
        ) / (2 * eps)
        q_out[k], v_out[k], a_out[k] = q, v, a
        if k == count - 1:
            break
        k2 = field(mid, k, integrate(q, h / 2 * v))
        k3 = field(mid, k, integrate(q, h / 2 * k2))
        k4 = field(now, k + 1, integrate(q, h * k3))
        q = integrate(q, h / 6 * (v + 2 * k2 + 2 * k3 + k4))
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=now.p
    )


def _check_singular(model, frame, traj: JointTrajectory, singular_tol: float) -> None:
    sigma = np.array(
        [
            np.linalg.svd(model.frame_jacobian6(q, frame), compute_uv=False)
            for q in traj.q
        ]
    )
    bad = np.flatnonzero(sigma[:, 5] < singular_tol)
    if bad.size:
        k = int(bad[0])
        point = traj.position[k] if traj.position is not None else traj.q[k]
        raise UnreachableTarget(
            f"reference at t = {traj.t[k]:.3f} s: pose at {_fmt(point)} m is at a "
            f"kinematic singularity of frame '{frame}' (6-D Jacobian singular "
            f"value {sigma[k, 5]:.1e} < {singular_tol:g})"
        )
