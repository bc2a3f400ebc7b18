"""Many closed-loop runs in lockstep: one batched Pinocchio call per stage.

:func:`simulate_batch` runs B runs that share the robot model, the time grid,
the controller class, the substep count and the velocity sensing's source
(exact, levant or fd), and may differ in gains, initial state, reference,
disturbance, measurement noise, the estimator's settings, torque limit,
friction and plant model. The controller is the serial class evaluated on (B, nv) arrays
(:meth:`~toolkit.control.Controller.batched`), the plant
:meth:`PinocchioPlant.batch <toolkit.sim.plants.PinocchioPlant.batch>`, the
loop the one :func:`~toolkit.sim.simulate` runs
(:func:`~toolkit.sim.loop.closed_loop`); every run gives the numbers
:func:`~toolkit.sim.simulate` gives it alone (tested bit for bit). Runs that
diverge are frozen and reported with their time and reason while the others
go on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .. import native
from ..control.controller import Controller
from ..control.gains import Gains
from ..exceptions import DimensionMismatch, InvalidParameter, warn_renamed
from ..robot.batch import batchable
from ..robot.model import RobotModel
from ..task.reference import JointTrajectory
from .conditions import LoopConditions, PlantConditions, torque_limits
from .loop import Desired, LoopArrays, Progress, closed_loop, default_loop
from .native import disturbance_parts
from .plants import PinocchioPlant
from .sensing import velocity_estimator
from .simulation import (
    SimulationResult,
    check_log_size,
    frame_positions_of,
    log_bytes,
    result_of,
    state_vector,
    time_grid,
)


@dataclass(frozen=True)
class RunInputs:
    """What one run of a batch starts from (its result is a ``SimulationResult``).

    Attributes:
        gains: The controller's gains for this run.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity [rad/s], shape (nv,).
        reference: Desired trajectory (the same time grid for every run).
        plant_conditions: Plant model, disturbance and friction of this run
            (default: the nominal model, nothing else).
        loop_conditions: Measurement noise, velocity sensing and torque limit
            of this run (default: none).
    """

    gains: Gains
    q0: npt.ArrayLike
    v0: npt.ArrayLike
    reference: JointTrajectory
    plant_conditions: PlantConditions | None = None
    loop_conditions: LoopConditions | None = None


class BatchRun(RunInputs):
    """Deprecated: the old name of :class:`RunInputs` (for one release).

    It takes the old keywords ``plant`` and ``loop`` (the conditions) and
    reads them back under those names; making one warns (DeprecationWarning).
    """

    def __init__(
        self,
        gains: Gains,
        q0: npt.ArrayLike,
        v0: npt.ArrayLike,
        reference: JointTrajectory,
        plant: PlantConditions | None = None,
        loop: LoopConditions | None = None,
        *,
        plant_conditions: PlantConditions | None = None,
        loop_conditions: LoopConditions | None = None,
    ) -> None:
        """The run, with a DeprecationWarning."""
        warn_renamed(
            "BatchRun",
            "RunInputs (whose plant and loop are plant_conditions and loop_conditions)",
        )
        super().__init__(
            gains,
            q0,
            v0,
            reference,
            plant_conditions if plant is None else plant,
            loop_conditions if loop is None else loop,
        )

    @property
    def plant(self) -> PlantConditions | None:
        """Deprecated: the old name of :attr:`plant_conditions`."""
        return self.plant_conditions

    @property
    def loop(self) -> LoopConditions | None:
        """Deprecated: the old name of :attr:`loop_conditions`."""
        return self.loop_conditions


def _shared_grid(runs: Sequence[RunInputs]) -> np.ndarray:
    t = time_grid(runs[0].reference)
    for i, inputs in enumerate(runs):
        if not np.array_equal(inputs.reference.t, t):
            raise InvalidParameter(
                f"run {i} has another time grid than run 0; a batch shares one"
            )
    return t


def _stacked_reference(runs: Sequence[RunInputs], nq: int, nv: int) -> Desired:
    """The runs' references as (K, B, ·) arrays (a shared one broadcast)."""
    t = np.asarray(runs[0].reference.t, dtype=float)
    count, size = len(t), len(runs)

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

    return Desired(t, stack("q", nq), stack("v", nv), stack("a", nv))


