"""A scenario: which robot, which path, which time grid, start and conditions.

:func:`paper_scenario` is the paper's §4.1 experiment: the Table 1 arm (the
generated ``planar_2dof.urdf``), the eq. (66) circle, q(0) = (π/3, -π/3),
q̇(0) = 0, 10 s (one lap) at a 1 ms control period. :func:`robot_scenario`
builds the same experiment for any fixed-base arm.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..control.gains import Gains
from ..control.observer import SUFFIX, observed_gains
from ..control.presets import GAIN_PRESETS, gain_presets  # noqa: F401
from ..control.registry import controller_class
from ..exceptions import InvalidParameter
from ..robot.model import PinocchioModel
from ..robot.posture import start_posture
from ..robot.presets import PRESETS
from ..robot.source import PLANAR_2DOF, RobotSource, resolve_robot, srdf_posture
from ..sim.conditions import Conditions
from ..sim.sensing import Sensing
from ..task.circle import Circle
from ..task.inverse_kinematics import ORIENTATION_MODES
from ..task.joint_path import JointPath
from ..task.path import CartesianPath
from ..task.placement import place_circle
from ..task.timing import Timing
from ..values import values_equal

#: Reported axes of the planar arm: the paper's X is world x, its Y world z.
PLANAR_AXES: Mapping[str, tuple[float, float, float]] = MappingProxyType(
    {"x": (1.0, 0.0, 0.0), "y": (0.0, 0.0, 1.0)}
)
#: Reported axes of a 3-D arm.
SPATIAL_AXES: Mapping[str, tuple[float, float, float]] = MappingProxyType(
    {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
)


def _optional_vector(value, name: str) -> tuple[float, ...] | None:
    if value is None:
        return None
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be numbers, got {value!r}") from None
    if array.size == 0 or not np.all(np.isfinite(array)):
        raise InvalidParameter(f"{name} must be finite numbers, got {array.tolist()}")
    return tuple(array.tolist())


@dataclass(frozen=True)
class Start:
    """How a run starts.

    Attributes:
        q0: Initial configuration, shape (nq,); None: at rest, offset by
            ``start_offset`` from the start of the reference (like the paper).
        v0: Initial velocity [rad/s], shape (nv,); None for zero.
        posture: Configuration the IK starts from and its null-space posture
            term pulls toward; None: q0 (or neutral).
        start_offset: Offset [m] of the initial end-effector position from the
            reference's start p(0) (used when q0 is None) along the path's
            plane axes (u, w) when it has them (circle, lemniscate), else
            along the scenario circle's, the plane the arm's preset places
            it in; the paper's start is (+0.05, -0.04) m from it.
    """

    q0: tuple[float, ...] | None = None
    v0: tuple[float, ...] | None = None
    posture: tuple[float, ...] | None = None
    start_offset: tuple[float, float] = (0.05, -0.04)

    def __post_init__(self):
        """Validate: finite numbers; two offsets."""
        for name in ("q0", "v0", "posture"):
            object.__setattr__(self, name, _optional_vector(getattr(self, name), name))
        offset = _optional_vector(self.start_offset, "start_offset")
        if offset is None or len(offset) != 2:
            raise InvalidParameter(
                f"start_offset must be 2 finite numbers (u, w) [m], got "
                f"{self.start_offset}"
            )
        object.__setattr__(self, "start_offset", offset)


@dataclass(frozen=True)
class Observer:
    """The disturbance observer of laws run as ``<law>+dob``.

    Attributes:
        gain: Observer gain L [1/s]: a constant disturbance's estimate
            converges with time constant 1/L (:mod:`toolkit.control.observer`);
            L Ts < 1 is enforced (stable below 2; below 1 the estimate
            does not alternate each period).
    """

    gain: float = 20.0

    def __post_init__(self):
        """Require a positive finite gain."""
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise InvalidParameter(f"observer gain must be positive, got {self.gain}")


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the controller.

    Attributes:
        robot: Where the robot comes from (URDF, tracked frame, locks).
        circle: The paper's Cartesian reference, placed for the arm; tracked
            when ``path`` is None.
        timing: Duration, control period, RK4 substeps.
        start: Initial state (or how to find it) and IK posture.
        axes: Reported Cartesian axes: label -> world unit vector. The paper
            arm reports x = world x and y = world z.
        conditions: Disturbance, mismatch, noise, saturation, friction.
        gains: Gains by controller name, used instead of a controller's own
            defaults (per-robot defaults, then the user's changes).
        observer: The observer of laws named ``<law>+dob`` (its gain).
        path: Another reference: a Cartesian path in the robot's base frame
            or a :class:`~toolkit.task.JointPath` (no IK); None tracks
            ``circle``.
        orientation: ``"free"`` (position only), ``"hold"`` (the frame's
            orientation at the start posture), ``"path"`` (the path's own)
            or a fixed roll-pitch-yaw (3,) [rad]; not ``"free"`` needs an
            arm with at least 6 joints.
        sensing: Where the controller's velocity comes from: the plant's
            (``exact``, the default) or an estimator fed the measured q
            (``levant``, ``fd``; see :mod:`toolkit.sim.sensing`).
    """

    robot: RobotSource
    circle: Circle
    timing: Timing = field(default_factory=Timing)
    start: Start = field(default_factory=Start)
    axes: Mapping[str, tuple[float, float, float]] = field(
        default_factory=lambda: dict(PLANAR_AXES)
    )
    conditions: Conditions = field(default_factory=Conditions)
    gains: Mapping[str, Gains] = field(default_factory=dict)
    observer: Observer = field(default_factory=Observer)
    path: CartesianPath | JointPath | None = None
    orientation: str | tuple[float, float, float] = "free"
    sensing: Sensing = field(default_factory=Sensing)

    def __post_init__(self):
        """Freeze the mappings; check the path, the orientation, the sensing."""
        if not isinstance(self.sensing, Sensing):
            raise InvalidParameter(f"sensing must be a Sensing, got {self.sensing!r}")
        object.__setattr__(self, "axes", MappingProxyType(dict(self.axes)))
        object.__setattr__(self, "gains", MappingProxyType(dict(self.gains)))
        object.__setattr__(self, "orientation", _orientation(self.orientation))
        if self.path is not None and not isinstance(
            self.path, (CartesianPath, JointPath)
        ):
            raise InvalidParameter(
                f"path must be a Cartesian path or a JointPath, got {self.path!r}"
            )
        if isinstance(self.path, JointPath) and self.orientation != "free":
            raise InvalidParameter(
                "a joint path has no Cartesian orientation to track; use "
                "orientation 'free'",
                fix=("orientation", "free"),
            )

    @property
    def reference_path(self) -> CartesianPath | JointPath:
        """What is tracked: ``path``, or the circle when it is None."""
        return self.circle if self.path is None else self.path

    @property
    def tracks_orientation(self) -> bool:
        """Whether the frame's orientation is tracked (not ``"free"``)."""
        return self.orientation != "free"

    @property
    def projection(self) -> np.ndarray:
        """Rows are the reported world axes, shape (m, 3)."""
        return np.array(list(self.axes.values()), dtype=float)

    def gains_for(self, name: str) -> Gains:
        """The gains a controller runs with: the scenario's, else its defaults."""
        cls = controller_class(name)
        if cls.name.endswith(SUFFIX):  # the law's gains plus the observer's
            gain = self.observer.gain
            if not gain * self.timing.dt < 1.0:
                raise InvalidParameter(
                    f"observer.gain = {gain:g} 1/s is too high for Ts = "
                    f"{self.timing.dt:g} s (L Ts must be < 1); use observer.gain < "
                    f"{1.0 / self.timing.dt:g}"
                )
            law = cls.name.removesuffix(SUFFIX)
            return observed_gains(controller_class(law), self.gains_for(law), gain)
        gains = self.gains.get(name) or self.gains.get(cls.name)
        return gains if gains is not None else cls.gains_type()

    @property
    def is_paper(self) -> bool:
        """True for the paper's scenario (robot, circle, timing, start, gains)."""
        paper = paper_scenario()
        return (
            self.robot.name == PLANAR_2DOF
            and self.robot.lock == ()
            and self.path is None
            and self.orientation == "free"
            and values_equal(self.circle, paper.circle)
            and self.timing == paper.timing
            and self.start == paper.start
            and values_equal(self.conditions, paper.conditions)
            and self.sensing.exact
            and all(values_equal(g, type(g)()) for g in self.gains.values())
        )


