"""Rotations in pure numpy: hat, exp and log on SO(3), roll-pitch-yaw.

Rotation vectors are in [rad] (axis times angle); roll-pitch-yaw follow the
URDF convention R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt


def hat(w: npt.ArrayLike) -> np.ndarray:
    """Skew matrix [w]× with [w]× v = w × v, shape (3, 3)."""
    x, y, z = np.asarray(w, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp3(w: npt.ArrayLike) -> np.ndarray:
    """Rotation exp([w]×) of a rotation vector w [rad] (Rodrigues), (3, 3)."""
    w = np.asarray(w, dtype=float)
    angle = float(np.linalg.norm(w))
    k = hat(w)
    if angle < 1e-8:
        return np.eye(3) + k + 0.5 * k @ k
    return (
        np.eye(3)
        + math.sin(angle) / angle * k
        + (1.0 - math.cos(angle)) / angle**2 * k @ k
    )


def log3(rotation: npt.ArrayLike) -> np.ndarray:
    """Rotation vector w [rad] with exp3(w) = R, |w| <= π, shape (3,).

    Accurate near the identity (series) and near a half turn (the axis from
    the symmetric part of R). Plain floats: the path IK calls it per step.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(
        rotation, dtype=float
    ).tolist()
    cos = min(1.0, max(-1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    vx, vy, vz = (r21 - r12) / 2.0, (r02 - r20) / 2.0, (r10 - r01) / 2.0
    sin = math.sqrt(vx * vx + vy * vy + vz * vz)
    angle = math.atan2(sin, cos)
    if angle < 1e-6:
        scale = 1.0 + angle * angle / 6.0
        return np.array([vx * scale, vy * scale, vz * scale])
    if angle < math.pi - 1e-3:
        scale = angle / sin
        return np.array([vx * scale, vy * scale, vz * scale])
    # Near π: R ≈ 2 a aᵀ - I, so the axis is the largest column of R + I.
    r = np.array([[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]])
    sym = 0.5 * (r + r.T) + np.eye(3) * (1.0 - cos)
    axis = sym[:, int(np.argmax(np.diag(sym)))]
    axis = axis / np.linalg.norm(axis)
    if axis @ np.array([vx, vy, vz]) < 0.0:
        axis = -axis
    return axis * angle


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation Rz(yaw) Ry(pitch) Rx(roll) of angles in [rad], shape (3, 3)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rotation_error(desired: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """World-frame rotation vector log(R_d Rᵀ) [rad] taking R to R_d, (3,)."""
    return log3(desired @ actual.T)
