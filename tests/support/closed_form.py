"""Closed-form dynamics of the paper's 2-link arm, derived from eq. (13).

L = ½(m1+m2) r1² q̇1² + ½ m2 r2² (q̇1+q̇2)² + m2 r1 r2 cos q2 (q̇1² + q̇1 q̇2)
    - (m1+m2) g r1 sin q1 - m2 g r2 sin(q1+q2)

gives M q̈ + C q̇ + G = τ with the matrices below (h = m2 r1 r2 sin q2).
The paper's printed forms (eqs. 16, 17, 19, 20) are kept for the errata tests.
"""

import numpy as np

R1, R2, M1, M2, G0 = 0.3, 0.3, 5.0, 3.0, 9.81


def fk(q):
    """Paper eq. (3): (X, Y) of m2."""
    return np.array(
        [
            R1 * np.cos(q[0]) + R2 * np.cos(q[0] + q[1]),
            R1 * np.sin(q[0]) + R2 * np.sin(q[0] + q[1]),
        ]
    )


def mass_matrix(q):
    c2 = np.cos(q[1])
    a = (M1 + M2) * R1**2 + M2 * R2**2 + 2 * M2 * R1 * R2 * c2
    b = M2 * R2**2 + M2 * R1 * R2 * c2
    d = M2 * R2**2
    return np.array([[a, b], [b, d]])


def coriolis_matrix(q, v):
    """Christoffel-symbol C, so that Ṁ - 2C is skew-symmetric."""
    h = -M2 * R1 * R2 * np.sin(q[1])
    return np.array([[h * v[1], h * (v[0] + v[1])], [-h * v[0], 0.0]])


def gravity(q):
    g1 = (M1 + M2) * G0 * R1 * np.cos(q[0]) + M2 * G0 * R2 * np.cos(q[0] + q[1])
    return np.array([g1, M2 * G0 * R2 * np.cos(q[0] + q[1])])


def mass_matrix_dot(q, v):
    dc2 = -np.sin(q[1]) * v[1]
    return np.array(
        [
            [2 * M2 * R1 * R2 * dc2, M2 * R1 * R2 * dc2],
            [M2 * R1 * R2 * dc2, 0.0],
        ]
    )


def printed_mass_matrix(q):
    """Eq. (19) as printed, with d = 0."""
    m = mass_matrix(q)
    m[1, 1] = 0.0
    return m


def printed_coriolis_torques(q, v):
    """Velocity terms of eqs. (16) and (17) as printed."""
    h = M2 * R1 * R2 * np.sin(q[1])
    return np.array([-2 * h * v[0] * v[1] - h * v[0] ** 2, -h * v[0] * v[1]])


def printed_coriolis_matrix(q, v):
    """Eq. (20) as printed."""
    h = M2 * R1 * R2 * np.sin(q[1])
    return np.array([[-2 * h * v[1], -h * v[1]], [-h * v[1], 0.0]])


def analytic_ik(p, elbow=-1.0):
    """Two-link IK of (X, Y) on the elbow branch sign(q2) = elbow."""
    c2 = (p @ p - R1**2 - R2**2) / (2 * R1 * R2)
    q2 = elbow * np.arccos(c2)
    q1 = np.arctan2(p[1], p[0]) - np.arctan2(R2 * np.sin(q2), R1 + R2 * np.cos(q2))
    return np.array([q1, q2])
