"""One RK4 step of the plant (q̇, v̇) = (v, forward_dynamics(q, v, τ)).

:func:`rk4_step` is classical RK4 with configurations moved by
``integrate`` (correct on any joint, continuous and spherical ones included).
:func:`vector_space_rk4` is the same step for q in R^nv with its stage points
simplified (fewer array operations, equal to rounding: tested).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Joint accelerations [rad/s^2] of (q, v, tau).
Dynamics = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
#: Configuration reached from q by a displacement dq.
Integrate = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: One integration step (q, v, tau) -> (q⁺, v⁺).
StepFunction = Callable[
    [np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]
]


def rk4_step(
    dynamics: Dynamics,
    integrate: Integrate,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    h: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 over a step h [s] with tau held, q moved by ``integrate``."""
    half = 0.5 * h
    k1 = dynamics(q, v, tau)
    v2 = v + half * k1
    k2 = dynamics(integrate(q, half * v), v2, tau)
    v3 = v + half * k2
    k3 = dynamics(integrate(q, half * v2), v3, tau)
    v4 = v + h * k3
    k4 = dynamics(integrate(q, h * v3), v4, tau)
    sixth = h / 6.0
    return (
        integrate(q, sixth * (v + 2.0 * (v2 + v3) + v4)),
        v + sixth * (k1 + 2.0 * (k2 + k3) + k4),
    )


def vector_space_rk4(dynamics: Dynamics, nv: int, h: float) -> StepFunction:
    """:func:`rk4_step` for q in R^nv, with its stage points simplified.

    With integrate(q, dq) = q + dq the stage points of RK4 on this
    second-order system are q2 = q + h/2 v, q3 = q2 + h²/4 k1,
    q4 = q + h v + h²/2 k2 and q⁺ = q + h v + h²/6 (k1 + k2 + k3). Constants
    are arrays of shape (nv,), which numpy multiplies faster than floats.
    """
    half, full = np.full(nv, 0.5 * h), np.full(nv, h)
    quarter_sq, half_sq = np.full(nv, h * h / 4), np.full(nv, h * h / 2)
    sixth_sq, sixth = np.full(nv, h * h / 6), np.full(nv, h / 6)

    def step(q, v, tau):
        k1 = dynamics(q, v, tau)
        q2 = q + half * v
        k2 = dynamics(q2, v + half * k1, tau)
        k3 = dynamics(q2 + quarter_sq * k1, v + half * k2, tau)
        q_hv = q2 + half * v
        k4 = dynamics(q_hv + half_sq * k2, v + full * k3, tau)
        k23 = k2 + k3
        k123 = k1 + k23
        return q_hv + sixth_sq * k123, v + sixth * (k123 + k23 + k4)

    return step
