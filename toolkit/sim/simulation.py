"""Fixed-step closed-loop simulation with zero-order hold and RK4.

The controller runs at every control instant t_k = k Ts; its torque is held
over [t_k, t_k + Ts) while the plant M q̈ + C q̇ + G = tau + d(t) - τ_f(q̇) is
integrated with classical RK4 on the plant's forward dynamics (Pinocchio's
``aba``), ``substeps`` steps per period. An adaptive ODE solver would fight
the discontinuous sign() law; a fixed step is also what a real digital
controller does.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..control.controller import Controller
from ..exceptions import DimensionMismatch, InvalidParameter, SimulationDiverged
from ..robot.model import RobotModel
from ..task.reference import JointTrajectory
from .disturbances import Disturbance
from .noise import MeasurementNoise
from .plant import Friction
from .plants import PinocchioPlant, Plant

#: Joint speed [rad/s] beyond which a run counts as diverged.
MAX_SPEED = 1e4

#: Control steps between two calls of simulate's ``progress`` callback.
PROGRESS_STRIDE = 2000

#: progress(steps done since the last call, current step index k).
Progress = Callable[[int, int], None]


def memory_limit() -> int:
    """Bytes the logs of all runs together may take: half the machine's RAM."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not Linux
        total = 8 << 30
    return total // 2


def log_bytes(samples: int, nq: int, nv: int) -> int:
    """Bytes a run's logs take: q, v, tau, s, bound, frame position (float64)."""
    return 8 * samples * (nq + 4 * nv + 3)


