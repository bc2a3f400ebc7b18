"""The circle-tracking scenario: robot, reference, initial state, timing.

:func:`paper_scenario` is the paper's §4.1 experiment: the Table 1 arm from
``urdf/planar_2dof.urdf``, the eq. (66) circle, q(0) = (π/3, -π/3),
q̇(0) = 0, 10 s (one lap) at a 1 ms control period.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .controllers import (
    FTSMC,
    NFTSMC,
    PPSMC,
    SMC,
    ComputedTorque,
    ComputedTorqueGains,
    Controller,
    FTSMCGains,
    NFTSMCGains,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from .exceptions import InvalidParameter, UnreachableTarget
from .inverse_kinematics import JointTrajectory, solve_position_ik, track_circle
from .metrics import TrackingMetrics, tracking_metrics
from .model import PinocchioModel, RobotModel
from .planar_arm import END_EFFECTOR_FRAME
from .simulation import Disturbance, MeasurementNoise, SimulationResult, simulate
from .trajectory import Circle

#: Repository folder holding the generated URDF files.
URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"

#: The paper's controllers by command-line name (``--ctrl all``).
CONTROLLERS: dict[str, tuple[type[Controller], type]] = {
    "smc": (SMC, SMCGains),
    "ftsmc": (FTSMC, FTSMCGains),
    "ppsmc": (PPSMC, PPSMCGains),
}

#: Variants beyond the paper (docs/robustness.md), by command-line name.
VARIANTS: dict[str, tuple[type[Controller], type]] = {
    "nftsmc": (NFTSMC, NFTSMCGains),
    "rppsmc": (RobustPPSMC, RobustPPSMCGains),
    "ct": (ComputedTorque, ComputedTorqueGains),
}

#: Every controller by command-line name.
ALL_CONTROLLERS = {**CONTROLLERS, **VARIANTS}


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the controller.

    Attributes:
        urdf: URDF file of the robot.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        q0: Initial configuration, shape (nq,); None: at rest, offset by
            ``start_offset`` from the start of the reference (like the paper).
        v0: Initial velocity [rad/s], shape (nv,); None for zero.
        duration: Simulated time T in [s].
        dt: Control period Ts in [s].
        substeps: RK4 steps per control period.
        axes: Reported Cartesian axes: label -> world unit vector. The paper
            arm reports x = world x and y = world z.
        robot: Robot name (for reports).
        package_dirs: Folders where the URDF's ``package://`` meshes resolve.
        lock: Joints locked out of the model.
        posture: Configuration the IK starts from and its null-space posture
            term pulls toward; None: q0.
        start_offset: Offset [m] of the initial end-effector position from the
            reference's start, along the circle's (u, w) axes; the paper's
            start is (+0.05, -0.04) m from it.
        gain_defaults: Per-robot gain defaults as ``--set`` assignments.
        disturbance: Joint-torque disturbance spec (``none``, ``paper``, see
            :func:`toolkit.disturbances.parse_disturbance`).
        mass_scale: Plant link masses and inertias over the model's (1.2 =
            +20 %); the controller keeps the nominal model.
        payload: Point mass [kg] at the tracked frame, in the plant only.
        noise_q: Std of Gaussian noise on measured q [rad].
        noise_v: Std of Gaussian noise on measured q̇ [rad/s].
        seed: Seed of the measurement noise.
        torque_limit: Actuator limit(s) [N m]; empty for none (see saturate).
        saturate: 1 to saturate at the URDF effort limits when no
            torque_limit is given.
        friction_viscous: Viscous friction b [N m s/rad], plant only.
        friction_coulomb: Coulomb friction f_c [N m], plant only.
    """

    urdf: Path
    frame: str
    circle: Circle
    q0: tuple[float, ...] | None
    v0: tuple[float, ...] | None = None
    duration: float = 10.0
    dt: float = 1e-3
    substeps: int = 1
    axes: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"x": (1.0, 0.0, 0.0), "y": (0.0, 0.0, 1.0)}
    )
    robot: str = "planar_2dof"
    package_dirs: tuple[str, ...] = ()
    lock: tuple[str, ...] = ()
    posture: tuple[float, ...] | None = None
    start_offset: tuple[float, float] = (0.05, -0.04)
    gain_defaults: tuple[str, ...] = ()
    disturbance: str = "none"
    mass_scale: float = 1.0
    payload: float = 0.0
    noise_q: float = 0.0
    noise_v: float = 0.0
    seed: int = 0
    torque_limit: tuple[float, ...] = ()
    saturate: int = 0
    friction_viscous: float = 0.0
    friction_coulomb: float = 0.0

    def __post_init__(self):
        """Validate the timing."""
        for name in ("duration", "dt"):
            value = getattr(self, name)
            if not (
                isinstance(value, (int, float)) and math.isfinite(value) and value > 0
            ):
                raise InvalidParameter(f"{name} must be positive, got {value}")
        if (
            isinstance(self.substeps, bool)
            or int(self.substeps) != self.substeps
            or self.substeps < 1
        ):
            raise InvalidParameter(
                f"substeps must be a positive integer, got {self.substeps}"
            )
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise InvalidParameter(
                f"duration {self.duration} s is not a whole number of control "
                f"periods dt = {self.dt} s"
            )

    @property
    def times(self) -> np.ndarray:
        """Control instants t_k = k Ts, k = 0..N, shape (N + 1,)."""
        return np.arange(round(self.duration / self.dt) + 1) * self.dt

    @property
    def projection(self) -> np.ndarray:
        """Rows are the reported world axes, shape (m, 3)."""
        return np.array(list(self.axes.values()), dtype=float)


