"""Rotations: hat, exp and log on SO(3) (Pinocchio's), roll-pitch-yaw.

Rotation vectors are in [rad] (axis times angle); roll-pitch-yaw follow the
URDF convention R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z).
``exp3`` and ``log3`` are :func:`pinocchio.exp3` and :func:`pinocchio.log3`:
measured in one run on this machine they cost 0.5 µs and 0.25 µs a call,
where the former hand-written versions cost 5.3 µs and 0.9 µs, and Pinocchio's
log is right near a half turn on any axis (``tests/task/test_paths.py::TestSO3``).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin


def hat(w: npt.ArrayLike) -> np.ndarray:
    """Skew matrix [w]× with [w]× v = w × v, shape (3, 3)."""
    x, y, z = np.asarray(w, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp3(w: npt.ArrayLike) -> np.ndarray:
    """Rotation exp([w]×) of a rotation vector w [rad], shape (3, 3)."""
    return pin.exp3(np.asarray(w, dtype=float).reshape(3))


def log3(rotation: npt.ArrayLike) -> np.ndarray:
    """Rotation vector w [rad] with exp3(w) = R, |w| <= π, shape (3,)."""
    return pin.log3(np.asarray(rotation, dtype=float).reshape(3, 3))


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
