"""Inverse kinematics: Cartesian reference to a desired joint trajectory.

Positions come from closed-loop IK (damped least squares on the frame's
linear Jacobian, steps applied with ``pin.integrate``), warm-started from the
previous sample so the solution stays on the branch of the initial
configuration. Velocities and accelerations come from differential
kinematics, q̇ = J⁺ ṗ and q̈ = J⁺ (p̈ - J̇ q̇).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .exceptions import UnreachableTarget
from .model import RobotModel
from .trajectory import Circle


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
    raise UnreachableTarget(
        f"target {_fmt(target)} m is out of reach of frame '{frame}' "
        f"(closest residual {residual:.2e} m after {max_iterations} "
        "iterations)"
    )


def track_circle(
    model: RobotModel,
    frame: str,
    circle: Circle,
    times: npt.ArrayLike,
    q_init: npt.ArrayLike,
    singular_tol: float = 1e-3,
) -> JointTrajectory:
    """Desired joint trajectory whose frame follows a circle.

    Args:
        model: Robot model.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        times: Sample times in [s], increasing, shape (N,).
        q_init: Configuration near which the first sample is sought; later
            samples are warm-started from the previous one.
        singular_tol: Smallest singular value of the linear Jacobian that
            counts as regular, in [m/rad].

    Raises:
        UnreachableTarget: naming the time and the point, when a sample is
            out of reach or at a kinematic singularity.
    """
    times = np.asarray(times, dtype=float)
    positions = circle.position(times)
    velocities = circle.velocity(times)
    accelerations = circle.acceleration(times)
    count = len(times)
    q_out = np.empty((count, model.nq))
    v_out = np.empty((count, model.nv))
    a_out = np.empty((count, model.nv))
    q = np.array(q_init, dtype=float)
    # Rank the arm has away from singularities: that of J at q_init.
    sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
    rank = max(1, int(np.sum(sigma > singular_tol)))
    for k, t in enumerate(times):
        try:
            q = solve_position_ik(model, frame, positions[k], q)
        except UnreachableTarget as err:
            raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None
        jac = model.frame_jacobian(q, frame)
        sigma = np.linalg.svd(jac, compute_uv=False)
        if sigma[rank - 1] < singular_tol:
            raise UnreachableTarget(
                f"reference at t = {t:.3f} s: point {_fmt(positions[k])} m "
                f"is at a kinematic singularity of frame '{frame}' "
                f"(singular value {sigma[rank - 1]:.1e} < {singular_tol:g})"
            )
        jac_pinv = np.linalg.pinv(jac, rcond=singular_tol / sigma[0])
        v = jac_pinv @ velocities[k]
        a = jac_pinv @ (accelerations[k] - model.frame_jdot_v(q, v, frame))
        q_out[k], v_out[k], a_out[k] = q, v, a
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=positions
    )
