r"""The closed-loop IK fields, the RK4 step that follows them, and q̈ from them.

A redundant arm's joint reference is the solution of a closed-loop IK field
started on the path, q̇ = P + J⁺(ẋ_d + K e - J P) with the null-space
posture term P = K_n (q* - q) (J⁺ through one small solve of the task
space's dimension): :class:`PositionField` for a frame's position (e = p_d -
p(q), J the linear Jacobian, projected on the task-space basis of a planar
arm), :class:`PoseField` for its pose (e = [p_d - p(q); log(R_d R(q)ᵀ)], the
6-D Jacobian). Both the reference on a time grid (:mod:`.grid`) and the
streamed one (:mod:`.stream`) follow them with :func:`rk4_step` (one RK4
step on the configuration manifold, ``model.integrate``) and take q̈ as
:func:`field_rate`, the field's central difference along the solution.

The step and the rate are generators that yield between field evaluations
when the field does (the stream spreads a knot's work over its calls);
:func:`run` drives one to its value at once (the grid).
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from ...robot.model import PoseModel, RobotModel
from .settings import PathIKSettings
from .solve import pose_error, solve_spd

#: Time step [s] of the central difference of the field for q̈_d.
DIFFERENCE_STEP = 1e-5

_T = TypeVar("_T")
#: A field as a generator function: ``field(target, q)`` returns q̇ (nv,).
Field = Callable[[Any, np.ndarray], Generator[None, None, np.ndarray]]


def run(steps: Generator[None, None, _T]) -> _T:
    """The value of a generator of :func:`rk4_step` or :func:`field_rate`."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


def at_once(field: Callable[[Any, np.ndarray], np.ndarray]) -> Field:
    """A plain field ``field(target, q) -> q̇`` as a generator that never yields."""

    def staged(target: Any, q: np.ndarray) -> Generator[None, None, np.ndarray]:
        return field(target, q)
        yield  # a generator function (unreachable)

    return staged