def paper_scenario() -> Scenario:
    """The paper's §4.1 scenario (see module docstring)."""
    return Scenario(
        urdf=URDF_DIR / "planar_2dof.urdf",
        frame=END_EFFECTOR_FRAME,
        circle=Circle(),
        q0=(math.pi / 3, -math.pi / 3),
        v0=(0.0, 0.0),
    )


@dataclass
class Run:
    """A simulated controller and its metrics (None if it diverged)."""

    result: SimulationResult
    metrics: TrackingMetrics | None


def load_robot(scenario: Scenario) -> PinocchioModel:
    """Load the scenario's robot and check its state vectors' dimensions."""
    model = PinocchioModel.from_urdf(
        scenario.urdf, scenario.package_dirs, scenario.lock
    )
    model.frame_id(scenario.frame)
    for name, size in (("q0", model.nq), ("v0", model.nv), ("posture", model.nq)):
        value = getattr(scenario, name)
        if value is not None and len(value) != size:
            raise InvalidParameter(
                f"scenario.{name} needs {size} values for {scenario.urdf.name}, "
                f"got {len(value)}"
            )
    return model


def _ik_start(model: RobotModel, scenario: Scenario) -> np.ndarray:
    start = scenario.posture if scenario.posture is not None else scenario.q0
    return model.neutral() if start is None else np.array(start, dtype=float)


def desired_trajectory(model: RobotModel, scenario: Scenario) -> JointTrajectory:
    """Joint reference from IK of the circle, started near the posture or q0."""
    return track_circle(
        model,
        scenario.frame,
        scenario.circle,
        scenario.times,
        _ik_start(model, scenario),
    )


def initial_state(
    model: RobotModel, scenario: Scenario, reference: JointTrajectory
) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): the scenario's, or at rest ``start_offset`` from p_d(0)."""
    v0 = np.zeros(model.nv) if scenario.v0 is None else np.array(scenario.v0)
    if scenario.q0 is not None:
        return np.array(scenario.q0, dtype=float), v0
    circle = scenario.circle
    du, dw = scenario.start_offset
    target = circle.position(0.0) + du * circle.axis_u + dw * circle.axis_w
    try:
        q0 = solve_position_ik(model, scenario.frame, target, reference.q[0])
    except UnreachableTarget as err:
        raise UnreachableTarget(f"initial configuration: {err}") from None
    return q0, v0


def make_controller(name: str, model: RobotModel, gains=None) -> Controller:
    """Controller by name ('smc', 'ftsmc', 'ppsmc'), paper gains by default."""
    cls, gains_cls = ALL_CONTROLLERS[name]
    return cls(model, gains if gains is not None else gains_cls())


