"""Fixed-step closed-loop simulation with zero-order hold and RK4.

The controller runs at every control instant t_k = k Ts; its torque is held
over [t_k, t_k + Ts) while the plant M q̈ + C q̇ + G = tau + d(t) is
integrated with classical RK4 on Pinocchio's ``aba``, ``substeps`` steps per
period. An adaptive ODE solver would fight the discontinuous sign() law; a
fixed step is also what a real digital controller does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .controllers.controller import Controller
from .exceptions import InvalidParameter, SimulationDiverged
from .inverse_kinematics import JointTrajectory
from .model import RobotModel

#: Additive joint-torque disturbance d(t) in [N m], shape (nv,).
Disturbance = Callable[[float], np.ndarray]

#: Joint speed [rad/s] beyond which a run counts as diverged.
MAX_SPEED = 1e4


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the controller's measurements of q and q̇.

    Attributes:
        std_q: Standard deviation on every joint position [rad].
        std_v: Standard deviation on every joint velocity [rad/s].
        seed: Seed of the generator: the same seed gives the same noise.
    """

    std_q: float = 0.0
    std_v: float = 0.0
    seed: int = 0

    def __post_init__(self):
        """Validate: non-negative deviations."""
        for name in ("std_q", "std_v"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InvalidParameter(
                    f"MeasurementNoise.{name} must be >= 0, got {value}"
                )

    def samples(self, count: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
        """Noise on q and q̇ for ``count`` instants, each (count, nv)."""
        rng = np.random.default_rng(self.seed)
        return (
            rng.normal(0.0, self.std_q, (count, nv)),
            rng.normal(0.0, self.std_v, (count, nv)),
        )


@dataclass
class SimulationResult:
    """Time series of one closed-loop run, sampled at the control instants.

    Arrays have one row per control instant actually reached (all N + 1 of
    them unless the run diverged).

    Attributes:
        controller: Name of the controller.
        t: Control instants in [s], shape (K,).
        q, v: State at t_k, shapes (K, nq) and (K, nv).
        q_d, v_d: Reference at t_k, same shapes.
        tau: Torque applied over [t_k, t_k + Ts) in [N m], shape (K, nv).
        s: Sliding variable at t_k, shape (K, nv).
        bound: PPSMC error bound δψ(t_k), shape (K, nv), or None.
        ee_position: World position of the reference's frame at t_k [m],
            shape (K, 3), when the reference names a frame, else None.
        ee_desired: Desired position of that frame [m], (K, 3), or None.
        dt: Control period Ts in [s].
        duration: Requested duration in [s].
        divergence: What stopped the run early, or None.
    """

    controller: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    bound: np.ndarray | None
    dt: float
    duration: float
    divergence: SimulationDiverged | None = None
    ee_position: np.ndarray | None = None
    ee_desired: np.ndarray | None = None

    @property
    def diverged(self) -> bool:
        """True if the run stopped before the requested duration."""
        return self.divergence is not None


def rk4_stepper(forward_dynamics, nv: int, h: float):
    """Classical RK4 step of (q̇, v̇) = (v, aba(q, v, tau)) for q in R^nv.

    The stage points of RK4 on this second-order system simplify to
    q2 = q + h/2 v, q3 = q2 + h²/4 k1, q4 = q + h v + h²/2 k2 and
    q⁺ = q + h v + h²/6 (k1 + k2 + k3), identical to RK4 on the stacked state
    but with fewer array operations. Constants are arrays of shape (nv,),
    which numpy multiplies faster than Python floats.

    Returns:
        step(q, v, tau) -> (q⁺, v⁺).
    """
    half, full = np.full(nv, 0.5 * h), np.full(nv, h)
    quarter_sq, half_sq = np.full(nv, h * h / 4), np.full(nv, h * h / 2)
    sixth_sq, sixth = np.full(nv, h * h / 6), np.full(nv, h / 6)

    def step(q, v, tau):
        k1 = forward_dynamics(q, v, tau)
        q2 = q + half * v
        k2 = forward_dynamics(q2, v + half * k1, tau)
        k3 = forward_dynamics(q2 + quarter_sq * k1, v + half * k2, tau)
        q_hv = q2 + half * v
        k4 = forward_dynamics(q_hv + half_sq * k2, v + full * k3, tau)
        k23 = k2 + k3
        k123 = k1 + k23
        return q_hv + sixth_sq * k123, v + sixth * (k123 + k23 + k4)

    return step


def _rk4_step_manifold(model: RobotModel, q, v, tau, h):
    """RK4 step for configurations on a manifold (``model.integrate``)."""
    fd, integrate = model.forward_dynamics, model.integrate
    half = 0.5 * h
    k1 = fd(q, v, tau)
    v2 = v + half * k1
    k2 = fd(integrate(q, half * v), v2, tau)
    v3 = v + half * k2
    k3 = fd(integrate(q, half * v2), v3, tau)
    v4 = v + h * k3
    k4 = fd(integrate(q, h * v3), v4, tau)
    sixth = h / 6.0
    return (
        integrate(q, sixth * (v + 2.0 * (v2 + v3) + v4)),
        v + sixth * (k1 + 2.0 * (k2 + k3) + k4),
    )


def simulate(
    plant: RobotModel,
    controller: Controller,
    reference: JointTrajectory,
    q0: np.ndarray,
    v0: np.ndarray,
    substeps: int = 1,
    disturbance: Disturbance | None = None,
    torque_limit: np.ndarray | None = None,
    noise: MeasurementNoise | None = None,
) -> SimulationResult:
    """Run the closed loop over the reference's sample times.

    Args:
        plant: Model integrated as the real robot.
        controller: Controller evaluated at every reference sample.
        reference: Desired joint trajectory sampled at t_k = k Ts.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity in [rad/s], shape (nv,).
        substeps: RK4 steps per control period (>= 1).
        disturbance: Optional d(t), added to the held torque at the start of
            each RK4 step (held over that step).
        torque_limit: Actuator saturation |tau_i| <= limit_i [N m], shape
            (nv,), applied to the controller's output (the logged torque is
            the applied one); None for ideal actuators.
        noise: Measurement noise seen by the controller (the plant and the
            metrics use the true state); None for perfect sensors.

    Returns:
        The time series; a diverged run is returned (not raised) with its
        ``divergence`` set and the arrays cut at the last valid instant.

    Raises:
        InvalidParameter: for an unusable time grid or substep count.
        InitialConditionError: if the controller is undefined at t = 0.
    """
    t = np.asarray(reference.t, dtype=float)
    if len(t) < 2:
        raise InvalidParameter("the reference needs at least two samples")
    dt = float(t[1] - t[0])
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12)):
        raise InvalidParameter("the reference must be sampled at a fixed step")
    if int(substeps) != substeps or substeps < 1:
        raise InvalidParameter(f"substeps must be a positive integer, got {substeps}")
    nq, nv, count = plant.nq, plant.nv, len(t)
    q = np.array(q0, dtype=float).reshape(nq)
    v = np.array(v0, dtype=float).reshape(nv)
    qd, vd, ad = reference.q, reference.v, reference.a
    controller.check_initial_state(controller.error(q, qd[0]), v - vd[0])

    q_log = np.empty((count, nq))
    v_log = np.empty((count, nv))
    tau_log = np.empty((count, nv))
    s_log = np.empty((count, nv))
    bound_log = np.empty((count, nv))
    h = dt / substeps
    if getattr(plant, "is_vector_space", False):
        step = rk4_stepper(plant.forward_dynamics, nv, h)
    else:

        def step(q, v, tau):
            return _rk4_step_manifold(plant, q, v, tau, h)

    prepare = getattr(controller, "prepare", None)
    if prepare is not None:
        prepare(t)  # hoist time-only terms out of the loop
    compute = controller.compute
    times = t.tolist()
    limit_sq = MAX_SPEED**2
    divergence = bound = None
    logged = 0
    if noise is not None:
        noise_q, noise_v = noise.samples(count, nv)
        shift = (
            (lambda q, dq: q + dq)
            if getattr(plant, "is_vector_space", False)
            else plant.integrate
        )
    limit = (
        None
        if torque_limit is None
        else np.broadcast_to(np.asarray(torque_limit, dtype=float), (nv,))
    )
    try:
        for k in range(count):
            tk = times[k]
            if noise is None:
                tau, s, bound = compute(tk, q, v, qd[k], vd[k], ad[k])
            else:
                tau, s, bound = compute(
                    tk, shift(q, noise_q[k]), v + noise_v[k], qd[k], vd[k], ad[k]
                )
            if limit is not None:
                tau = np.clip(tau, -limit, limit)
            q_log[k] = q
            v_log[k] = v
            tau_log[k] = tau
            s_log[k] = s
            if bound is not None:
                bound_log[k] = bound
            logged = k + 1
            if logged == count:
                break
            for j in range(substeps):
                if disturbance is None:
                    q, v = step(q, v, tau)
                else:
                    q, v = step(q, v, tau + disturbance(tk + j * h))
            if not v.dot(v) < limit_sq:  # also catches NaN
                joint = int(np.argmax(np.where(np.isfinite(v), np.abs(v), np.inf)))
                raise SimulationDiverged(
                    times[k + 1],
                    joint,
                    f"joint speed {v[joint]:.3g} rad/s is not finite or above "
                    f"{MAX_SPEED:g} rad/s",
                )
    except SimulationDiverged as err:
        divergence = err
    reached = logged
    has_bound = bound is not None  # from the last instant computed
    ee_position = ee_desired = None
    if reference.frame is not None:
        ee_position = np.array(
            [plant.frame_position(q, reference.frame) for q in q_log[:reached]]
        ).reshape(reached, 3)
        if reference.position is not None:
            ee_desired = reference.position[:reached].copy()
    return SimulationResult(
        controller=controller.name,
        t=t[:reached].copy(),
        q=q_log[:reached],
        v=v_log[:reached],
        q_d=qd[:reached].copy(),
        v_d=vd[:reached].copy(),
        tau=tau_log[:reached],
        s=s_log[:reached],
        bound=bound_log[:reached] if has_bound else None,
        dt=dt,
        duration=float(t[-1]),
        divergence=divergence,
        ee_position=ee_position,
        ee_desired=ee_desired,
    )