def _stacked_loop(
    loops: Sequence[LoopConditions], t: np.ndarray, nv: int
) -> LoopArrays:
    """Noise (K, B, nv), torque limits (B, nv) (inf: none), one estimator (B, nv)."""
    count = len(t)
    limits = [torque_limits(c.torque_limit, nv) for c in loops]
    limit = None
    if any(x is not None for x in limits):
        limit = np.stack([np.full(nv, np.inf) if x is None else x for x in limits])
    sensing = [c.sensing for c in loops]
    estimator = velocity_estimator(sensing, float(t[1] - t[0]), nv)
    if all(c.noise is None for c in loops):
        return LoopArrays(None, None, limit, estimator)
    zeros = np.zeros((count, nv))
    samples = [
        (zeros, zeros) if c.noise is None else c.noise.samples(count, nv) for c in loops
    ]
    noise_q = np.stack([a for a, _ in samples], axis=1)
    noise_v = np.stack([b for _, b in samples], axis=1)
    return LoopArrays(noise_q, noise_v, limit, estimator)


def _native_split(
    conditions: Sequence[PlantConditions],
) -> tuple[list[int], list[int]] | None:
    """(runs with a native plant, the others) when a batch has both, else None.

    A disturbance other than sinusoids and steps has no native version:
    those runs take the Python loop, as they would alone, and the others the
    native one, so every run of a batch equals its serial run bit for bit.
    """
    if default_loop() == "python" or native.extension() is None:
        return None
    nv = conditions[0].model.nv
    plain = [
        r
        for r, c in enumerate(conditions)
        if disturbance_parts(c.disturbance, nv) is not None
    ]
    if not plain or len(plain) == len(conditions):
        return None
    rest = [r for r in range(len(conditions)) if r not in set(plain)]
    return plain, rest


def simulate_batch(
    controller_type: type[Controller],
    model: RobotModel,
    runs: Sequence[RunInputs],
    substeps: int = 1,
    frame_positions: bool = True,
    progress: Progress | None = None,
) -> list[SimulationResult]:
    """Simulate B runs in lockstep; one :class:`SimulationResult` per run.

    Args:
        controller_type: The controller class every run uses.
        model: The controllers' (nominal) model: a
            :class:`~toolkit.robot.PinocchioModel` whose q is a vector.
        runs: The runs (gains, start, reference, plant and loop conditions).
        substeps: RK4 steps per control period (>= 1), shared.
        frame_positions: Log the tracked frame's position (needed for the
            Cartesian metrics; forward kinematics per sample and run).
        progress: Called as progress(steps, k), as :func:`simulate` does.

    Returns:
        The results in the order of ``runs``, each equal to what
        :func:`~toolkit.sim.simulate` returns for that run.

    Raises:
        InvalidParameter: no runs, different time grids, bad substeps, logs
            too large, a model that is not a Pinocchio one or not a vector
            space, gains that differ in a field that cannot vary (exponents,
            switching law), or runs with different velocity sources.
        DimensionMismatch: states or references of the wrong shape.
        InitialConditionError: a run whose law is undefined at t = 0.
    """
    if not runs:
        raise InvalidParameter("simulate_batch needs at least one run")
    conditions = [x.plant_conditions or PlantConditions(model) for x in runs]
    split = _native_split(conditions)
    if split is not None:  # each run on the loop its serial run takes
        results: list[SimulationResult | None] = [None] * len(runs)
        for rows, report in ((split[0], None), (split[1], progress)):
            group = simulate_batch(
                controller_type,
                model,
                [runs[r] for r in rows],
                substeps,
                frame_positions,
                report,
            )
            for r, result in zip(rows, group):
                results[r] = result
        return results  # type: ignore[return-value]
    plant = PinocchioPlant.batch(conditions, substeps)
    t = _shared_grid(runs)
    nq, nv, count, size = model.nq, model.nv, len(t), len(runs)
    check_log_size(size * log_bytes(count, nq, nv), f"a batch of {size} runs")
    controller = controller_type.batched(batchable(model), [x.gains for x in runs])
    desired = _stacked_reference(runs, nq, nv)
    q = np.array([state_vector(x.q0, nq, f"run {i}: q0") for i, x in enumerate(runs)])
    v = np.array([state_vector(x.v0, nv, f"run {i}: v0") for i, x in enumerate(runs)])
    loops = [x.loop_conditions or LoopConditions() for x in runs]
    arrays = _stacked_loop(loops, t, nv)
    controller.check_initial_state(q - desired.q[0], v - desired.v[0])
    logs = closed_loop(
        plant,
        controller,
        desired,
        q,
        v,
        arrays,
        progress,
        run_models=[c.model for c in conditions],
        run_disturbances=[c.disturbance for c in conditions],
    )
    positions = frame_positions_of(model) if frame_positions else None
    return [
        result_of(controller.name, t, logs, r, x.reference, positions)
        for r, x in enumerate(runs)
    ]
