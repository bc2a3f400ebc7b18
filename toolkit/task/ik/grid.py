"""The joint reference on a time grid: a Cartesian path to q_d, q̇_d, q̈_d.

Position only (``orientation="free"``): a non-redundant arm gets exact IK at
every sample (damped least squares, :func:`~.solve.solve_position_ik`,
warm-started from the samples before so the solution stays on the branch of
the initial configuration) and q̇ = J⁺ ṗ, q̈ = J⁺ (p̈ - J̇ q̇); a redundant
arm follows the closed-loop IK field of :class:`~.field.PositionField`. With
an orientation (held, fixed, or the path's own) the same on the 6-D pose:
exact IK for a 6-DoF arm (q̇ = J⁻¹[ṗ; ω], q̈ = J⁻¹([p̈; α] - J̇q̇)), the
:class:`~.field.PoseField` for a redundant one. The error of a pose is
e = [p_d - p(q); log(R_d R(q)ᵀ)] (world axes, [m] and [rad]); its Jacobian
the frame's 6 x nv Jacobian in LOCAL_WORLD_ALIGNED axes. :func:`track_path`
does this for any :class:`~toolkit.task.paths.base.CartesianPath` (the circle
is one); :func:`check_reach` refuses a path that leaves the arm's workspace
before any IK. With ``native=True`` the four ways (exact position IK,
position field, exact pose IK, pose field) run compiled
(:mod:`.compiled`, ``toolkit/native/reference.cpp``) on a PinocchioModel
when the extension imports; this module's code is their specification,
keeps every check, and raises every error with its message.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter, UnreachableTarget
from ...robot.model import PoseModel, RobotModel
from ..paths.base import CartesianPath
from ..paths.circle import Circle
from ..paths.waypoints import Waypoints
from ..reference import JointTrajectory
from ..so3 import rpy_matrix
from . import compiled
from .field import PoseField, PoseSamples, PositionField, follow, stage_times
from .settings import PathIKSettings
from .solve import fmt_point as _fmt
from .solve import solve_pose_ik, solve_position_ik, solve_samples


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

    :func:`track_path` with the circle, position only (the paper's
    reference; its numbers do not depend on the generalisation).

    Args:
        model: Robot model.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        times: Sample times in [s], increasing, fixed step, shape (N,).
        q_init: Configuration near which the first sample is sought.
        singular_tol: Smallest singular value of the linear Jacobian that
            counts as regular, in [m/rad].
        task_gain: K of the closed-loop IK, in [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term, in [1/s].

    Raises:
        UnreachableTarget: see :func:`track_path`.
    """
    settings = PathIKSettings(singular_tol, task_gain, posture_gain)
    return track_path(model, frame, circle, times, q_init, settings)


#: What ``orientation`` of :func:`track_path` accepts besides roll-pitch-yaw.
ORIENTATION_MODES = ("free", "hold", "path")


