"""Many closed-loop runs in lockstep: one batched Pinocchio call per stage.

:func:`simulate_batch` runs B runs that share the robot model, the time grid,
the controller class and the substep count, and may differ in gains, initial
state, reference, disturbance, measurement noise, torque limit, friction and
plant model. The controller is the serial class evaluated on (B, nv) arrays
(:meth:`~toolkit.control.Controller.batched`), the plant the same RK4 on
Pinocchio's ``rneaInParallel``/``abaInParallel``; every run gives the
numbers :func:`~toolkit.sim.simulate` gives it alone (tested to 1e-12).
Runs that diverge are frozen and reported with their time and reason while
the others go on. Runs whose plants differ (model mismatch) are grouped by
plant model: one batched call per group and stage.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..control.controller import Controller
from ..control.gains import Gains
from ..exceptions import (
    BoundViolation,
    DimensionMismatch,
    InvalidParameter,
    SimulationDiverged,
)
from ..robot.batch import BatchDynamics
from ..robot.model import PinocchioModel
from ..task.reference import JointTrajectory
from .conditions import PlantConditions
from .disturbances import Disturbance, Sinusoid
from .integrators import vector_space_rk4
from .plant import Friction
from .plants import check_substeps
from .simulation import (
    MAX_SPEED,
    PROGRESS_STRIDE,
    Progress,
    SimulationResult,
    check_log_size,
    log_bytes,
    nonfinite_torque,
    state_vector,
    too_fast,
    torque_limits,
)


@dataclass(frozen=True)
class BatchRun:
    """One run of a batch.

    Attributes:
        gains: The controller's gains for this run.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity [rad/s], shape (nv,).
        reference: Desired trajectory (the same time grid for every run).
        conditions: Plant model, disturbance, torque limit, noise and friction
            of this run (default: the nominal model, nothing else).
    """

    gains: Gains
    q0: npt.ArrayLike
    v0: npt.ArrayLike
    reference: JointTrajectory
    conditions: PlantConditions | None = field(default=None)


@dataclass(frozen=True, eq=False)
class _StackedSinusoid:
    """B sinusoids evaluated at once; fields (B, nv), the Sinusoid formula."""

    amplitude: np.ndarray
    frequency: np.ndarray
    offset: np.ndarray
    phase: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torques of every run at time t [s], shape (B, nv)."""
        angle = 2.0 * math.pi * self.frequency * t + self.phase
        return self.offset + self.amplitude * np.sin(angle)


def _stacked_disturbance(
    parts: Sequence[Disturbance | None], nv: int
) -> Callable[[float], np.ndarray] | None:
    """d(t) of every run as one (B, nv) array (sinusoids in one evaluation)."""
    if all(d is None for d in parts):
        return None
    if all(d is None or isinstance(d, Sinusoid) for d in parts):
        zero = np.zeros(nv)

        def field_of(name: str) -> np.ndarray:
            return np.stack(
                [
                    zero
                    if d is None
                    else np.broadcast_to(np.asarray(getattr(d, name)), (nv,))
                    for d in parts
                ]
            )

        names = ("amplitude", "frequency", "offset", "phase")
        return _StackedSinusoid(*(field_of(name) for name in names))
    zeros = np.zeros(nv)
    return lambda t: np.stack([zeros if d is None else d(t) for d in parts])


def _stacked_friction(parts: Sequence[Friction | None], nv: int) -> Friction | None:
    if all(f is None for f in parts):
        return None
    viscous = np.stack(
        [
            np.zeros(nv) if f is None else np.broadcast_to(f.viscous, (nv,))
            for f in parts
        ]
    )
    coulomb = np.stack(
        [
            np.zeros(nv) if f is None else np.broadcast_to(f.coulomb, (nv,))
            for f in parts
        ]
    )
    return Friction(viscous, coulomb)


def _plant_dynamics(
    plants: Sequence[PinocchioModel], friction: Friction | None
) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """Batched forward dynamics, one Pinocchio call per distinct plant model."""
    groups: dict[int, list[int]] = {}
    models: dict[int, PinocchioModel] = {}
    for r, plant in enumerate(plants):
        groups.setdefault(id(plant), []).append(r)
        models[id(plant)] = plant
    calls = [
        (np.array(rows), BatchDynamics(models[key]).forward_dynamics)
        for key, rows in groups.items()
    ]
    if len(calls) == 1:
        fd = calls[0][1]
    else:

        def fd(q, v, tau):
            out = np.empty_like(tau)
            for rows, group_fd in calls:
                out[rows] = group_fd(q[rows], v[rows], tau[rows])
            return out

    if friction is None:
        return fd
    torque = friction.torque
    return lambda q, v, tau: fd(q, v, tau - torque(v))


