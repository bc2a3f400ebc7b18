"""What the simulator integrates: the batched plant protocol and the Pinocchio plant.

A :class:`Plant` holds the true state of B runs and advances them over one
control period with the torque held (zero-order hold): states are (B, nq) and
(B, nv) arrays. A plant of one run also takes plain (nq,), (nv,) vectors,
which is what a loop of your own passes (docs/own_loop.md).

:class:`PinocchioPlant` integrates M q̈ + C q̇ + G = τ + d(t) - τ_f(q̇) with
classical RK4: one run on Pinocchio's serial ``aba``, B runs on one
``abaInParallel`` call per RK4 stage (one per distinct plant model when the
runs' models differ, e.g. a mass mismatch), both giving the same numbers.
Another simulator (MuJoCo, hardware-in-the-loop) is the plant of the same
closed loop by implementing the protocol.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from ..exceptions import (
    DimensionMismatch,
    InvalidParameter,
    adopt_old_name,
    renamed_method,
    warn_renamed,
)
from ..robot.batch import batch_forward_dynamics
from ..robot.model import RobotModel
from ..task.timing import check_substeps
from .conditions import PlantConditions
from .disturbances import Disturbance, Sinusoid
from .friction import Friction
from .integrators import Dynamics, StepFunction, rk4_step, vector_space_rk4


@runtime_checkable
class Plant(Protocol):
    """A simulated (or real) robot, B runs of it, driven by joint torques.

    Configurations have shape (B, nq), velocities and torques (B, nv), in
    the same joint order as the controller's :class:`~toolkit.robot.RobotModel`;
    a plant of one run also takes (nq,), (nv,) and then returns that shape.
    """

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""

    @property
    def nv(self) -> int:
        """Dimension of the velocity (and torque) vector."""

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Set the state to (q, v) [rad, rad/s], (B, nq) and (B, nv)."""

    def step(
        self, t: float, tau: npt.ArrayLike, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Check ``tau`` and ``dt`` (:func:`checked_step`), then :meth:`step_unchecked`.

        What a loop of your own calls; :class:`CheckedStep` implements it.

        Raises:
            DimensionMismatch: a torque of another shape (a scalar is refused).
            InvalidParameter: a non-finite torque, or dt not > 0.
        """

    def step_unchecked(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step from t to t + dt [s] with ``tau`` (B, nv) [N m] held, unchecked.

        The caller has checked ``tau`` (finite, the state's shape) and dt
        (> 0), as :func:`~toolkit.sim.loop.closed_loop` does. (A plant
        written for the last release names it ``advance``: the loop still
        runs it, see :func:`unchecked_step`.)

        Returns:
            (q, v) at t + dt, shapes (B, nq) and (B, nv).
        """


#: A plant's unchecked step: step(t, tau, dt) -> (q, v).
StepCall = Callable[[float, np.ndarray, float], tuple[np.ndarray, np.ndarray]]


class CheckedStep:
    """The checked public ``step`` of a plant, over its ``step_unchecked``.

    A plant class inherits it and implements ``step_unchecked`` and
    ``torque_shape`` (the shape its torques must have after ``reset``).
    ``advance``, the unchecked step's old name, still works for one release:
    a subclass that overrides it is run through it (a DeprecationWarning at
    its definition), and calling it warns.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Take a subclass's ``advance`` (the old name) as its ``step_unchecked``."""
        super().__init_subclass__(**kwargs)
        adopt_old_name(cls, "advance", "step_unchecked")

    @property
    def torque_shape(self) -> tuple[int, ...]:
        """Shape of the torque :meth:`step` takes after the last reset."""
        raise NotImplementedError

    def step_unchecked(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step over [t, t + dt] [s] with ``tau`` held (the plant's own)."""
        raise NotImplementedError

    #: The old name of :meth:`step_unchecked` (DeprecationWarning).
    advance = renamed_method(step_unchecked, "advance", "step_unchecked")

    def step(
        self, t: float, tau: npt.ArrayLike, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step over [t, t + dt] [s] with ``tau`` [N m] held, after checks.

        Raises:
            DimensionMismatch: a torque of another shape than the state's
                (a scalar is refused, not applied to every joint).
            InvalidParameter: a non-finite torque, or dt not > 0.
        """
        return self.step_unchecked(t, checked_step(tau, dt, self.torque_shape), dt)


def unchecked_step(plant: Plant) -> StepCall:
    """The plant's unchecked step, for a loop that checks the torque itself.

    ``plant.step_unchecked``; for a plant of one's own written for the last
    release, which names it ``advance``, that method (with a
    DeprecationWarning).
    """
    step = getattr(plant, "step_unchecked", None)
    if step is not None:
        return step
    old = getattr(plant, "advance", None)
    if old is None:
        raise InvalidParameter(
            f"{type(plant).__name__} is not a Plant: it has no step_unchecked",
            fix=("plant", "a class with reset, step and step_unchecked"),
        )
    warn_renamed(f"{type(plant).__name__}.advance", "step_unchecked", 5)
    return old


def checked_step(tau: npt.ArrayLike, dt: float, shape: tuple[int, ...]) -> np.ndarray:
    """A plant step's torque as an array, after checking it and the period.

    For every :class:`Plant`: ``tau`` must have exactly ``shape`` (a scalar
    is refused, not broadcast) and be finite; ``dt`` [s] must be finite and
    positive. Lists are converted.

    Raises:
        DimensionMismatch: a torque of another shape.
        InvalidParameter: a non-finite torque, or a period that is not > 0.
    """
    if type(tau) is not np.ndarray:
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"tau must be an array of torques [N m], got {tau!r:.60}",
                fix=("tau", f"an array of shape {shape}"),
            ) from None
    if tau.shape != shape:
        raise DimensionMismatch(
            f"tau has shape {tau.shape}; this plant needs {shape} (a scalar "
            "is not applied to every joint)",
            fix=("tau", f"an array of shape {shape}"),
        )
    try:
        finite = math.isfinite(np.vdot(tau, tau))
        period = 0.0 < dt < math.inf
    except (TypeError, ValueError):
        finite = period = False
    if not finite and not np.isfinite(np.asarray(tau, dtype=float)).all():
        raise InvalidParameter(
            f"tau is not finite: {tau.tolist()}", fix=("tau", "finite torques")
        )
    if not period:
        raise InvalidParameter(
            f"the step's dt must be a finite time > 0 s, got {dt!r}",
            fix=("dt", "0.001"),
        )
    return tau


def checked_state(
    q: npt.ArrayLike, v: npt.ArrayLike, shapes: Sequence[tuple[int, ...]], need: str
) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) of a plant's ``reset`` as float arrays, of one of ``shapes``.

    Args:
        q: Configuration(s).
        v: Velocity(ies) [rad/s].
        shapes: Accepted (q shape, v shape) pairs, flattened: q0, v0, q1, v1...
        need: What the message says the plant needs (``this plant needs ...``).

    Raises:
        DimensionMismatch: states of another shape.
        InvalidParameter: states that are not finite numbers.
    """
    try:
        qs, vs = np.array(q, dtype=float), np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(
            "reset needs q and v as arrays of numbers", fix=("q", "an array")
        ) from None
    pairs = list(zip(shapes[::2], shapes[1::2]))
    if (qs.shape, vs.shape) not in pairs:
        raise DimensionMismatch(
            f"{need}; got {qs.shape} and {vs.shape}",
            fix=("q", f"an array of shape {pairs[0][0]}"),
        )
    for name, x in (("q", qs), ("v", vs)):
        if not np.isfinite(x).all():
            raise InvalidParameter(
                f"reset: {name} is not finite", fix=(name, "finite values")
            )
    return qs, vs


def _check_disturbance(disturbance: Disturbance | None, nv: int) -> None:
    if disturbance is not None and np.shape(disturbance(0.0)) not in ((nv,), (1,)):
        raise DimensionMismatch(
            f"the disturbance gives shape {np.shape(disturbance(0.0))} at t = 0; "
            f"the plant needs ({nv},)"
        )


def _check_friction(friction: Friction | None, nv: int) -> None:
    if friction is None:
        return
    for name in ("viscous", "coulomb"):
        size = np.size(getattr(friction, name))
        if size not in (1, nv):
            raise DimensionMismatch(
                f"Friction.{name} has {size} values for a {nv}-joint arm; "
                f"give 1 or {nv}"
            )


def _with_friction(fd: Dynamics, friction: Friction | None) -> Dynamics:
    """Forward dynamics under the torque minus the friction torque."""
    if friction is None:
        return fd
    torque = friction.torque
    return lambda q, v, tau: fd(q, v, tau - torque(v))


class PinocchioPlant(CheckedStep):
    """RK4 on a :class:`~toolkit.robot.RobotModel`'s forward dynamics, one run.

    :meth:`batch` builds the plant of B runs.

    Args:
        model: Model integrated as the robot (e.g. a mismatched copy).
        substeps: RK4 steps per control period, >= 1.
        disturbance: d(t) [N m] added to the held torque at the start of
            each RK4 step (held over that step); None for none.
        friction: Joint friction felt by the plant; None for none.

    Raises:
        InvalidParameter: bad ``substeps``.
        DimensionMismatch: a disturbance or friction of the wrong size.
    """

    def __init__(
        self,
        model: RobotModel,
        substeps: int = 1,
        disturbance: Disturbance | None = None,
        friction: Friction | None = None,
    ):
        """Prepare the integrator (the state is set by :meth:`reset`)."""
        self.model = model
        self.substeps = check_substeps(substeps)
        _check_disturbance(disturbance, model.nv)
        _check_friction(friction, model.nv)
        self.disturbance: Callable[[float], np.ndarray] | None = disturbance
        self.friction = friction
        self._runs = 1
        self._row = False  # one run given as a batch of one, (1, n)
        self._q = model.neutral()
        self._v = np.zeros(model.nv)
        self._tau_shape: tuple[int, ...] = (model.nv,)
        self._step: StepFunction | None = None
        self._h = 0.0
        self._dynamics = _with_friction(model.forward_dynamics, friction)

    @classmethod
    def batch(
        cls, conditions: Sequence[PlantConditions], substeps: int = 1
    ) -> PinocchioPlant:
        """The plant of B runs, one :class:`PlantConditions` each.

        One run is the serial plant (``aba``); more share one
        ``abaInParallel`` call per RK4 stage and plant model. The models must
        have the same joints and be vector spaces.

        Raises:
            InvalidParameter: no runs, bad substeps, or a model that is not a
                vector space (batches need q in R^nv).
            DimensionMismatch: models, disturbances or friction that differ
                in size.
        """
        if not conditions:
            raise InvalidParameter("a batched plant needs at least one run")
        first = conditions[0]
        if len(conditions) == 1:
            return cls(first.model, substeps, first.disturbance, first.friction)
        plant = cls(first.model, substeps)
        nv = first.model.nv
        for i, c in enumerate(conditions):
            if c.model.nv != nv or c.model.nq != first.model.nq:
                raise DimensionMismatch(
                    f"run {i}: its plant model has other dimensions than run 0's"
                )
            if not c.model.is_vector_space:
                raise InvalidParameter(
                    f"run {i}: a batch needs a model whose q is a vector "
                    "(no continuous or spherical joints); simulate it alone"
                )
            _check_disturbance(c.disturbance, nv)
            _check_friction(c.friction, nv)
        friction = _stacked_friction([c.friction for c in conditions], nv)
        plant.friction = friction
        plant.disturbance = _stacked_disturbance(
            [c.disturbance for c in conditions], nv
        )
        plant._runs = len(conditions)
        plant._dynamics = _with_friction(
            _grouped_dynamics([c.model for c in conditions]), friction
        )
        plant._tau_shape = (plant._runs, nv)
        plant._q = np.tile(first.model.neutral(), (plant._runs, 1))
        plant._v = np.zeros((plant._runs, nv))
        return plant

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Dimension of the velocity vector."""
        return self.model.nv

    @property
    def run_count(self) -> int:
        """B, the number of runs the plant holds."""
        return self._runs

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike) -> None:
        """Set the state to (q, v): (B, nq), (B, nv); one run also (nq,), (nv,).

        Raises:
            DimensionMismatch: states of another shape.
            InvalidParameter: states that are not finite.
        """
        b, nq, nv = self._runs, self.nq, self.nv
        shapes = [(b, nq), (b, nv)] if b > 1 else [(nq,), (nv,), (1, nq), (1, nv)]
        need = (
            f"this plant of {b} run{'s' if b > 1 else ''} needs q ({b}, {nq}) "
            f"and v ({b}, {nv})"
        )
        qs, vs = checked_state(q, v, shapes, need)
        self._row = qs.ndim == 2 and b == 1
        self._tau_shape = (b, nv) if b > 1 or self._row else (nv,)
        if self._row:
            qs, vs = qs[0], vs[0]
        self._q, self._v = qs, vs

    def _stepper(self, dt: float) -> StepFunction:
        h = dt / self.substeps
        if self._step is None or h != self._h:
            self._h = h
            if self.model.is_vector_space:
                self._step = vector_space_rk4(self._dynamics, self.model.nv, h)
            else:
                integrate, dynamics = self.model.integrate, self._dynamics

                def step(q, v, tau):
                    return rk4_step(dynamics, integrate, q, v, tau, h)

                self._step = step
        return self._step

    @property
    def torque_shape(self) -> tuple[int, ...]:
        """(nv,) for one run, (B, nv) for B runs or a batch of one."""
        return self._tau_shape

    def step_unchecked(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step over [t, t + dt] with ``tau`` held: ``substeps`` RK4 steps.

        Unchecked (the loop's call); :meth:`step` checks first.
        """
        step = self._stepper(dt)
        q, v = self._q, self._v
        if self._row:
            tau = tau[0]
        if self.disturbance is None:
            for _ in range(self.substeps):
                q, v = step(q, v, tau)
        else:
            h, d = self._h, self.disturbance
            for j in range(self.substeps):
                q, v = step(q, v, tau + d(t + j * h))
        self._q, self._v = q, v
        if self._row:
            return q[None], v[None]
        return q, v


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
    """The runs' friction as one Friction with (B, nv) coefficients."""
    if all(f is None for f in parts):
        return None

    def stack(name: str) -> np.ndarray:
        zero = np.zeros(nv)
        return np.stack(
            [
                zero if f is None else np.broadcast_to(getattr(f, name), (nv,))
                for f in parts
            ]
        )

    return Friction(stack("viscous"), stack("coulomb"))


def _grouped_dynamics(models: Sequence[RobotModel]) -> Dynamics:
    """Batched forward dynamics, one batched call per distinct plant model."""
    groups: dict[int, list[int]] = {}
    first: dict[int, RobotModel] = {}
    for r, model in enumerate(models):
        groups.setdefault(id(model), []).append(r)
        first.setdefault(id(model), model)
    calls = [
        (np.array(rows), batch_forward_dynamics(first[key]))
        for key, rows in groups.items()
    ]
    if len(calls) == 1:
        return calls[0][1]

    def fd(q, v, tau):
        out = np.empty_like(tau)
        for rows, group_fd in calls:
            out[rows] = group_fd(q[rows], v[rows], tau[rows])
        return out

    return fd