def track_path(
    model: RobotModel,
    frame: str,
    path: CartesianPath,
    times: npt.ArrayLike,
    q_init: npt.ArrayLike,
    settings: PathIKSettings | None = None,
    orientation: str | npt.ArrayLike = "free",
    native: bool = False,
) -> JointTrajectory:
    """Desired joint trajectory whose frame follows a Cartesian path.

    ``orientation="free"`` (position only): on non-redundant arms (rank of
    the linear Jacobian equal to nv, e.g. the planar 2-DoF arm) exact IK at
    every sample, warm-started from the previous one, and q̇ = J⁺ṗ,
    q̈ = J⁺(p̈ - J̇q̇). On redundant arms (rank < nv, e.g. UR5 or Panda for
    position only) closed-loop IK, the ODE q̇ = J⁺(ṗ_d + K (p_d - p(q))) +
    (I - J⁺J) K_n (q_posture - q) integrated with RK4 from the IK solution
    nearest q_init, with q_posture = q_init; q̇_d is that field at each sample
    and q̈_d its time derivative along the solution (central difference of
    the field).

    Otherwise the frame's orientation is tracked too (6-D IK, arms with at
    least 6 joints and a :class:`~toolkit.robot.model.PoseModel`):
    ``"hold"`` keeps the frame's orientation at ``q_init``, ``"path"``
    follows the path's own orientation, and roll-pitch-yaw angles (3,) in
    [rad] hold that fixed orientation (see the module docstring).

    Waypoints are first checked against the reach of a
    :class:`~toolkit.robot.model.PoseModel` (:func:`check_reach`); a sample
    out of reach is refused by the IK itself, naming its time.

    Args:
        model: Robot model.
        frame: Name of the tracked frame.
        path: Cartesian reference.
        times: Sample times in [s], increasing, fixed step, shape (N,).
        q_init: Configuration near which the first sample is sought; the
            rank of the Jacobian there is the rank expected all along.
        settings: Singularity threshold and closed-loop gains (defaults:
            :class:`~toolkit.task.ik.settings.PathIKSettings`).
        orientation: ``"free"``, ``"hold"``, ``"path"`` or roll-pitch-yaw.
        native: Compute it with the compiled reference
            (:mod:`~toolkit.task.ik.compiled`) when the extension imports
            and the model is a PinocchioModel; the same checks and errors.

    Raises:
        InvalidParameter: an orientation the arm or the path cannot give
            (fewer than 6 joints, no orientation on the path, a bad value).
        UnreachableTarget: naming the time (or the waypoint) and the reason,
            when a sample is out of reach, at a kinematic singularity, or
            outside the joint limits.
    """
    settings = PathIKSettings() if settings is None else settings
    times = np.asarray(times, dtype=float)
    q_init = np.array(q_init, dtype=float)
    if isinstance(model, PoseModel):
        check_reach(model, frame, path)  # waypoints; samples fail in the IK
    if isinstance(orientation, str) and orientation == "free":
        traj = _track_position(model, frame, path, times, q_init, settings, native)
    else:
        pose_model = _pose_model(model, orientation)
        reference = _pose_reference(pose_model, frame, path, q_init, orientation)
        traj = track_pose(pose_model, frame, reference, times, q_init, settings, native)
    violation = _limit_violation(model, traj.q)
    if violation is not None:
        k, name, value, lower, upper = violation
        raise UnreachableTarget(
            f"reference at t = {times[k]:.3f} s: joint {name} reaches {value:+.3f}, "
            f"outside its limits [{lower:+.3f}, {upper:+.3f}]"
        )
    return traj


def _track_position(
    model, frame, path, times, q_init, settings, native=False
) -> JointTrajectory:
    singular_tol = settings.singular_tol
    sigma = np.linalg.svd(model.frame_jacobian(q_init, frame), compute_uv=False)
    rank = max(1, int(np.sum(sigma > singular_tol)))
    if rank == 2:
        _check_plane(model, frame, path, times, q_init)
    ext = compiled.extension_for(model) if native else None
    if rank >= model.nv:
        return _track_exact(model, frame, path, times, q_init, rank, singular_tol, ext)
    return _track_redundant(model, frame, path, times, q_init, rank, settings, ext)


def _check_plane(model, frame, path, times, q_init) -> None:
    """Refuse points off the plane a planar arm's frame moves in, before any IK.

    The plane goes through the frame at ``q_init``, normal to the linear
    Jacobian's range there; waypoints are checked first, then the samples.

    Raises:
        UnreachableTarget: naming the first point off the plane, and by how much.
    """
    normal = np.linalg.svd(model.frame_jacobian(q_init, frame))[0][:, 2]
    origin = model.frame_position(q_init, frame)
    candidates: list[tuple[np.ndarray, Callable[[int], str]]] = []
    if isinstance(path, Waypoints):
        candidates.append((np.asarray(path.points), lambda k: f"waypoint {k + 1}"))
    positions = np.atleast_2d(path.position(times))
    candidates.append((positions, lambda k: f"path point at t = {times[k]:.3f} s"))
    for points, label in candidates:  # the label of the first point off only
        offset = (points - origin) @ normal
        off = np.flatnonzero(np.abs(offset) > _SAMPLE_TOL)
        if off.size:
            k = int(off[0])
            raise UnreachableTarget(
                f"{label(k)} at {_fmt(points[k])} m is {abs(offset[k]):.3g} m off "
                f"the plane frame '{frame}' moves in (normal {_fmt(normal)} through "
                f"{_fmt(origin)} m): this arm reaches only that plane; put the "
                "point in it"
            )


def _pose_model(model: RobotModel, orientation: object) -> PoseModel:
    """The model as a PoseModel with nv >= 6, or a one-line refusal."""
    label = orientation if isinstance(orientation, str) else "fixed"
    if not isinstance(model, PoseModel):
        raise InvalidParameter(
            f"orientation '{label}' needs a model with frame orientations (a "
            "PinocchioModel); use orientation 'free'",
            fix=("orientation", "free"),
        )
    if model.nv < 6:
        raise InvalidParameter(
            f"orientation '{label}' needs an arm with at least 6 joints, this one "
            f"has {model.nv}; use orientation 'free'",
            fix=("orientation", "free"),
        )
    return model


