"""Tracking metrics over the control instants t_k = k Ts, transient included."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter
from ..robot.model import RobotModel
from ..sim.simulation import SimulationResult

#: End-effector error norm [m] under which the run counts as settled.
SETTLING_TOLERANCE = 1e-3


@dataclass(frozen=True)
class TrackingMetrics:
    """Summary of one run; dictionaries are keyed by axis or joint label.

    Attributes:
        rmse: Root mean square error per Cartesian axis [m] and joint [rad].
        max_error: Largest |error| per Cartesian axis [m] and joint [rad].
        settling_time_s: First t after which the end-effector error norm
            stays below :data:`SETTLING_TOLERANCE`, or None if it never does.
        peak_torque: Largest |tau| per joint [N m].
        chattering_index: Total variation of tau per second per joint,
            sum_k |tau_{k+1} - tau_k| / T, in [N m/s].
        bound_violations: Samples (instant, joint) with |e| >= δψ(t).
    """

    rmse: dict[str, float]
    max_error: dict[str, float]
    settling_time_s: float | None
    peak_torque: dict[str, float]
    chattering_index: dict[str, float]
    bound_violations: int


def rmse(error: np.ndarray) -> np.ndarray:
    """Root mean square over the first axis, shape (..., m) -> (m,)."""
    return np.sqrt(np.mean(np.square(error), axis=0))


def settling_time(
    t: np.ndarray, error_norm: np.ndarray, tolerance: float = SETTLING_TOLERANCE
) -> float | None:
    """First t_k such that error_norm[j] < tolerance for every j >= k."""
    outside = np.flatnonzero(error_norm >= tolerance)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last == len(t) - 1 else float(t[last + 1])


def chattering_index(tau: np.ndarray, duration: float) -> np.ndarray:
    """Total variation of each column of tau divided by duration [s]."""
    return np.sum(np.abs(np.diff(tau, axis=0)), axis=0) / duration


def tracking_metrics(
    t: np.ndarray,
    cartesian_error: np.ndarray,
    cartesian_labels: list[str],
    joint_error: np.ndarray,
    tau: np.ndarray,
    bound: np.ndarray | None = None,
) -> TrackingMetrics:
    """Compute every metric of a run.

    Args:
        t: Control instants [s], shape (K,), from 0 to T.
        cartesian_error: Actual minus desired end-effector position on the
            reported axes [m], shape (K, m).
        cartesian_labels: Axis names, length m (e.g. x, y).
        joint_error: q - q_d [rad], shape (K, nv); joints labelled q1...qn.
        tau: Torques [N m], shape (K, nv).
        bound: Error bound δψ(t_k) [rad], shape (K, nv), or None.
    """
    joint_labels = [f"q{i + 1}" for i in range(joint_error.shape[1])]
    labels = list(cartesian_labels) + joint_labels
    errors = np.hstack([cartesian_error, joint_error])
    duration = float(t[-1] - t[0])
    violations = 0 if bound is None else int(np.sum(np.abs(joint_error) >= bound))
    return TrackingMetrics(
        rmse=dict(zip(labels, rmse(errors).tolist())),
        max_error=dict(zip(labels, np.abs(errors).max(axis=0).tolist())),
        settling_time_s=settling_time(t, np.linalg.norm(cartesian_error, axis=1)),
        peak_torque=dict(zip(joint_labels, np.abs(tau).max(axis=0).tolist())),
        chattering_index=dict(
            zip(joint_labels, chattering_index(tau, duration).tolist())
        ),
        bound_violations=violations,
    )


def joint_error(model: RobotModel, q: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """Q - q_d per sample, shape (K, nv) (``difference`` off R^n)."""
    if model.is_vector_space:
        return q - q_d
    return np.array([model.difference(b, a) for a, b in zip(q, q_d)]).reshape(
        len(q), model.nv
    )


def cartesian_error(
    result: SimulationResult, axes: Mapping[str, Sequence[float]]
) -> np.ndarray:
    """Frame position error on the reported axes [m], shape (K, len(axes))."""
    if result.ee_position is None or result.ee_desired is None:
        raise InvalidParameter(
            "the run logged no frame position (its reference names no frame)"
        )
    projection = np.array(list(axes.values()), dtype=float)
    return (result.ee_position - result.ee_desired) @ projection.T


def evaluate(
    result: SimulationResult,
    model: RobotModel,
    axes: Mapping[str, Sequence[float]],
) -> TrackingMetrics:
    """Metrics of a completed run, Cartesian errors on the reported ``axes``."""
    return tracking_metrics(
        result.t,
        cartesian_error(result, axes),
        list(axes),
        joint_error(model, result.q, result.q_d),
        result.tau,
        result.bound,
    )


# Orientation (when the scenario tracks it) ------------------------------------
def rotation_angles(desired: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """Angle [rad] of the rotation R_dᵀ R taking each desired to each actual.

    Args:
        desired: Rotation matrices, shape (K, 3, 3).
        actual: Rotation matrices, shape (K, 3, 3).

    Returns:
        Angles in [0, π], shape (K,) (atan2 form: accurate near 0 too).
    """
    relative = np.einsum("kji,kjl->kil", desired, actual)
    skew = relative - np.swapaxes(relative, 1, 2)
    sine = 0.5 * np.linalg.norm(
        np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1), axis=1
    )
    cosine = 0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0)
    return np.arctan2(sine, cosine)


def orientation_error(
    model: RobotModel, frame: str, q: np.ndarray, q_d: np.ndarray
) -> np.ndarray:
    """Orientation error [rad] of a frame at q against q_d, per sample, (K,).

    Needs a model with ``frame_placement`` (a
    :class:`~toolkit.robot.model.PoseModel`).

    Raises:
        InvalidParameter: a model without frame orientations.
    """
    placement = getattr(model, "frame_placement", None)
    if placement is None:
        raise InvalidParameter(
            "orientation error needs a model with frame orientations (a PinocchioModel)"
        )
    actual = np.array([placement(x, frame)[0] for x in q])
    desired = np.array([placement(x, frame)[0] for x in q_d])
    return rotation_angles(desired, actual)