def simulate_batch(
    controller_type: type[Controller],
    model: PinocchioModel,
    runs: Sequence[BatchRun],
    substeps: int = 1,
    frame_positions: bool = True,
    progress: Progress | None = None,
) -> list[SimulationResult]:
    """Simulate B runs in lockstep; one :class:`SimulationResult` per run.

    Args:
        controller_type: The controller class every run uses.
        model: The controllers' (nominal) model; a vector space.
        runs: The runs (gains, start, reference, conditions).
        substeps: RK4 steps per control period (>= 1), shared.
        frame_positions: Log the tracked frame's position (needed for the
            Cartesian metrics; forward kinematics per sample and run).
        progress: Called as progress(steps, k), as :func:`simulate` does.

    Returns:
        The results in the order of ``runs``, each equal to what
        :func:`~toolkit.sim.simulate` returns for that run.

    Raises:
        InvalidParameter: no runs, different time grids, bad substeps, logs
            too large, a model that is not a vector space, or gains that differ
            in a field that cannot vary (exponents, switching law).
        DimensionMismatch: states or references of the wrong shape.
        InitialConditionError: a run whose law is undefined at t = 0.
    """
    if not runs:
        raise InvalidParameter("simulate_batch needs at least one run")
    substeps = check_substeps(substeps)
    first = runs[0].reference
    t = np.asarray(first.t, dtype=float)
    if len(t) < 2:
        raise InvalidParameter("the reference needs at least two samples")
    for i, batch_run in enumerate(runs):
        if not np.array_equal(batch_run.reference.t, t):
            raise InvalidParameter(
                f"run {i} has another time grid than run 0; a batch shares one"
            )
    dt = float(t[1] - t[0])
    nq, nv, count, size = model.nq, model.nv, len(t), len(runs)
    check_log_size(size * log_bytes(count, nq, nv), f"a batch of {size} runs")
    controller = controller_type.batched(model, [x.gains for x in runs])

    def stack(name: str, width: int) -> np.ndarray:
        arrays = [getattr(x.reference, name) for x in runs]
        if all(a is arrays[0] for a in arrays):
            return np.broadcast_to(arrays[0][:, None, :], (count, size, width))
        for i, a in enumerate(arrays):
            if a.shape != (count, width):
                raise DimensionMismatch(
                    f"run {i}: reference.{name} must have shape ({count}, {width})"
                )
        return np.stack(arrays, axis=1)

    qd, vd, ad = stack("q", nq), stack("v", nv), stack("a", nv)
    q = np.array([state_vector(x.q0, nq, f"run {i}: q0") for i, x in enumerate(runs)])
    v = np.array([state_vector(x.v0, nv, f"run {i}: v0") for i, x in enumerate(runs)])
    conditions = [x.conditions or PlantConditions(model) for x in runs]
    limits = [torque_limits(c.torque_limit, nv) for c in conditions]
    limit = (
        None
        if all(x is None for x in limits)
        else np.stack([np.full(nv, np.inf) if x is None else x for x in limits])
    )
    controller.check_initial_state(q - qd[0], v - vd[0])

    noisy = [c.noise for c in conditions]
    has_noise = any(n is not None for n in noisy)
    if has_noise:
        samples = [
            n.samples(count, nv) if n is not None else (None, None) for n in noisy
        ]
        zeros = np.zeros((count, nv))
        noise_q = np.stack([zeros if a is None else a for a, _ in samples], axis=1)
        noise_v = np.stack([zeros if b is None else b for _, b in samples], axis=1)
    disturbance = _stacked_disturbance([c.disturbance for c in conditions], nv)
    friction = _stacked_friction([c.friction for c in conditions], nv)
    h = dt / substeps
    step = vector_space_rk4(
        _plant_dynamics([c.plant for c in conditions], friction), nv, h
    )

    q_log = np.empty((count, size, nq))
    v_log = np.empty((count, size, nv))
    tau_log = np.empty((count, size, nv))
    s_log = np.empty((count, size, nv))
    bound_log = np.empty((count, size, nv))
    reached = np.full(size, count)
    divergence: list[SimulationDiverged | None] = [None] * size
    alive = np.ones(size, dtype=bool)
    all_alive = True
    lower = None if limit is None else -limit
    has_bound = False
    times = t.tolist()
    limit_sq = MAX_SPEED**2
    report = PROGRESS_STRIDE if progress is not None else count + 1
    compute = controller.compute
    terms = controller.precompute(t) or [None] * count
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for k in range(count):
            tk = times[k]
            if has_noise:
                qm, vm = q + noise_q[k], v + noise_v[k]
            else:
                qm, vm = q, v
            tau, s, bound = compute(tk, qm, vm, qd[k], vd[k], ad[k], terms[k])
            if not all_alive:  # frozen runs: no torque (their law may be NaN)
                tau = np.where(alive[:, None], tau, 0.0)
            if not math.isfinite(tau.sum()):  # one check for all runs
                undefined = alive & ~np.isfinite(tau).all(axis=1)
                e = qm - qd[k]
                for row in np.flatnonzero(undefined).tolist():
                    divergence[row] = _undefined_law(tk, e[row], tau[row], bound, row)
                    reached[row] = k
                alive &= ~undefined
                all_alive = False
                tau = np.where(alive[:, None], tau, 0.0)
            if limit is not None:
                tau = np.clip(tau, lower, limit)
            q_log[k] = q
            v_log[k] = v
            tau_log[k] = tau
            s_log[k] = s
            if bound is not None:
                bound_log[k] = bound
                has_bound = True
            if k == count - 1 or not alive.any():
                break
            if k == report:
                progress(PROGRESS_STRIDE, k)  # type: ignore[misc]
                report += PROGRESS_STRIDE
            for j in range(substeps):
                if disturbance is None:
                    q, v = step(q, v, tau)
                else:
                    q, v = step(q, v, tau + disturbance(tk + j * h))
            if not np.einsum("ij,ij->", v, v) < limit_sq:  # NaN too; then per run
                fast = alive & ~(np.einsum("ij,ij->i", v, v) < limit_sq)
                for row in np.flatnonzero(fast).tolist():
                    divergence[row] = too_fast(times[k + 1], v[row])
                    reached[row] = k + 1
                alive &= ~fast
                all_alive = False
            if not all_alive:  # frozen runs keep a finite state
                q = np.where(alive[:, None], q, q_log[k])
                v = np.where(alive[:, None], v, v_log[k])
    if progress is not None:
        progress((count - 1) - (report - PROGRESS_STRIDE), count - 1)
    frame = first.frame if frame_positions else None
    results = []
    for r, batch_run in enumerate(runs):
        n = int(reached[r])
        ee_position = ee_desired = None
        if frame is not None:
            ee_position = model.frame_positions(q_log[:n, r], frame)
            if batch_run.reference.position is not None:
                ee_desired = batch_run.reference.position[:n].copy()
        results.append(
            SimulationResult(
                controller=controller.name,
                t=t[:n].copy(),
                q=q_log[:n, r].copy(),
                v=v_log[:n, r].copy(),
                q_d=batch_run.reference.q[:n].copy(),
                v_d=batch_run.reference.v[:n].copy(),
                tau=tau_log[:n, r].copy(),
                s=s_log[:n, r].copy(),
                bound=bound_log[:n, r].copy() if has_bound else None,
                dt=dt,
                duration=float(t[-1]),
                divergence=divergence[r],
                ee_position=ee_position,
                ee_desired=ee_desired,
            )
        )
    return results


def _undefined_law(
    t: float, e: np.ndarray, tau: np.ndarray, bound: np.ndarray | None, run: int
) -> SimulationDiverged:
    """Why a run's torque is not finite, as :func:`simulate` would say.

    Its bound left (what the serial law raises), else a non-finite torque.
    ``bound`` is (nv,) when the runs share an envelope, else (B, nv).
    """
    if bound is not None:
        row = bound if bound.ndim == 1 else bound[run]
        ratio = np.abs(e) / row
        i = int(np.argmax(np.where(np.isnan(ratio), np.inf, ratio)))
        if not ratio[i] < 1.0:
            return BoundViolation(t, i, float(e[i]), float(row[i]))
    return nonfinite_torque(t, tau)