def _pose_reference(
    model: PoseModel, frame: str, path: CartesianPath, q_init, orientation
) -> Callable[[np.ndarray], PoseSamples]:
    """Times (M,) -> the path's positions with the orientation asked for."""
    if isinstance(orientation, str):
        if orientation not in ORIENTATION_MODES:
            raise InvalidParameter(
                f"orientation must be one of {', '.join(ORIENTATION_MODES)} or "
                f"roll,pitch,yaw in rad, got {orientation!r}"
            )
        if orientation == "path":
            if path.orientation(0.0) is None:
                raise InvalidParameter(
                    f"orientation 'path': the {path.kind} path has no orientation "
                    "(give roll,pitch,yaw per waypoint, or use 'hold')",
                    fix=("orientation", "hold"),
                )
            return lambda t: PoseSamples(
                path.position(t),
                path.velocity(t),
                path.acceleration(t),
                path.orientation(t),  # type: ignore[arg-type]
                path.angular_velocity(t),  # type: ignore[arg-type]
                path.angular_acceleration(t),  # type: ignore[arg-type]
            )
        fixed = model.frame_placement(q_init, frame)[0]
    else:
        rpy = np.asarray(orientation, dtype=float).reshape(-1)
        if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
            raise InvalidParameter(
                "orientation as roll, pitch, yaw needs 3 finite angles in rad, "
                f"got {np.asarray(orientation).tolist()}"
            )
        fixed = rpy_matrix(*rpy)

    def held(t: np.ndarray) -> PoseSamples:
        zeros = np.zeros((len(t), 3))
        rotation = np.broadcast_to(fixed, (len(t), 3, 3))
        return PoseSamples(
            path.position(t),
            path.velocity(t),
            path.acceleration(t),
            rotation,
            zeros,
            zeros,
        )

    return held


def check_reach(
    model: PoseModel,
    frame: str,
    path: CartesianPath,
    times: npt.ArrayLike | None = None,
) -> None:
    """Refuse a path that leaves the ball the frame can reach, before any IK.

    The ball is :meth:`~toolkit.robot.model.PoseModel.frame_reach` (centred
    on the chain's first joint, an upper bound of the reach). Waypoints are
    checked first (naming the first one out of reach), then, if ``times``
    is given, the path's samples at those times.

    Raises:
        UnreachableTarget: naming the first point outside, and by how much.
    """
    center, radius = model.frame_reach(frame)
    if isinstance(path, Waypoints):
        labels = [f"waypoint {k + 1}" for k in range(len(path.points))]
        _check_ball(path.points, labels, center, radius, frame)
    if times is None:
        return
    positions = np.atleast_2d(path.position(np.asarray(times, dtype=float)))
    labels = [f"path point at t = {t:.3f} s" for t in np.atleast_1d(times)]
    _check_ball(positions, labels, center, radius, frame)


def _check_ball(points, labels, center, radius, frame) -> None:
    distance = np.linalg.norm(np.asarray(points) - center, axis=1)
    outside = np.flatnonzero(distance > radius)
    if outside.size:
        k = int(outside[0])
        raise UnreachableTarget(
            f"{labels[k]} at {_fmt(points[k])} m is {distance[k] - radius:.3f} m "
            f"outside the workspace of frame '{frame}': {distance[k]:.3f} m from "
            f"the arm's first joint at {_fmt(center)} m, which reaches at most "
            f"{radius:.3f} m (kinematic chain); move it closer"
        )


#: Position residual [m] of each reference sample (below the 1e-12 m the
#: reference promises; one Newton step from the extrapolated start).
_SAMPLE_TOL = 1e-13


def _check_regular(sigma, rank, singular_tol, t, point, frame) -> None:
    if sigma[rank - 1] < singular_tol:
        raise UnreachableTarget(
            f"reference at t = {t:.3f} s: point {_fmt(point)} m "
            f"is at a kinematic singularity of frame '{frame}' "
            f"(singular value {sigma[rank - 1]:.1e} < {singular_tol:g})"
        )


def _solve_sample(model, frame, point, q_init, t) -> np.ndarray:
    try:
        return solve_position_ik(model, frame, point, q_init, tol=_SAMPLE_TOL)
    except UnreachableTarget as err:
        raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None


