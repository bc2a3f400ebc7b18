"""The circle's joint reference computed one sample at a time, for live loops.

:class:`OnlineCircleIK` gives at each call what
:func:`~toolkit.task.track_circle` gives for a whole grid, with the same
formulas: for a non-redundant arm, IK warm-started from the previous sample
(:func:`~toolkit.task.solve_position_ik`), q̇ = J⁺ṗ and q̈ = J⁺(p̈ - J̇q̇);
for a redundant arm, one RK4 step of the closed-loop IK field from the
previous call's time. A loop that cannot precompute (unknown duration, a
target that changes) asks it for the reference at its own instants.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter, UnreachableTarget
from ..robot.model import RobotModel
from .ik.solve import solve_position_ik
from .paths.circle import Circle


def _fmt(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in point) + ")"


class OnlineCircleIK:
    """Desired (q, q̇, q̈) of a frame following a circle, one instant per call.

    Args:
        model: Robot model.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        q_init: Configuration near which the first sample is sought, shape
            (nq,); the rank of the Jacobian there decides the mode, as in
            :func:`~toolkit.task.track_circle` (and it is the posture of the
            redundant mode's null-space term).
        singular_tol: Smallest singular value counted as regular [m/rad].
        task_gain: K of the closed-loop IK [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term [1/s].

    Raises:
        FrameNotFound: unknown frame.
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
        """Find the mode from the Jacobian's rank at ``q_init``."""
        self.model = model
        self.frame = frame
        self.circle = circle
        self.q_init = np.array(q_init, dtype=float)
        self.singular_tol = float(singular_tol)
        self.task_gain = float(task_gain)
        self.posture_gain = float(posture_gain)
        jac = model.frame_jacobian(self.q_init, frame)
        sigma = np.linalg.svd(jac, compute_uv=False)
        self.rank = max(1, int(np.sum(sigma > singular_tol)))
        self._q: np.ndarray | None = None
        self._t = 0.0

    @property
    def redundant(self) -> bool:
        """True when the arm has more joints than the task's rank (CLIK mode)."""
        return self.rank < self.model.nv

    def position(self, t: float) -> np.ndarray:
        """Desired world position of the frame at t [s], in [m], shape (3,)."""
        return self.circle.position(float(t))

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) at time t, from the previous call's solution.

        Args:
            t: Time since the start of the reference [s]. Any order for a
                non-redundant arm (each sample starts the IK from the last
                one); non-decreasing for a redundant arm (the CLIK state is
                integrated from the previous call's time).

        Returns:
            q_d of shape (nq,), v_d [rad/s] and a_d [rad/s^2] of shape (nv,).

        Raises:
            UnreachableTarget: the point is out of reach, at a singularity,
                or the solution leaves the joint limits.
            InvalidParameter: t before the previous call's in redundant mode.
        """
        t = float(t)
        if self.redundant:
            q, v, a = self._redundant(t)
        else:
            q, v, a = self._exact(t)
        self._check_limits(q, t)
        self._q, self._t = q, t
        return q.copy(), v, a

    def _solve(self, point: np.ndarray, q_start: np.ndarray, t: float) -> np.ndarray:
        try:
            return solve_position_ik(self.model, self.frame, point, q_start)
        except UnreachableTarget as err:
            raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None

    def _check_regular(self, sigma: np.ndarray, t: float) -> None:
        if sigma[self.rank - 1] < self.singular_tol:
            raise UnreachableTarget(
                f"reference at t = {t:.3f} s: point {_fmt(self.position(t))} m "
                f"is at a kinematic singularity of frame '{self.frame}' "
                f"(singular value {sigma[self.rank - 1]:.1e} < "
                f"{self.singular_tol:g})"
            )

    def _check_limits(self, q: np.ndarray, t: float) -> None:
        model = self.model
        mask = model.bounded_coordinates
        outside = ((q < model.lower_limits) | (q > model.upper_limits)) & mask
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise UnreachableTarget(
                f"reference at t = {t:.3f} s: joint {model.coordinate_joints[i]} "
                f"reaches {q[i]:+.3f}, outside its limits "
                f"[{model.lower_limits[i]:+.3f}, {model.upper_limits[i]:+.3f}]"
            )

    def _exact(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        model, frame, circle = self.model, self.frame, self.circle
        point = circle.position(t)
        q_start = self.q_init if self._q is None else self._q
        q = self._solve(point, q_start, t)
        jac = model.frame_jacobian(q, frame)
        sigma = np.linalg.svd(jac, compute_uv=False)
        self._check_regular(sigma, t)
        jac_pinv = np.linalg.pinv(jac, rcond=self.singular_tol / sigma[0])
        v = jac_pinv @ circle.velocity(t)
        a = jac_pinv @ (circle.acceleration(t) - model.frame_jdot_v(q, v, frame))
        return q, v, a

    def _field(self, t: float, q: np.ndarray) -> np.ndarray:
        """The CLIK velocity field q̇ = J⁺(ṗ_d + K e) + (I - J⁺J) K_n (q* - q)."""
        model, frame, circle, rank = self.model, self.frame, self.circle, self.rank
        jac = model.frame_jacobian(q, frame)
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        self._check_regular(sigma, t)
        jac_pinv = (vt[:rank].T / sigma[:rank]) @ u[:, :rank].T
        task = circle.velocity(t) + self.task_gain * (
            circle.position(t) - model.frame_position(q, frame)
        )
        posture = self.posture_gain * model.difference(q, self.q_init)
        return jac_pinv @ task + (np.eye(model.nv) - jac_pinv @ jac) @ posture

    def _redundant(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        integrate, field = self.model.integrate, self._field
        if self._q is None:
            q = self._solve(self.circle.position(t), self.q_init, t)
        elif t < self._t:
            raise InvalidParameter(
                f"a redundant arm's reference goes forward in time: t = {t!r} s "
                f"is before the previous t = {self._t!r} s"
            )
        else:
            q, h, t0 = self._q, t - self._t, self._t
            if h > 0:
                k1 = field(t0, q)
                k2 = field(t0 + h / 2, integrate(q, h / 2 * k1))
                k3 = field(t0 + h / 2, integrate(q, h / 2 * k2))
                k4 = field(t0 + h, integrate(q, h * k3))
                q = integrate(q, h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        eps = 1e-5  # [s] time step of the central difference for q̈_d
        v = field(t, q)
        a = (
            field(t + eps, integrate(q, eps * v))
            - field(t - eps, integrate(q, -eps * v))
        ) / (2 * eps)
        return q, v, a
