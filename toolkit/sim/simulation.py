"""One closed-loop run: :func:`simulate`, a thin front of the one loop.

The controller runs at every control instant t_k = k Ts; its torque is held
over [t_k, t_k + Ts) while the plant advances (by default M q̈ + C q̇ + G =
tau + d(t) - τ_f(q̇) integrated with classical RK4 on Pinocchio's ``aba``,
``substeps`` steps per period: :class:`~toolkit.sim.plants.PinocchioPlant`).
An adaptive ODE solver would fight the discontinuous sign() law; a fixed
step is also what a real digital controller does. The loop itself is
:func:`~toolkit.sim.loop.closed_loop`, shared with
:func:`~toolkit.sim.simulate_batch`.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..control.controller import Controller
from ..exceptions import (
    DimensionMismatch,
    InvalidParameter,
    SimulationDiverged,
    warn_renamed,
)
from ..robot.model import PinocchioModel, RobotModel
from ..task.reference import JointTrajectory
from .conditions import LoopConditions, check_estimable
from .conditions import torque_limits as torque_limits  # re-exported
from .loop import MAX_SPEED as MAX_SPEED  # re-exported
from .loop import PROGRESS_STRIDE as PROGRESS_STRIDE  # re-exported
from .loop import Desired, Logs, LoopArrays, Progress, closed_loop, default_loop
from .plants import PinocchioPlant, Plant
from .sensing import velocity_estimator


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
        state: The law's state at t_k by field name, each (K, nv), for a law
            with state (super-twisting's w, an adaptive gain), else None.
        loop: Which closed loop ran it: ``"native"`` or ``"python"``.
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
    state: dict[str, np.ndarray] | None = None
    loop: str = "python"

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


def time_grid(reference: JointTrajectory) -> np.ndarray:
    """The reference's sample times (K,), checked: K >= 2, a fixed step.

    Raises:
        InvalidParameter: fewer than two samples or an irregular grid.
    """
    t = np.asarray(reference.t, dtype=float)
    if len(t) < 2:
        raise InvalidParameter("the reference needs at least two samples")
    dt = float(t[1] - t[0])
    if not (dt > 0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=1e-12)):
        raise InvalidParameter("the reference must be sampled at a fixed step")
    return t


def frame_positions_of(model: RobotModel) -> Callable[[np.ndarray, str], np.ndarray]:
    """The model's ``frame_positions`` for the logs' Cartesian metrics.

    A Pinocchio model's are compiled (the same Pinocchio calls in C++, the
    same numbers bit for bit) unless the default loop is ``"python"``
    (:func:`~toolkit.sim.loop.set_default_loop`, ``SMC_LOOP``), which keeps
    every Pinocchio call of a run in Python.
    """
    if isinstance(model, PinocchioModel):
        compiled = default_loop() != "python"
        return functools.partial(model.frame_positions, compiled=compiled)
    return model.frame_positions


def result_of(
    name: str,
    t: np.ndarray,
    logs: Logs,
    run: int,
    reference: JointTrajectory,
    frame_positions: Callable[[np.ndarray, str], np.ndarray] | None,
) -> SimulationResult:
    """Run ``run``'s :class:`SimulationResult` from the loop's logs.

    Args:
        name: The controller's name.
        t: The control instants (K,).
        logs: What :func:`~toolkit.sim.loop.closed_loop` logged.
        run: Index of the run in the logs.
        reference: That run's reference (its frame, desired positions).
        frame_positions: The model's ``frame_positions`` (None: not logged).
    """
    n = int(logs.reached[run])
    batched = logs.q.shape[1] > 1

    def cut(log: np.ndarray) -> np.ndarray:
        rows = log[:n, run]
        return rows.copy() if batched else rows

    ee_position = ee_desired = None
    if reference.frame is not None and frame_positions is not None:
        ee_position = frame_positions(cut(logs.q), reference.frame)
        if reference.position is not None:
            ee_desired = reference.position[:n].copy()
    return SimulationResult(
        controller=name,
        t=t[:n].copy(),
        q=cut(logs.q),
        v=cut(logs.v),
        q_d=reference.q[:n].copy(),
        v_d=reference.v[:n].copy(),
        tau=cut(logs.tau),
        s=cut(logs.s),
        bound=cut(logs.bound) if logs.has_bound else None,
        dt=float(t[1] - t[0]),
        duration=float(t[-1]),
        divergence=logs.divergence[run],
        ee_position=ee_position,
        ee_desired=ee_desired,
        state=None
        if logs.state is None
        else {n: cut(x) for n, x in logs.state.items()},
        loop=logs.loop,
    )


def simulate(
    plant: Plant | RobotModel,
    controller: Controller,
    reference: JointTrajectory,
    q0: npt.ArrayLike,
    v0: npt.ArrayLike,
    loop_conditions: LoopConditions | None = None,
    progress: Progress | None = None,
    *,
    loop: LoopConditions | None = None,
) -> SimulationResult:
    """Run the closed loop over the reference's sample times.

    Args:
        plant: The robot: a :class:`~toolkit.sim.plants.Plant` of one run
            (a :class:`~toolkit.sim.plants.PinocchioPlant` with its substeps,
            disturbance and friction, a MuJoCo plant, ...), or a model, which
            means ``PinocchioPlant(model)`` (RK4, one step per period).
        controller: Controller evaluated at every reference sample; its
            clock is started here at the reference's first instant
            (``controller.start(reference.t[0])``), whatever it was.
        reference: Desired joint trajectory sampled at t_k = k Ts.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity in [rad/s], shape (nv,).
        loop_conditions: Sensing and actuation: measurement noise seen by the controller
            (the plant and the metrics use the true state), where its
            velocity comes from (the plant's, or an estimator fed the
            measured q at every sample, reset with (q0, v0)) and the torque
            limit applied to its output (the logged torque is the applied
            one); None for perfect sensors and ideal actuators.
        progress: Called as progress(steps, k) every
            :data:`~toolkit.sim.loop.PROGRESS_STRIDE` control steps and at the
            end (for progress bars).
        loop: The old name of ``loop_conditions`` (a DeprecationWarning; the
            word ``loop`` now names the loop that runs, native or python).

    Returns:
        The time series; a diverged run is returned (not raised) with its
        ``divergence`` set and the arrays cut at the last valid instant.

    Raises:
        InvalidParameter: for an unusable time grid, a non-finite initial
            state, logs too large for memory, ``loop_conditions`` that are not a
            :class:`~toolkit.sim.LoopConditions`, a velocity estimate on an
            arm whose q is not a vector.
        DimensionMismatch: for states, reference, limits or a per-joint
            Levant L of the wrong shape.
        InitialConditionError: if the controller is undefined at t = 0.
    """
    t = time_grid(reference)
    if isinstance(plant, RobotModel):
        plant = PinocchioPlant(plant)
    if loop is not None:
        warn_renamed("simulate(loop=)", "simulate(loop_conditions=)")
        if loop_conditions is None:
            loop_conditions = loop
    conditions = LoopConditions() if loop_conditions is None else loop_conditions
    if not isinstance(conditions, LoopConditions):
        raise InvalidParameter(
            f"loop_conditions must be a LoopConditions (noise, torque limit), got "
            f"{conditions!r}; "
            "substeps, disturbance and friction belong to the plant: "
            "PinocchioPlant(model, substeps, disturbance, friction)"
        )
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
    noise_bytes = 0 if conditions.noise is None else 16 * count * nv
    check_log_size(log_bytes(count, nq, nv) + noise_bytes)
    q = state_vector(q0, nq, "q0")
    v = state_vector(v0, nv, "v0")
    limit = torque_limits(conditions.torque_limit, nv)
    estimator = velocity_estimator([conditions.sensing], float(t[1] - t[0]), nv)
    if estimator is not None:
        check_estimable(controller.model)
    controller.start(float(t[0]))  # the law's clock starts with the reference
    controller.check_initial_state(controller.error(q, qd[0]), v - vd[0])
    noise_q = noise_v = None
    if conditions.noise is not None:
        noise_q, noise_v = conditions.noise.samples(count, nv)
    logs = closed_loop(
        plant,
        controller,
        Desired(t, qd, vd, ad),
        q,
        v,
        LoopArrays(noise_q, noise_v, limit, estimator),
        progress,
    )
    model = controller.model
    return result_of(controller.name, t, logs, 0, reference, frame_positions_of(model))