def rk4_step(
    field: Field,
    integrate: Callable[[np.ndarray, np.ndarray], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    h: float,
    middle: Any,
    end: Any,
) -> Generator[None, None, np.ndarray]:
    """One RK4 step of q̇ = field on the manifold, from q (where q̇ = v) to t + h.

    Args:
        field: The field (a generator function, :func:`at_once` for a plain one).
        integrate: ``model.integrate``.
        q: Configuration at t, shape (nq,).
        v: The field at (t, q), shape (nv,) (RK4's first stage).
        h: Step [s].
        middle: The field's target at t + h/2.
        end: The field's target at t + h.

    Returns:
        The configuration at t + h (the generator's value).
    """
    k2 = yield from field(middle, integrate(q, h / 2 * v))
    k3 = yield from field(middle, integrate(q, h / 2 * k2))
    k4 = yield from field(end, integrate(q, h * k3))
    return integrate(q, h / 6 * (v + 2 * k2 + 2 * k3 + k4))


def field_rate(
    field: Field,
    integrate: Callable[[np.ndarray, np.ndarray], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    ahead: Any,
    behind: Any,
) -> Generator[None, None, np.ndarray]:
    """q̈ [rad/s^2] along the solution: the field's central difference.

    (f(t + ε, q + ε v) - f(t - ε, q - ε v)) / 2ε with ε =
    :data:`DIFFERENCE_STEP`; ``ahead`` and ``behind`` are the targets at
    t ± ε.
    """
    eps = DIFFERENCE_STEP
    forward = yield from field(ahead, integrate(q, eps * v))
    backward = yield from field(behind, integrate(q, -eps * v))
    return (forward - backward) / (2 * eps)


def stage_times(times: np.ndarray, h: float) -> np.ndarray:
    """Times (4, N) of the field's targets: t, t + h/2, t + ε, t - ε."""
    eps = DIFFERENCE_STEP
    return np.stack([times, times + h / 2, times + eps, times - eps])


@dataclass(frozen=True, eq=False)
class PositionField:
    r"""The position CLIK field q̇ = P + J⁺(ṗ_d + K (p_d - p(q)) - J P).

    Attributes:
        model: Robot model.
        frame: Tracked frame.
        posture: q*, the configuration the null-space term pulls toward.
        settings: K (``task_gain``) and K_n (``posture_gain``).
        basis: Rows (r, 3) of the task space (a planar arm's plane), None
            for the whole of R³.
    """

    model: RobotModel
    frame: str
    posture: np.ndarray
    settings: PathIKSettings
    basis: np.ndarray | None = None
    _task_gain: float = field(init=False, repr=False, compare=False)
    _posture_gain: float = field(init=False, repr=False, compare=False)
    _jacobian: Callable[..., np.ndarray] = field(init=False, repr=False, compare=False)
    _position: Callable[..., np.ndarray] = field(init=False, repr=False, compare=False)
    _difference: Callable[..., np.ndarray] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self):
        """Bind the gains and the model's calls once (the field runs per stage)."""
        model = self.model
        object.__setattr__(self, "_task_gain", self.settings.task_gain)
        object.__setattr__(self, "_posture_gain", self.settings.posture_gain)
        object.__setattr__(self, "_jacobian", model.frame_jacobian)
        object.__setattr__(self, "_position", model.frame_position)
        object.__setattr__(self, "_difference", model.difference)

    def __call__(
        self, p_d: np.ndarray, pdot_d: np.ndarray, q: np.ndarray
    ) -> np.ndarray:
        """q̇ [rad/s] at q for the target position p_d [m] and velocity ṗ_d [m/s]."""
        jac = self._jacobian(q, self.frame)
        p = self._position(q, self.frame)
        return self.from_kinematics(p_d, pdot_d, q, p, jac)[0]

    def from_kinematics(
        self,
        p_d: np.ndarray,
        pdot_d: np.ndarray,
        q: np.ndarray,
        p: np.ndarray,
        jac: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """q̇ from the kinematics at q: p = p(q) [m] and the linear Jacobian (3, nv).

        Returns:
            q̇ (nv,), the task Jacobian (r, nv) and det and trace of J Jᵀ
            (for a regularity check, :func:`~.solve.solve_spd`).
        """
        task = pdot_d + self._task_gain * (p_d - p)
        basis = self.basis
        if basis is not None:
            jac, task = basis @ jac, basis @ task
        posture = self._posture_gain * self._difference(q, self.posture)
        x, det, trace = solve_spd(jac @ jac.T, task - jac @ posture)
        return posture + jac.T @ x, jac, det, trace


@dataclass(frozen=True)
class PoseSamples:
    """A desired pose and its derivatives at N times (world axes).

    Attributes:
        p: Positions [m], (N, 3).
        v: Velocities [m/s], (N, 3).
        a: Accelerations [m/s^2], (N, 3).
        rotation: Orientations, (N, 3, 3).
        omega: Angular velocities [rad/s], (N, 3).
        alpha: Angular accelerations [rad/s^2], (N, 3).
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    rotation: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray


@dataclass(frozen=True, eq=False)
class PoseField:
    r"""The pose CLIK field q̇ = P + J⁺([ṗ_d; ω_d] + K e - J P), 6-D.

    Attributes:
        model: Robot model with orientations, nv > 6.
        frame: Tracked frame.
        posture: q*, the configuration the null-space term pulls toward.
        settings: K (``task_gain``) and K_n (``posture_gain``).
    """

    model: PoseModel
    frame: str
    posture: np.ndarray
    settings: PathIKSettings

    def __call__(self, target: PoseSamples, k: int, q: np.ndarray) -> np.ndarray:
        """q̇ [rad/s] at q for sample k of the target poses."""
        model, frame, settings = self.model, self.frame, self.settings
        jac = model.frame_jacobian6(q, frame)
        error = pose_error(model, frame, q, target.rotation[k], target.p[k])
        task = np.concatenate([target.v[k], target.omega[k]])
        task = task + settings.task_gain * error
        posture = settings.posture_gain * model.difference(q, self.posture)
        return posture + jac.T @ np.linalg.solve(jac @ jac.T, task - jac @ posture)


def follow(
    model: RobotModel,
    field: Callable[[int, int, np.ndarray], np.ndarray],
    q0: np.ndarray,
    count: int,
    h: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈) at ``count`` samples h apart of the solution of a field from q0.

    ``field(stage, k, q)`` is the field for the target of sample k at stage
    0 (t_k), 1 (t_k + h/2), 2 (t_k + ε) or 3 (t_k - ε) (:func:`stage_times`).
    """
    integrate = model.integrate
    staged = at_once(lambda target, q: field(target[0], target[1], q))
    q_out = np.empty((count, model.nq))
    v_out = np.empty((count, model.nv))
    a_out = np.empty((count, model.nv))
    q = q0
    for k in range(count):
        v = field(0, k, q)
        a = run(field_rate(staged, integrate, q, v, (2, k), (3, k)))
        q_out[k], v_out[k], a_out[k] = q, v, a
        if k == count - 1:
            break
        q = run(rk4_step(staged, integrate, q, v, h, (1, k), (0, k + 1)))
    return q_out, v_out, a_out
