"""An experiment: a scenario prepared once (model, reference, start, plant), then run.

:func:`prepare` does everything a run needs before the first simulation
step, and checks it: the robot loads, the start fits it, the reference is
reachable, the logs fit in memory, the conditions fit the robot and the
plant (``pinocchio``, the toolkit's RK4, or ``mujoco``) can hold them.
:func:`run` then simulates one controller on the experiment's plant and
evaluates it.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import warnings
from dataclasses import dataclass

import numpy as np

from ..control.controller import Controller
from ..control.registry import controller_class
from ..control.sampled_layer import DiscreteTimeWarning
from ..exceptions import InvalidParameter, UnreachableTarget, warn_renamed
from ..robot.model import PoseModel, RobotModel, URDFRobot
from ..robot.source import PLANAR_2DOF
from ..sim.conditions import (
    Conditions,
    LoopConditions,
    PlantConditions,
    loop_conditions,
    plant_conditions,
)
from ..sim.disturbances import PaperDisturbance, Sum, paper_scale
from ..sim.loop import default_loop
from ..sim.plants import PinocchioPlant, Plant
from ..sim.simulation import (
    Progress,
    SimulationResult,
    check_log_size,
    log_bytes,
    simulate,
)
from ..task.ik.grid import track_path
from ..task.ik.settings import PathIKSettings
from ..task.ik.solve import solve_pose_ik, solve_position_ik
from ..task.paths.base import plane_of
from ..task.paths.joints import JointPath
from ..task.reference import JointTrajectory
from .metrics import TrackingMetrics, evaluate, joint_error, orientation_error
from .scenario import Scenario, paper_scenario, robot_model

#: The plants :func:`prepare` and :func:`run` know: the toolkit's RK4 on
#: Pinocchio's dynamics, and MuJoCo (the optional extra) on the same URDF.
PLANTS = ("pinocchio", "mujoco")


@dataclass(frozen=True)
class Experiment:
    """A scenario with its model, reference, initial state and plant.

    Attributes:
        scenario: What is run.
        model: The controller's (nominal) model.
        reference: Desired joint trajectory on the scenario's time grid.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity [rad/s], shape (nv,).
        plant_conditions: What acts on the plant: the model it integrates
            (mismatched or nominal), the disturbance, friction.
        loop_conditions: What acts between plant and controller:
            measurement noise, velocity sensing, torque limit.
        plant: The plant that integrates it, one of :data:`PLANTS`.

    ``engine`` and ``loop`` are the old names of :attr:`plant` and
    :attr:`loop_conditions` (read-only, with a DeprecationWarning, for one
    release); ``plant`` meant the plant conditions until then.
    """

    scenario: Scenario
    model: RobotModel
    reference: JointTrajectory
    q0: np.ndarray
    v0: np.ndarray
    plant_conditions: PlantConditions
    loop_conditions: LoopConditions
    plant: str = "pinocchio"

    def __post_init__(self) -> None:
        """Refuse a plant that is not a name (the field's meaning until now)."""
        if not isinstance(self.plant, str):
            raise InvalidParameter(
                f"Experiment.plant is the plant's name, one of {', '.join(PLANTS)}; "
                f"got {type(self.plant).__name__} (the plant's conditions are "
                "plant_conditions)",
                fix=("plant", "pinocchio"),
            )

    @property
    def engine(self) -> str:
        """Deprecated: the old name of :attr:`plant`."""
        warn_renamed("Experiment.engine", "Experiment.plant")
        return self.plant

    @property
    def loop(self) -> LoopConditions:
        """Deprecated: the old name of :attr:`loop_conditions`."""
        warn_renamed("Experiment.loop", "Experiment.loop_conditions")
        return self.loop_conditions


@dataclass
class Run:
    """A simulated controller and its metrics (None if it diverged).

    Attributes:
        result: The time series.
        metrics: The metrics, or None for a run that stopped early.
        joint_error: q - q_d per sample [rad], shape (K, nv) (a ``difference``
            on non-flat joints); None where not computed.
    """

    result: SimulationResult
    metrics: TrackingMetrics | None
    joint_error: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """Q - q_d per sample, shape (K, nv) (flat joints if not computed)."""
        if self.joint_error is not None:
            return self.joint_error
        res = self.result
        if res.q.shape[1] != res.v.shape[1]:
            raise InvalidParameter(
                "this run's joint error needs the model (q is not a vector)"
            )
        return res.q - res.q_d


def check_start(model: RobotModel, scenario: Scenario) -> None:
    """Check the scenario's start vectors against the robot's dimensions.

    Raises:
        InvalidParameter: naming the field, the size needed and given.
    """
    start = scenario.start
    for name, size in (("q0", model.nq), ("v0", model.nv), ("posture", model.nq)):
        value = getattr(start, name)
        if value is not None and len(value) != size:
            raise InvalidParameter(
                f"scenario.{name} needs {size} values for {scenario.robot.urdf.name}, "
                f"got {len(value)}"
            )


def desired_trajectory(model: RobotModel, scenario: Scenario) -> JointTrajectory:
    """Joint reference of the scenario's path, started near the posture or q0.

    A Cartesian path (the paper's circle is one) goes through
    :func:`~toolkit.task.track_path`, with the scenario's orientation,
    compiled unless the process's loop is ``python`` (``--loop python``,
    ``SMC_LOOP=python``: then the Python reference, the specification); a
    :class:`~toolkit.task.JointPath` is sampled as it is (no IK), with the
    frame's positions for the metrics.

    Raises:
        InvalidParameter: a joint path that does not fit the robot, an
            orientation the arm cannot track.
        UnreachableTarget: a sample out of reach, singular or off limits.
    """
    start = scenario.start.posture or scenario.start.q0
    q_init = model.neutral() if start is None else np.array(start, dtype=float)
    path, frame = scenario.path, scenario.robot.frame
    times = scenario.timing.times
    if isinstance(path, JointPath):
        return _sample_joint_path(model, frame, path, times)
    native = default_loop() != "python"
    return track_path(
        model,
        frame,
        path,
        times,
        q_init,
        PathIKSettings(),
        scenario.orientation,
        native=native,
    )


def _sample_joint_path(
    model: RobotModel, frame: str, path: JointPath, times: np.ndarray
) -> JointTrajectory:
    if path.q.shape[1] != model.nq or model.nq != model.nv:
        raise InvalidParameter(
            f"the joint path has {path.q.shape[1]} joints, the robot {model.nq} "
            f"coordinates and {model.nv} velocities; give one column per joint"
        )
    sampled = path.sample(times)
    position = np.array([model.frame_position(q, frame) for q in sampled.q])
    return dataclasses.replace(sampled, frame=frame, position=position)


def start_axes(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The (u, w) axes the start offset is along: the path's plane, or the placement's.

    A path without a plane (line, waypoints, joints) takes the plane of the
    scenario's placement, where the arm's paths go.
    """
    plane = plane_of(scenario.path)
    if plane is not None:
        return plane
    where = scenario.placement
    return np.asarray(where.axis_u), np.asarray(where.axis_w)


def initial_state(
    model: RobotModel, scenario: Scenario, reference: JointTrajectory
) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): the scenario's, or at rest ``start_offset`` from p_d(0).

    p_d(0) is the path's start (the frame's position at q_d(0) for a joint
    path); the offset is along :func:`start_axes`. When the orientation is
    tracked the start has the reference's orientation at t = 0 (only its
    position is offset).
    """
    start = scenario.start
    v0 = np.zeros(model.nv) if start.v0 is None else np.array(start.v0, dtype=float)
    if start.q0 is not None:
        return np.array(start.q0, dtype=float), v0
    path = scenario.path
    if isinstance(path, JointPath):
        origin = model.frame_position(reference.q[0], scenario.robot.frame)
    else:
        origin = path.position(0.0)
    axis_u, axis_w = start_axes(scenario)
    du, dw = start.start_offset
    target = origin + du * axis_u + dw * axis_w
    frame = scenario.robot.frame
    try:
        if scenario.tracks_orientation and isinstance(model, PoseModel):
            held = model.frame_placement(reference.q[0], frame)[0]
            q0 = solve_pose_ik(model, frame, held, target, reference.q[0])
        else:
            q0 = solve_position_ik(model, frame, target, reference.q[0])
    except UnreachableTarget as err:
        raise UnreachableTarget(f"initial configuration: {err}") from None
    return q0, v0


def _uses_paper_disturbance(disturbance) -> bool:
    if isinstance(disturbance, PaperDisturbance):
        return True
    return isinstance(disturbance, Sum) and any(
        _uses_paper_disturbance(p) for p in disturbance.parts
    )


def _paper_scale(model: RobotModel, q0: np.ndarray) -> np.ndarray:
    """Scale of the paper disturbance for another arm (see PaperDisturbance)."""
    paper = paper_scenario()
    paper_model = robot_model(paper.robot)
    paper_diag = np.diag(paper_model.mass_matrix(np.array(paper.start.q0)))
    return paper_scale(np.diag(model.mass_matrix(q0)), paper_diag)


def prepare(
    scenario: Scenario,
    runs: int = 1,
    plant: str = "pinocchio",
    model: RobotModel | None = None,
) -> Experiment:
    """Load, check and precompute everything ``runs`` runs of a scenario need.

    Args:
        scenario: What is run.
        runs: How many runs will be logged at once (the memory check).
        plant: The plant the runs use, one of :data:`PLANTS`.
        model: The robot's model, instead of loading ``scenario.robot`` (any
            :class:`~toolkit.robot.RobotModel`, e.g. a closed-form one; its
            frames must include the scenario's tracked frame).

    Raises:
        URDFLoadError, FrameNotFound: the robot does not load.
        InvalidParameter: start vectors of the wrong size, fewer than two
            moving joints, logs too large for memory, conditions that do not
            fit the robot, an unknown plant, or conditions the plant cannot
            hold (MuJoCo: no mass mismatch, no friction; MuJoCo missing).
        UnreachableTarget: the path or the start is out of reach.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameter(f"prepare needs a Scenario, got {scenario!r}")
    if isinstance(runs, (bool, np.bool_)) or not isinstance(runs, (int, np.integer)):
        raise InvalidParameter(f"runs must be an integer >= 1, got {runs!r}")
    if runs < 1:
        raise InvalidParameter(f"runs must be an integer >= 1, got {runs}")
    conditions = scenario.conditions
    check_plant_name(plant)
    if plant == "mujoco":  # before the IK: what the scenario asks is known
        _check_mujoco(
            conditions.mass_scale != 1.0 or conditions.payload != 0.0,
            bool(conditions.friction_viscous or conditions.friction_coulomb),
        )
    if model is None:
        model = robot_model(scenario.robot)
    if model.nv < 2:
        raise InvalidParameter(
            f"{scenario.robot.name} has {model.nv} moving joint after locking; a "
            "circle in a plane needs at least 2 moving joints"
        )
    check_start(model, scenario)
    samples = scenario.timing.steps + 1
    reference_bytes = 8 * samples * (model.nq + 2 * model.nv + 3)
    check_log_size(
        runs * log_bytes(samples, model.nq, model.nv) + reference_bytes,
        f"{runs} run{'s' if runs > 1 else ''} of {scenario.timing.duration:g} s "
        f"at dt = {scenario.timing.dt:g} s",
    )
    reference = desired_trajectory(model, scenario)
    q0, v0 = initial_state(model, scenario, reference)
    on_plant, in_loop = conditions_for(model, scenario, q0)
    check_plant(plant, on_plant)
    return Experiment(scenario, model, reference, q0, v0, on_plant, in_loop, plant)


def conditions_for(
    model: RobotModel,
    scenario: Scenario,
    q0: np.ndarray,
    conditions: Conditions | None = None,
) -> tuple[PlantConditions, LoopConditions]:
    """The plant and loop conditions of a run: the scenario's (or ``conditions``).

    The loop conditions carry the scenario's velocity sensing.

    The ``paper`` disturbance is scaled per joint for an arm other than the
    paper's (by diag M(q0), see :class:`~toolkit.sim.PaperDisturbance`).
    """
    conditions = scenario.conditions if conditions is None else conditions
    scale = None
    if scenario.robot.name != PLANAR_2DOF and _uses_paper_disturbance(
        conditions.disturbance
    ):
        scale = _paper_scale(model, q0)
    return (
        plant_conditions(model, conditions, scenario.robot.frame, scale),
        loop_conditions(model, conditions, scenario.sensing),
    )


def check_plant_name(plant: str) -> None:
    """Refuse a plant that is not one of :data:`PLANTS`.

    Raises:
        InvalidParameter: naming the plants there are.
    """
    if plant not in PLANTS:
        raise InvalidParameter(
            f"plant must be one of {', '.join(PLANTS)}, got {plant!r}"
        )


def check_plant(plant: str, conditions: PlantConditions) -> None:
    """Refuse, before any simulation, what ``plant`` cannot simulate.

    Raises:
        InvalidParameter: an unknown plant; for ``mujoco``: MuJoCo not
            installed, a model mismatch or friction (MuJoCo's model is built
            from the URDF and has neither), or a model without URDF file.
    """
    check_plant_name(plant)
    if plant != "mujoco":
        return
    _check_mujoco(conditions.mismatched, conditions.friction is not None)
    model = conditions.model
    if not isinstance(model, URDFRobot) or model.urdf_path is None:
        raise InvalidParameter(
            "the mujoco plant is built from the URDF file: load the robot from one"
        )


def _check_mujoco(mismatched: bool, friction: bool) -> None:
    if importlib.util.find_spec("mujoco") is None:
        raise InvalidParameter(
            'the mujoco plant needs MuJoCo: pip install -e ".[mujoco]" (or use '
            "the pinocchio plant)"
        )
    if mismatched or friction:
        raise InvalidParameter(
            "the mujoco plant is built from the URDF and cannot hold a mass "
            "mismatch or friction; drop them or use the pinocchio plant"
        )


def make_plant(experiment: Experiment, plant: str | None = None) -> Plant:
    """The plant of one run of the experiment (a fresh state).

    Args:
        experiment: Its plant conditions and substeps.
        plant: One of :data:`PLANTS`; None for the experiment's own.

    Raises:
        InvalidParameter: what :func:`check_plant` refuses.
    """
    plant = experiment.plant if plant is None else plant
    conditions = experiment.plant_conditions
    check_plant(plant, conditions)
    substeps = experiment.scenario.timing.substeps
    if plant == "mujoco":
        from ..mujoco.plant import MuJoCoPlant

        model = conditions.model
        assert isinstance(model, URDFRobot)  # checked by check_plant
        return MuJoCoPlant(model, substeps, disturbance=conditions.disturbance)
    return PinocchioPlant(
        conditions.model, substeps, conditions.disturbance, conditions.friction
    )


def make_controller(experiment: Experiment, name: str) -> Controller:
    """Controller ``name`` on the experiment's model with the scenario's gains.

    Raises:
        InvalidParameter: unknown name.
        DimensionMismatch: per-joint gains that do not fit the robot.
        InitialConditionError: the law is undefined at the initial state.

    Warns:
        DiscreteTimeWarning: a boundary layer too thin for Ts (the law's
            :meth:`~toolkit.control.Controller.sampled_layer_warning`).
    """
    gains = experiment.scenario.gains_for(name)
    cls = controller_class(name)
    controller = cls(experiment.model, gains)
    chatter = cls.sampled_layer_warning(gains, experiment.scenario.timing.dt)
    if chatter is not None:
        warnings.warn(f"{name}: {chatter}", DiscreteTimeWarning, stacklevel=2)
    reference = experiment.reference
    controller.check_initial_state(
        controller.error(experiment.q0, reference.q[0]),
        experiment.v0 - reference.v[0],
    )
    return controller


def run(
    experiment: Experiment,
    controller: Controller,
    progress: Progress | None = None,
    plant: str | None = None,
) -> Run:
    """Simulate one controller on the experiment's plant and evaluate it.

    Args:
        experiment: What is run (its plant, conditions, reference, start).
        controller: The controller (e.g. :func:`make_controller`).
        progress: Passed to :func:`~toolkit.sim.simulate`.
        plant: ``"pinocchio"`` or ``"mujoco"``; None for the experiment's
            own (``prepare``'s ``plant``, default pinocchio).

    Raises:
        InvalidParameter: a plant that cannot hold the experiment's conditions.
    """
    result = simulate(
        make_plant(experiment, plant),
        controller,
        experiment.reference,
        experiment.q0,
        experiment.v0,
        experiment.loop_conditions,
        progress,
    )
    metrics = None
    scenario = experiment.scenario
    if not result.diverged:
        metrics = evaluate(result, experiment.model, scenario.axes)
        if scenario.tracks_orientation:
            rotation = orientation_error(
                experiment.model, scenario.robot.frame, result.q, result.q_d
            )
            metrics = dataclasses.replace(
                metrics,
                rmse={**metrics.rmse, "rot": float(np.sqrt(np.mean(rotation**2)))},
                max_error={**metrics.max_error, "rot": float(rotation.max())},
            )
    error = joint_error(experiment.model, result.q, result.q_d)
    return Run(result, metrics, error)