def _orientation(value: object) -> str | tuple[float, float, float]:
    """``value`` as a mode of :data:`ORIENTATION_MODES` or 3 finite angles."""
    if isinstance(value, str):
        if value not in ORIENTATION_MODES:
            raise InvalidParameter(
                f"orientation must be one of {', '.join(ORIENTATION_MODES)} or "
                f"roll, pitch, yaw in rad, got {value!r}"
            )
        return value
    rpy = _optional_vector(value, "orientation")
    if rpy is None or len(rpy) != 3:
        raise InvalidParameter(
            "orientation as roll, pitch, yaw needs 3 finite angles in rad, got "
            f"{value!r}"
        )
    return (rpy[0], rpy[1], rpy[2])


def with_path(scenario: Scenario, path: CartesianPath | JointPath | None) -> Scenario:
    """The scenario tracking ``path`` (None: its circle), started for that path.

    A start given as q0 belongs to the circle (the paper's q0 is 0.05, -0.04
    m off the circle's start): with another path the arm starts at rest,
    ``start_offset`` from the path's start, and q0 becomes the posture the
    IK starts from. Set ``scenario.q0`` afterwards to start elsewhere.
    """
    start = scenario.start
    if path is not None and start.q0 is not None:
        posture = start.posture if start.posture is not None else start.q0
        start = dataclasses.replace(start, q0=None, v0=None, posture=posture)
    return dataclasses.replace(scenario, path=path, start=start)