def run(
    model: RobotModel,
    controller: Controller,
    scenario: Scenario,
    reference: JointTrajectory,
    disturbance: Disturbance | None = None,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    conditions: Conditions | None = None,
) -> Run:
    """Simulate one controller and evaluate it (metrics None if diverged).

    The initial state is (q0, v0) when given, else :func:`initial_state`.
    ``conditions`` (see :func:`run_conditions`) give the plant and its
    disturbance, saturation and noise; ``disturbance`` alone is a shortcut.
    """
    if q0 is None or v0 is None:
        q0, v0 = initial_state(model, scenario, reference)
    plant, limit, noise = model, None, None
    if conditions is not None:
        plant, limit, noise = (
            conditions.plant,
            conditions.torque_limit,
            conditions.noise,
        )
        disturbance = disturbance or conditions.disturbance
    result = simulate(
        plant,
        controller,
        reference,
        q0,
        v0,
        substeps=scenario.substeps,
        disturbance=disturbance,
        torque_limit=limit,
        noise=noise,
    )
    metrics = None
    if not result.diverged:
        cartesian = (result.ee_position - result.ee_desired) @ scenario.projection.T
        joint = np.array(
            [controller.error(q, qd) for q, qd in zip(result.q, result.q_d)]
        )
        metrics = tracking_metrics(
            result.t, cartesian, list(scenario.axes), joint, result.tau, result.bound
        )
    return Run(result, metrics)


#: Reported axes of a 3-D arm.
SPATIAL_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _reduced_configuration(model: PinocchioModel, q_full) -> np.ndarray | None:
    """Map a configuration of the full URDF model onto the (reduced) model."""
    full = model._full_model
    if q_full is None or len(q_full) != full.nq:
        return None
    q = model.neutral()
    for j in range(1, model.model.njoints):
        name = model.model.names[j]
        jf = full.getJointId(name)
        src, dst = full.joints[jf], model.model.joints[j]
        q[dst.idx_q : dst.idx_q + dst.nq] = q_full[src.idx_q : src.idx_q + src.nq]
    return q


def _start_posture(model: PinocchioModel, frame: str, candidates) -> np.ndarray:
    """First candidate inside the joint limits and away from singularities."""
    rng = np.random.default_rng(0)
    bounded = model.bounded_coordinates
    lower, upper = model.lower_limits, model.upper_limits
    generic = 0
    for _ in range(5):
        q = model.integrate(model.neutral(), rng.uniform(-1.0, 1.0, model.nv))
        sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
        generic = max(generic, int(np.sum(sigma > 1e-3)))
    for q in candidates:
        if q is None or len(q) != model.nq:
            continue
        q = np.asarray(q, dtype=float)
        if not np.all(np.isfinite(q)):
            continue
        outside = (q < lower - 1e-9) | (q > upper + 1e-9)
        if np.any(outside & bounded):
            continue
        sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
        if generic and sigma[generic - 1] >= 0.02:
            return q
    # Fall back on the best-conditioned of random postures within the limits.
    best, best_sigma = None, 0.0
    for _ in range(300):
        q = model.integrate(model.neutral(), rng.uniform(-np.pi, np.pi, model.nv))
        inner = lower + (upper - lower) * rng.uniform(0.2, 0.8, model.nq)
        q = np.where(bounded, inner, q)  # keep clear of the limits
        sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
        if generic and sigma[generic - 1] > best_sigma:
            best, best_sigma = q, sigma[generic - 1]
    if best is not None and best_sigma >= 0.02:
        return best
    raise InvalidParameter(
        f"no usable start posture for frame '{frame}' (preset, SRDF and neutral "
        "are outside the joint limits or near a singularity); give one with "
        "--set scenario.posture=q1,q2,..."
    )