def check_log_size(total_bytes: int, what: str = "the run") -> None:
    """Refuse, before anything runs, logs larger than :func:`memory_limit`.

    Raises:
        InvalidParameter: naming the size and the limit.
    """
    limit = memory_limit()
    if total_bytes > limit:
        raise InvalidParameter(
            f"{what} would log {total_bytes / 2**30:.3g} GiB, above the limit of "
            f"{limit / 2**30:.3g} GiB (half this machine's memory); use a shorter "
            "duration or a longer dt"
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
        dt: Control period Ts in [s].
        duration: Requested duration in [s].
        divergence: What stopped the run early, or None.
        ee_position: World position of the reference's frame at t_k [m],
            shape (K, 3), when the reference names a frame, else None.
        ee_desired: Desired position of that frame [m], (K, 3), or None.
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


def state_vector(value: npt.ArrayLike, size: int, name: str) -> np.ndarray:
    """A finite float vector of shape (size,), or a one-line error naming it."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be numbers, got {value!r}") from None
    if array.shape != (size,):
        raise DimensionMismatch(f"{name} must have shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(f"{name} must be finite, got {array.tolist()}")
    return array


def nonfinite_torque(t: float, tau: np.ndarray) -> SimulationDiverged:
    """The divergence of a run whose control torque at t [s] is not finite."""
    joint = int(np.argmin(np.isfinite(tau)))
    return SimulationDiverged(t, joint, "the control torque is not finite")


def too_fast(t: float, v: np.ndarray) -> SimulationDiverged:
    """The divergence of a run whose joint speed at t [s] is too high or NaN."""
    joint = int(np.argmax(np.where(np.isfinite(v), np.abs(v), np.inf)))
    return SimulationDiverged(
        t,
        joint,
        f"joint speed {v[joint]:.3g} rad/s is not finite or above {MAX_SPEED:g} rad/s",
    )


def torque_limits(limit: npt.ArrayLike | None, nv: int) -> np.ndarray | None:
    """Actuator limits as shape (nv,), from 1 or nv positive values (or None).

    Raises:
        DimensionMismatch: neither 1 nor nv values.
        InvalidParameter: a limit that is not positive (NaN included).
    """
    if limit is None:
        return None
    array = np.array(limit, dtype=float).reshape(-1)
    if array.size not in (1, nv):
        raise DimensionMismatch(
            f"torque_limit has {array.size} values for a {nv}-joint arm; give 1 or {nv}"
        )
    if not np.all(array > 0):
        raise InvalidParameter(f"torque_limit must be positive, got {array.tolist()}")
    return np.broadcast_to(array, (nv,)).copy()


def simulate(
    plant: RobotModel | Plant,
    controller: Controller,
    reference: JointTrajectory,
    q0: npt.ArrayLike,
    v0: npt.ArrayLike,
    substeps: int = 1,
    disturbance: Disturbance | None = None,
    torque_limit: npt.ArrayLike | None = None,
    noise: MeasurementNoise | None = None,
    friction: Friction | None = None,
    progress: Progress | None = None,
) -> SimulationResult:
    """Run the closed loop over the reference's sample times.

    Args:
        plant: The robot: a :class:`~toolkit.sim.plants.Plant` (e.g. another
            engine), or a model integrated with RK4 (a
            :class:`~toolkit.sim.plants.PinocchioPlant` with ``substeps``,
            ``disturbance`` and ``friction``).
        controller: Controller evaluated at every reference sample.
        reference: Desired joint trajectory sampled at t_k = k Ts.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity in [rad/s], shape (nv,).
        substeps: RK4 steps per control period (>= 1), for a model.
        disturbance: Optional d(t), added to the held torque at the start of
            each RK4 step (held over that step), for a model.
        torque_limit: Actuator saturation |tau_i| <= limit_i [N m], 1 or nv
            values, applied to the controller's output (the logged torque is
            the applied one); None for ideal actuators.
        noise: Measurement noise seen by the controller (the plant and the
            metrics use the true state); None for perfect sensors.
        friction: Joint friction felt by the plant only (for a model).
        progress: Called as progress(steps, k) every :data:`PROGRESS_STRIDE`
            control steps and at the end (for progress bars).

    Returns:
        The time series; a diverged run is returned (not raised) with its
        ``divergence`` set and the arrays cut at the last valid instant.

    Raises:
        InvalidParameter: for an unusable time grid or substep count, a
            non-finite initial state, or logs too large for memory.
        DimensionMismatch: for states, reference or limits of the wrong shape.
        InitialConditionError: if the controller is undefined at t = 0.
    """
    t = np.asarray(reference.t, dtype=float)
    if len(t) < 2:
        raise InvalidParameter("the reference needs at least two samples")
    dt = float(t[1] - t[0])
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12)):
        raise InvalidParameter("the reference must be sampled at a fixed step")
    if isinstance(plant, Plant):
        if disturbance is not None or friction is not None or substeps != 1:
            raise InvalidParameter(
                "substeps, disturbance and friction belong to the plant when "
                "simulate is given a Plant; build the plant with them"
            )
    else:
        plant = PinocchioPlant(plant, substeps, disturbance, friction)
    nq, nv, count = plant.nq, plant.nv, len(t)
    if controller.model.nv != nv:
        raise DimensionMismatch(
            f"the controller's model has nv = {controller.model.nv}, the plant "
            f"nv = {nv}"
        )
    qd, vd, ad = reference.q, reference.v, reference.a
    if qd.shape != (count, nq) or vd.shape != (count, nv) or ad.shape != (count, nv):
        raise DimensionMismatch(
            f"the reference must have q ({count}, {nq}), v and a ({count}, {nv}); "
            f"got {qd.shape}, {vd.shape}, {ad.shape}"
        )
    noise_bytes = 0 if noise is None else 16 * count * nv
    check_log_size(log_bytes(count, nq, nv) + noise_bytes)
    q = state_vector(q0, nq, "q0")
    v = state_vector(v0, nv, "v0")
    limit = torque_limits(torque_limit, nv)
    controller.check_initial_state(controller.error(q, qd[0]), v - vd[0])
    plant.reset(q, v)
    model = controller.model

    q_log = np.empty((count, nq))
    v_log = np.empty((count, nv))
    tau_log = np.empty((count, nv))
    s_log = np.empty((count, nv))
    bound_log = np.empty((count, nv))
    terms = controller.precompute(t) or [None] * count
    step = plant.step
    compute = controller.compute
    times = t.tolist()
    limit_sq = MAX_SPEED**2
    divergence = bound = None
    logged = 0
    report = PROGRESS_STRIDE if progress is not None else count + 1
    if noise is not None:
        noise_q, noise_v = noise.samples(count, nv)
        shift = (lambda q, dq: q + dq) if model.is_vector_space else model.integrate
    try:
        for k in range(count):
            tk = times[k]
            if noise is None:
                tau, s, bound = compute(tk, q, v, qd[k], vd[k], ad[k], terms[k])
            else:
                tau, s, bound = compute(
                    tk,
                    shift(q, noise_q[k]),
                    v + noise_v[k],
                    qd[k],
                    vd[k],
                    ad[k],
                    terms[k],
                )
            if not math.isfinite(tau.sum()):  # before saturation clips inf away
                raise nonfinite_torque(tk, tau)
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
            if k == report:
                progress(PROGRESS_STRIDE, k)  # type: ignore[misc]
                report += PROGRESS_STRIDE
            q, v = step(tk, tau, dt)
            if not v.dot(v) < limit_sq:  # also catches NaN
                raise too_fast(times[k + 1], v)
    except SimulationDiverged as err:
        divergence = err
    if progress is not None:
        progress((count - 1) - (report - PROGRESS_STRIDE), count - 1)
    reached = logged
    has_bound = bound is not None  # from the last instant computed
    ee_position = ee_desired = None
    if reference.frame is not None:
        ee_position = model.frame_positions(q_log[:reached], reference.frame)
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
