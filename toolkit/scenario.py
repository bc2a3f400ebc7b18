"""The circle-tracking scenario: robot, reference, initial state, timing.

:func:`paper_scenario` is the paper's §4.1 experiment: the Table 1 arm from
``urdf/planar_2dof.urdf``, the eq. (66) circle, q(0) = (π/3, -π/3),
q̇(0) = 0, 10 s (one lap) at a 1 ms control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .controllers import FTSMC, PPSMC, SMC, Controller, FTSMCGains, PPSMCGains, SMCGains
from .exceptions import InvalidParameter
from .inverse_kinematics import JointTrajectory, track_circle
from .metrics import TrackingMetrics, tracking_metrics
from .model import PinocchioModel, RobotModel
from .planar_arm import END_EFFECTOR_FRAME
from .simulation import Disturbance, SimulationResult, simulate
from .trajectory import Circle

#: Repository folder holding the generated URDF files.
URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"

#: Controller classes and gains types by command-line name.
CONTROLLERS: dict[str, tuple[type[Controller], type]] = {
    "smc": (SMC, SMCGains),
    "ftsmc": (FTSMC, FTSMCGains),
    "ppsmc": (PPSMC, PPSMCGains),
}


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the controller.

    Attributes:
        urdf: URDF file of the robot.
        frame: Name of the tracked frame.
        circle: Cartesian reference.
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity [rad/s], shape (nv,).
        duration: Simulated time T in [s].
        dt: Control period Ts in [s].
        substeps: RK4 steps per control period.
        axes: Reported Cartesian axes: label -> world unit vector. The paper
            arm reports x = world x and y = world z.
    """

    urdf: Path
    frame: str
    circle: Circle
    q0: tuple[float, ...]
    v0: tuple[float, ...]
    duration: float = 10.0
    dt: float = 1e-3
    substeps: int = 1
    axes: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"x": (1.0, 0.0, 0.0), "y": (0.0, 0.0, 1.0)}
    )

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
    """Load the scenario's robot and check its initial state's dimensions."""
    model = PinocchioModel.from_urdf(scenario.urdf)
    model.frame_id(scenario.frame)
    for name, size in (("q0", model.nq), ("v0", model.nv)):
        if len(getattr(scenario, name)) != size:
            raise InvalidParameter(
                f"scenario.{name} needs {size} values for {scenario.urdf.name}, "
                f"got {len(getattr(scenario, name))}"
            )
    return model


def desired_trajectory(model: RobotModel, scenario: Scenario) -> JointTrajectory:
    """Joint reference from IK of the circle, started near q0."""
    return track_circle(
        model, scenario.frame, scenario.circle, scenario.times, scenario.q0
    )


def make_controller(name: str, model: RobotModel, gains=None) -> Controller:
    """Controller by name ('smc', 'ftsmc', 'ppsmc'), paper gains by default."""
    cls, gains_cls = CONTROLLERS[name]
    return cls(model, gains if gains is not None else gains_cls())


def run(
    model: RobotModel,
    controller: Controller,
    scenario: Scenario,
    reference: JointTrajectory,
    disturbance: Disturbance | None = None,
) -> Run:
    """Simulate one controller and evaluate it (metrics None if diverged)."""
    result = simulate(
        model,
        controller,
        reference,
        np.array(scenario.q0),
        np.array(scenario.v0),
        substeps=scenario.substeps,
        disturbance=disturbance,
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