def _check_sigma(sigma, rank, singular_tol, times, positions, frame) -> None:
    """Refuse the first sample whose singular value ``rank - 1`` is too small."""
    bad = np.flatnonzero(sigma[:, rank - 1] < singular_tol)
    if bad.size:
        k = int(bad[0])
        _check_regular(sigma[k], rank, singular_tol, times[k], positions[k], frame)


def _pinv(u, sigma, vt, rcond) -> np.ndarray:
    """``np.linalg.pinv(a, rcond)`` of a batch from its SVD ``u, sigma, vt``.

    numpy's own steps on ``svd(a, full_matrices=False)``, so the result is
    pinv's bit for bit, without a second SVD of the batch.
    """
    cutoff = rcond[..., np.newaxis] * np.amax(sigma, axis=-1, keepdims=True)
    large = sigma > cutoff
    inverse = np.divide(1, sigma, where=large, out=sigma.copy())
    inverse[~large] = 0
    return np.matmul(
        np.swapaxes(vt, -1, -2),
        np.multiply(inverse[..., np.newaxis], np.swapaxes(u, -1, -2)),
    )


def _track_exact(model, frame, path, times, q_init, rank, singular_tol, ext=None):
    """Exact IK sample by sample, then q̇ and q̈ for all samples at once.

    Each sample starts from the quadratic extrapolation of the three before
    it (error O(Ts³ q⃛), so one Newton step reaches the tolerance), and the
    differential kinematics of all samples run as batched linear algebra;
    compiled when ``ext`` is the extension (a failed sample runs this code,
    which raises its error).
    """
    positions = path.position(times)
    velocities = path.velocity(times)
    accelerations = path.acceleration(times)
    count = len(times)
    solved = None
    if ext is not None:
        solved = compiled.position_exact(model, frame, positions, q_init, _SAMPLE_TOL)
    if solved is None:
        q_out = solve_samples(
            model,
            lambda k, q: _solve_sample(model, frame, positions[k], q, times[k]),
            count,
            q_init,
        )
        jacobians = np.array([model.frame_jacobian(q, frame) for q in q_out])
    else:
        q_out, jacobians = solved
    u, sigma, vt = np.linalg.svd(jacobians, full_matrices=False)  # σ (N, min(3, nv))
    _check_sigma(sigma, rank, singular_tol, times, positions, frame)
    pinv = _pinv(u, sigma, vt, singular_tol / sigma[:, 0])
    v_out = np.einsum("kij,kj->ki", pinv, velocities)
    if solved is None:
        jdot_v = np.array(
            [model.frame_jdot_v(q, v, frame) for q, v in zip(q_out, v_out)]
        ).reshape(count, 3)
    else:
        jdot_v = compiled.jdot_v(model, frame, q_out, v_out)[:, :3]
    a_out = np.einsum("kij,kj->ki", pinv, accelerations - jdot_v)
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=positions
    )


def _track_redundant(model, frame, path, times, q_init, rank, gains, ext=None):
    """Closed-loop IK with a null-space posture term, integrated with RK4.

    The field is q̇ = p + J⁺(ṗ_d + K (p_d - p(q)) - J p) with the posture term
    p = K_n (q_posture - q), i.e. J⁺(...) + (I - J⁺J) p; J⁺ comes from the
    rank-r rows of J in the task-space basis found at the start (the whole
    of R³ for a 3-D arm, the motion plane for a planar one), through one
    small r x r solve. Kinematic singularities are checked at the samples.
    Compiled when ``ext`` is the extension.
    """
    singular_tol = gains.singular_tol
    count = len(times)
    h = float(times[1] - times[0]) if count > 1 else 1e-3
    u_jac = np.linalg.svd(model.frame_jacobian(q_init, frame))[0]
    basis = None if rank == 3 else u_jac[:, :rank].T.copy()  # (r, 3)
    stages = stage_times(times, h)
    stage_p, stage_v = path.position(stages), path.velocity(stages)
    positions = stage_p[0]
    field = PositionField(model, frame, q_init, gains, basis)
    q = _solve_sample(model, frame, positions[0], q_init, times[0])
    if ext is not None:
        q_out, v_out, a_out, sigma = compiled.position_field(
            model, frame, (stage_p, stage_v), q, q_init, gains, basis, h
        )
    else:
        q_out, v_out, a_out = follow(
            model, lambda i, k, x: field(stage_p[i, k], stage_v[i, k], x), q, count, h
        )
        frame_jacobian = model.frame_jacobian
        jacobians = np.array([frame_jacobian(x, frame) for x in q_out])
        sigma = np.linalg.svd(jacobians, compute_uv=False)
    _check_sigma(sigma, rank, singular_tol, times, positions, frame)
    if basis is not None and sigma.shape[1] > rank:
        if np.max(sigma[:, rank]) > singular_tol:
            k = int(np.argmax(sigma[:, rank]))
            raise UnreachableTarget(
                f"reference at t = {times[k]:.3f} s: the frame's motion leaves the "
                f"{rank}-dimensional task space it had at the start"
            )
    return JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=positions
    )


