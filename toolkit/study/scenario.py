"""A scenario: which robot, which path, which time grid, start and conditions.

:func:`paper_scenario` is the paper's §4.1 experiment: the Table 1 arm (the
generated ``planar_2dof.urdf``), the eq. (66) circle, q(0) = (π/3, -π/3),
q̇(0) = 0, 10 s (one lap) at a 1 ms control period. :func:`robot_scenario`
builds the same experiment for any fixed-base arm.
"""

from __future__ import annotations

import dataclasses
import functools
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
from ..robot.source import (
    PLANAR_2DOF,
    RobotSource,
    load_robot,
    resolve_robot,
    srdf_posture,
)
from ..sim.conditions import Conditions
from ..sim.sensing import Sensing
from ..task.ik.grid import ORIENTATION_MODES
from ..task.paths.base import CartesianPath
from ..task.paths.circle import Circle
from ..task.paths.joints import JointPath
from ..task.paths.placement import (
    Placement,
    paper_placement,
    placed_from,
    placement,
    placement_for,
)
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


#: Loaded models kept by :func:`robot_model` (LRU).
MODEL_CACHE_SIZE = 8


def robot_model(source: RobotSource) -> PinocchioModel:
    """The model of a robot source, its URDF parsed once per version of the file.

    The scenario's placement, the command line's path options and
    :func:`~toolkit.study.prepare` share it: a run parses its URDF once. A
    file changed on disk (size or modification time) is parsed again.

    Raises:
        URDFLoadError, FrameNotFound: as :func:`~toolkit.robot.load_robot`.
    """
    try:
        stat = source.urdf.stat()
    except OSError:  # load_robot says what is wrong with the file
        return load_robot(source)
    model = _cached_model(source, stat.st_size, stat.st_mtime_ns)
    model.frame_id(source.frame)
    return model


@functools.lru_cache(maxsize=MODEL_CACHE_SIZE)
def _cached_model(source: RobotSource, size: int, mtime_ns: int) -> PinocchioModel:
    return PinocchioModel.from_urdf(source.urdf, source.package_dirs, source.lock)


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
            along the plane of the scenario's placement (where the arm's
            paths go); the paper's start is (+0.05, -0.04) m from it.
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
        gain = self.gain
        number = isinstance(
            gain, (int, float, np.integer, np.floating)
        ) and not isinstance(gain, (bool, np.bool_))
        if not (number and math.isfinite(gain) and gain > 0):
            raise InvalidParameter(f"observer gain must be positive, got {self.gain}")


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs besides the controller.

    Attributes:
        robot: Where the robot comes from (URDF, tracked frame, locks).
        path: What the frame tracks: a Cartesian path in the robot's base
            frame (default: the paper's circle, eq. (66); :func:`robot_scenario`
            places it for the arm) or a :class:`~toolkit.task.JointPath` (no
            IK).
        timing: Duration, control period, RK4 substeps.
        start: Initial state (or how to find it) and IK posture.
        axes: Reported Cartesian axes: label -> world unit vector. The paper
            arm reports x = world x and y = world z.
        conditions: Disturbance, mismatch, noise, saturation, friction.
        gains: Gains by controller name, used instead of a controller's own
            defaults (per-robot defaults, then the user's changes).
        observer: The observer of laws named ``<law>+dob`` (its gain).
        placement: Where the built-in paths go for this arm (start, plane,
            size, lap rate: :class:`~toolkit.task.paths.placement.Placement`)
            when the path is not a circle (a circle is its own placement,
            :attr:`path_placement`); the plane the start offset is along for
            a path without one.
        orientation: ``"free"`` (position only), ``"hold"`` (the frame's
            orientation at the start posture), ``"path"`` (the path's own)
            or a fixed roll-pitch-yaw (3,) [rad]; not ``"free"`` needs an
            arm with at least 6 joints.
        sensing: Where the controller's velocity comes from: the plant's
            (``exact``, the default) or an estimator fed the measured q
            (``levant``, ``fd``; see :mod:`toolkit.sim.sensing`).
    """

    robot: RobotSource
    path: CartesianPath | JointPath = field(default_factory=Circle)
    timing: Timing = field(default_factory=Timing)
    start: Start = field(default_factory=Start)
    axes: Mapping[str, tuple[float, float, float]] = field(
        default_factory=lambda: dict(PLANAR_AXES)
    )
    conditions: Conditions = field(default_factory=Conditions)
    gains: Mapping[str, Gains] = field(default_factory=dict)
    observer: Observer = field(default_factory=Observer)
    placement: Placement = field(default_factory=paper_placement)
    orientation: str | tuple[float, float, float] = "free"
    sensing: Sensing = field(default_factory=Sensing)

    def __post_init__(self):
        """Freeze the mappings; check the path, the orientation, the sensing."""
        if not isinstance(self.sensing, Sensing):
            raise InvalidParameter(f"sensing must be a Sensing, got {self.sensing!r}")
        object.__setattr__(self, "axes", MappingProxyType(dict(self.axes)))
        if not isinstance(self.gains, Mapping) or not all(
            isinstance(name, str) for name in self.gains
        ):
            raise InvalidParameter(
                f"gains must map controller names to gains, got {self.gains!r}"
            )
        object.__setattr__(self, "gains", MappingProxyType(dict(self.gains)))
        object.__setattr__(self, "orientation", _orientation(self.orientation))
        if not isinstance(self.placement, Placement):
            raise InvalidParameter(
                f"placement must be a Placement, got {self.placement!r}"
            )
        if not isinstance(self.path, (CartesianPath, JointPath)):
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
        """What is tracked: ``path`` (the name of earlier releases)."""
        return self.path

    @property
    def path_placement(self) -> Placement:
        """Where the built-in paths go: the circle's own, else ``placement``."""
        return placement_for(self.path, self.placement)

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
            and self.orientation == "free"
            and values_equal(self.path, paper.path)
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
    """The scenario tracking ``path`` (None: the circle placed for the arm).

    A start given as q0 belongs to the path it was given for (the paper's q0
    is 0.05, -0.04 m off the circle's start): with another path the arm
    starts at rest, ``start_offset`` from the path's start, and q0 becomes
    the posture the IK starts from. Set ``scenario.q0`` afterwards to start
    elsewhere. The placement is kept where the current path puts it
    (:attr:`Scenario.path_placement`), so a path placed later goes there too.
    """
    where = scenario.path_placement
    if path is None:
        path = placed_from(scenario.path, where, Circle.kind)
    start = scenario.start
    if start.q0 is not None and not values_equal(path, scenario.path):
        posture = start.posture if start.posture is not None else start.q0
        start = dataclasses.replace(start, q0=None, v0=None, posture=posture)
    return dataclasses.replace(scenario, path=path, start=start, placement=where)


def paper_scenario() -> Scenario:
    """The paper's §4.1 scenario (see module docstring)."""
    return Scenario(
        robot=resolve_robot(PLANAR_2DOF),
        path=Circle(),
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
        return Scenario(source, paper.path, paper.timing, paper.start)
    model = robot_model(source)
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
    where = placement(model, source.frame, posture, radius, frequency)
    return Scenario(
        robot=source,
        path=Circle.placed(where),
        start=Start(
            posture=tuple(posture.tolist()),
            start_offset=(0.5 * where.size, -0.4 * where.size),
        ),
        axes=SPATIAL_AXES,
        gains=gain_presets(source.name),
        placement=where,
    )