def paper_scenario() -> Scenario:
    """The paper's §4.1 scenario (see module docstring)."""
    return Scenario(
        robot=resolve_robot(PLANAR_2DOF),
        circle=Circle(),
        start=Start(q0=(math.pi / 3, -math.pi / 3), v0=(0.0, 0.0)),
    )


def robot_scenario(
    robot: str = PLANAR_2DOF,
    frame: str | None = None,
    lock: tuple[str, ...] | None = None,
    package_dirs: tuple[str, ...] = (),
    radius: float = 0.1,
    frequency: float = 0.1,
) -> Scenario:
    """The circle-tracking scenario for any arm.

    ``planar_2dof`` is :func:`paper_scenario` (with the frame, locks and mesh
    folders given). For another arm the circle (0.1 Hz and, unless the arm is
    small, radius 0.1 m, like the paper's) is centred on the tracked frame's
    position at the start posture (preset, SRDF reference posture, or
    neutral: the first inside the limits and away from singularities). It
    lies in the vertical plane facing the base, or in the arm's plane of
    motion for a planar arm. The arm starts at rest at the paper's offset
    (+0.5 r, -0.4 r along the circle's axes) from its start.

    Raises:
        URDFLoadError: unknown robot, unusable URDF, branching tree.
        FrameNotFound: unknown frame, listing the frames that exist.
        InvalidParameter: no usable start posture.
    """
    source = resolve_robot(robot, frame, lock, package_dirs)
    if robot == PLANAR_2DOF:
        paper = paper_scenario()
        return Scenario(source, paper.circle, paper.timing, paper.start)
    model = PinocchioModel.from_urdf(source.urdf, source.package_dirs, source.lock)
    model.frame_id(source.frame)
    preset = PRESETS.get(source.name)
    posture = start_posture(
        model,
        source.frame,
        [
            preset.posture if preset else None,
            model.reduce_configuration(srdf_posture(source.name, source.urdf)),
            model.neutral(),
        ],
    )
    circle = place_circle(model, source.frame, posture, radius, frequency)
    return Scenario(
        robot=source,
        circle=circle,
        start=Start(
            posture=tuple(posture.tolist()),
            start_offset=(0.5 * circle.radius, -0.4 * circle.radius),
        ),
        axes=SPATIAL_AXES,
        gains=gain_presets(source.name),
    )