# The pose (6-D IK) ------------------------------------------------------------
def track_pose(
    model: PoseModel,
    frame: str,
    reference: Callable[[np.ndarray], PoseSamples],
    times: np.ndarray,
    q_init: np.ndarray,
    gains: PathIKSettings,
    native: bool = False,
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
        native: Compiled (:mod:`~toolkit.task.ik.compiled`) when it can.

    Raises:
        UnreachableTarget: a sample out of reach or at a singularity of the
            6-D Jacobian, naming the time.
    """
    ext = compiled.extension_for(model) if native else None
    if model.nv == 6:
        target = reference(times)
        traj, sigma = _track_pose_exact(model, frame, target, times, q_init, ext)
    else:
        traj, sigma = _track_pose_redundant(
            model, frame, reference, times, q_init, gains, ext
        )
    _check_singular(model, frame, traj, gains.singular_tol, sigma)
    return traj


def _solve_pose_sample(model, frame, rotation, position, q, t) -> np.ndarray:
    try:
        return solve_pose_ik(model, frame, rotation, position, q)
    except UnreachableTarget as err:
        raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None


def _track_pose_exact(model, frame, target: PoseSamples, times, q_init, ext=None):
    """The exact 6-D IK (nv = 6), its sequential part compiled when ``ext`` is given.

    Returns the trajectory and None (the singular values are the check's).
    """
    solved = None
    if ext is not None:
        solved = compiled.pose_exact(model, frame, (target.p, target.rotation), q_init)
    if solved is None:
        q_out = solve_samples(
            model,
            lambda k, q: _solve_pose_sample(
                model, frame, target.rotation[k], target.p[k], q, times[k]
            ),
            len(times),
            q_init,
        )
        jacobians = np.array([model.frame_jacobian6(x, frame) for x in q_out])
    else:
        q_out, jacobians = solved
    twist = np.concatenate([target.v, target.omega], axis=1)
    v_out = _batched_solve(jacobians, twist)
    if solved is None:
        jdot_v = np.array(
            [model.frame_jdot_v6(x, v, frame) for x, v in zip(q_out, v_out)]
        )
    else:
        jdot_v = compiled.jdot_v(model, frame, q_out, v_out)
    accel = np.concatenate([target.a, target.alpha], axis=1) - jdot_v
    a_out = _batched_solve(jacobians, accel)
    traj = JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=target.p
    )
    return traj, None


def _batched_solve(matrices: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x_k = A_k⁻¹ b_k for (N, 6, 6) and (N, 6); the pseudo-inverse if singular."""
    try:
        return np.linalg.solve(matrices, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.einsum("kij,kj->ki", np.linalg.pinv(matrices), rhs)


def _track_pose_redundant(model, frame, reference, times, q_init, gains, ext=None):
    """The pose field from the first sample's IK, and σ (N, 6) if compiled."""
    count = len(times)
    h = float(times[1] - times[0]) if count > 1 else 1e-3
    stages = [reference(x) for x in stage_times(times, h)]
    field = PoseField(model, frame, q_init, gains)
    now = stages[0]
    q = _solve_pose_sample(model, frame, now.rotation[0], now.p[0], q_init, times[0])
    sigma = None
    if ext is not None:
        arrays = [
            np.stack([getattr(stage, name) for stage in stages])
            for name in ("p", "v", "rotation", "omega")
        ]
        q_out, v_out, a_out, sigma = compiled.pose_field(
            model, frame, tuple(arrays), q, q_init, gains, h
        )
    else:
        q_out, v_out, a_out = follow(
            model, lambda i, k, x: field(stages[i], k, x), q, count, h
        )
    traj = JointTrajectory(
        t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=now.p
    )
    return traj, sigma


def _check_singular(
    model, frame, traj: JointTrajectory, singular_tol: float, sigma=None
) -> None:
    """Refuse the first sample where the 6-D Jacobian is singular (σ_6 < tol).

    ``sigma`` (N, 6): the singular values if known (the compiled reference's).
    """
    if sigma is None:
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