def robot_scenario(
    robot: str = "planar_2dof",
    frame: str | None = None,
    lock: tuple[str, ...] | None = None,
    package_dirs: tuple[str, ...] = (),
    radius: float = 0.1,
    frequency: float = 0.1,
) -> Scenario:
    """The circle-tracking scenario for any arm.

    ``planar_2dof`` is :func:`paper_scenario`. For another arm the circle
    (0.1 Hz and, unless the arm is small, radius 0.1 m, like the paper's) is
    centred on the tracked frame's position at the start posture (preset,
    SRDF reference posture, or neutral: the first inside the limits and away
    from singularities). It lies in the vertical plane facing the base, or in
    the arm's plane of motion for a planar arm. The arm starts at rest at the
    paper's offset (+0.5 r, -0.4 r along the circle's axes) from its start.

    Raises:
        URDFLoadError: unknown robot, unusable URDF, branching tree.
        FrameNotFound: unknown frame, listing the frames that exist.
        InvalidParameter: no usable start posture.
    """
    from .robots import PLANAR_2DOF, horizontal_axes, resolve_robot

    source = resolve_robot(robot, frame, lock, package_dirs)
    if robot == PLANAR_2DOF:
        return dataclasses.replace(paper_scenario(), frame=source.frame)
    model = PinocchioModel.from_urdf(source.urdf, source.package_dirs, source.lock)
    model.frame_id(source.frame)
    posture = _start_posture(
        model,
        source.frame,
        [
            source.posture,
            _reduced_configuration(model, source.srdf_posture),
            model.neutral(),
        ],
    )
    center = model.frame_position(posture, source.frame)
    pin.forwardKinematics(model.model, model.data, posture)
    base = model.data.oMi[1].translation
    radius = min(radius, 0.3 * float(np.linalg.norm(center - base)))
    u_jac, sigma, _ = np.linalg.svd(model.frame_jacobian(posture, source.frame))
    circle = Circle(center=center, radius=radius, frequency=frequency)
    if np.sum(sigma > 1e-3) == 2:  # planar arm: the circle in its motion plane
        circle = circle.with_normal(u_jac[:, 2])
    else:
        u, w, _ = horizontal_axes(center - base)
        circle = dataclasses.replace(circle, axis_u=u, axis_w=w)
    return Scenario(
        urdf=source.urdf,
        frame=source.frame,
        circle=circle,
        q0=None,
        axes=dict(SPATIAL_AXES),
        robot=source.name,
        package_dirs=source.package_dirs,
        lock=source.lock,
        posture=tuple(posture.tolist()),
        start_offset=(0.5 * radius, -0.4 * radius),
        gain_defaults=source.gains,
    )


#: Scenario fields describing the robustness conditions (all off by default).
CONDITION_FIELDS = (
    "disturbance",
    "mass_scale",
    "payload",
    "noise_q",
    "noise_v",
    "seed",
    "torque_limit",
    "saturate",
    "friction_viscous",
    "friction_coulomb",
)


@dataclass
class Conditions:
    """What the plant does differently from the nominal model, for simulate()."""

    plant: RobotModel
    disturbance: Disturbance | None
    torque_limit: np.ndarray | None
    noise: MeasurementNoise | None


def run_conditions(model: PinocchioModel, scenario: Scenario, q0) -> Conditions:
    """Plant, disturbance, saturation and noise of a scenario (all off by default).

    The ``paper`` disturbance is scaled per joint so that another arm feels
    the paper arm's acceleration-level disturbance
    (:func:`toolkit.disturbances.paper_scale`).

    Raises:
        InvalidParameter: for a bad spec or value.
    """
    from .disturbances import paper_scale, parse_disturbance
    from .plant import Friction, FrictionPlant, mismatched_model

    plant = model
    if scenario.mass_scale != 1.0 or scenario.payload != 0.0:
        plant = mismatched_model(
            model, scenario.mass_scale, scenario.payload, scenario.frame
        )
    if scenario.friction_viscous or scenario.friction_coulomb:
        plant = FrictionPlant(
            plant, Friction(scenario.friction_viscous, scenario.friction_coulomb)
        )
    scale = None
    if scenario.disturbance == "paper" and scenario.robot != "planar_2dof":
        paper = paper_scenario()
        paper_model = load_robot(paper)
        scale = paper_scale(model, q0, paper_model, np.array(paper.q0))
    disturbance = parse_disturbance(scenario.disturbance, model.nv, scale)
    limit = None
    if len(scenario.torque_limit):
        limit = np.broadcast_to(np.array(scenario.torque_limit, float), (model.nv,))
        if np.any(limit <= 0):
            raise InvalidParameter(
                f"torque_limit must be positive, got {list(scenario.torque_limit)}"
            )
    elif scenario.saturate:
        limit = model.effort_limits
    noise = None
    if scenario.noise_q or scenario.noise_v:
        noise = MeasurementNoise(scenario.noise_q, scenario.noise_v, scenario.seed)
    return Conditions(plant, disturbance, limit, noise)
