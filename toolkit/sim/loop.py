"""The closed loop, written once: B runs in lockstep, or one.

At every control instant t_k = k Ts the controller sees the (noisy) state,
or the measured q with a velocity estimated from it (see
:mod:`toolkit.sim.sensing`); its torque is checked, saturated, logged and
held over [t_k, t_k + Ts) while the plant advances (zero-order hold; the
plant does its substeps).
States are (B, nq), (B, nv) arrays for a batched controller and plant, or
plain (nq,), (nv,) vectors for one run of a serial controller: the same code
runs both, so one run costs no batch bookkeeping per step.

A run diverges when its torque is not finite (named a
:class:`~toolkit.exceptions.BoundViolation` when a prescribed-performance
error has left its bound, which is what the serial law raises) or when a
joint gets faster than :data:`MAX_SPEED`; it is then frozen (no torque, last
finite state) and reported while the others go on.

The same loop is compiled (:mod:`toolkit.sim.native`, ``toolkit/native/``):
:func:`closed_loop` runs it when every part of the run has a native version
and the extension imports (``loop="auto"``, the default), and says which ran
in :attr:`Logs.loop`; ``loop="python"`` or ``"native"`` forces one
(:func:`set_default_loop` sets the process's default, as ``--loop`` does;
the environment variable ``SMC_LOOP`` gives it at start).
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.controller import Controller
from ..control.saturation import TorqueLimit
from ..exceptions import (
    BoundViolation,
    DimensionMismatch,
    InvalidParameter,
    SimulationDiverged,
    warn_renamed,
)
from ..robot.model import RobotModel
from .plants import Plant, unchecked_step
from .sensing import Estimator

#: Joint speed [rad/s] beyond which a run counts as diverged.
MAX_SPEED = 1e4

#: Control steps between two calls of the ``progress`` callback.
PROGRESS_STRIDE = 2000

#: progress(steps done since the last call, current step index k).
Progress = Callable[[int, int], None]

#: The loops :func:`closed_loop` can run: ``auto`` picks native when it can.
LOOPS = ("auto", "native", "python")
#: The process's default: the environment's SMC_LOOP (checked when used), else
#: auto. SMC_LOOP=python makes every run a run of the Python laws, e.g. for
#: mutation testing of toolkit/control.
_default_loop = [os.environ.get("SMC_LOOP", "auto")]


def set_default_loop(loop: str) -> None:
    """Which loop :func:`closed_loop` runs when not told: auto, native or python.

    Raises:
        InvalidParameter: another name.
    """
    _default_loop[0] = loop_choice(loop)


def loop_choice(loop: str | None) -> str:
    """The loop to run: ``loop``, or the default loop when None.

    Raises:
        InvalidParameter: another name than auto, native or python.
    """
    choice = default_loop() if loop is None else loop
    if choice not in LOOPS:
        raise InvalidParameter(
            f"the loop must be one of {', '.join(LOOPS)}, got {choice!r}",
            fix=("loop", "auto"),
        )
    return choice


_native_threads = [1]
#: The most threads a native batch may run on (a batch uses at most one per run).
MAX_NATIVE_THREADS = 256


def set_native_threads(threads: int) -> None:
    """Threads the native loop runs a batch's runs on (default 1; same numbers).

    Raises:
        InvalidParameter: not an integer from 1 to :data:`MAX_NATIVE_THREADS`.
    """
    if (
        isinstance(threads, bool)
        or not isinstance(threads, int)
        or not 1 <= threads <= MAX_NATIVE_THREADS
    ):
        raise InvalidParameter(
            f"native threads must be an integer from 1 to {MAX_NATIVE_THREADS}, "
            f"got {threads!r}",
            fix=("threads", "1"),
        )
    _native_threads[0] = threads


@contextlib.contextmanager
def using_loop(loop: str) -> Iterator[None]:
    """:func:`set_default_loop` for a ``with`` block, restored after it.

    Raises:
        InvalidParameter: another name than auto, native or python.
    """
    previous = default_loop()
    set_default_loop(loop)
    try:
        yield
    finally:
        _default_loop[0] = previous


def native_threads() -> int:
    """Threads the native loop runs a batch's runs on (:func:`set_native_threads`)."""
    return _native_threads[0]


@contextlib.contextmanager
def using_native_threads(threads: int) -> Iterator[None]:
    """:func:`set_native_threads` for a ``with`` block, restored after it.

    Raises:
        InvalidParameter: not an integer >= 1.
    """
    previous = native_threads()
    set_native_threads(threads)
    try:
        yield
    finally:
        _native_threads[0] = previous


def default_loop() -> str:
    """The loop :func:`closed_loop` runs when not told (:func:`set_default_loop`)."""
    return _default_loop[0]


@dataclass(frozen=True)
class Desired:
    """The reference as the loop reads it, sampled at t_k = k Ts.

    Attributes:
        t: Control instants [s], shape (K,), a fixed step.
        q: Desired configurations, (K, nq) or (K, B, nq).
        v: Desired velocities, (K, nv) or (K, B, nv).
        a: Desired accelerations, (K, nv) or (K, B, nv).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


@dataclass(frozen=True)
class LoopArrays:
    """Sensing and actuation of the loop, as arrays.

    Attributes:
        noise_q: Noise added to the measured q (or integrated into it) per
            instant, (K, nv) or (K, B, nv); None for perfect sensors.
        noise_v: Noise added to the measured v, same shape; None with noise_q.
        torque_limit: |tau| <= limit [N m], (nv,) or (B, nv) (inf: none);
            None for ideal actuators.
        velocity: The estimator fed the measured q once per sample, whose
            estimate the controller sees instead of the measured v (reset
            here with the initial state); None: the measured v.
    """

    noise_q: np.ndarray | None = None
    noise_v: np.ndarray | None = None
    torque_limit: np.ndarray | None = None
    velocity: Estimator | None = None


@dataclass
class Logs:
    """What :func:`closed_loop` logged, per instant and run.

    Attributes:
        q: Configurations, shape (K, B, nq); the rows of run r from
            ``reached[r]`` on are not meaningful (as in the other logs).
        v: Velocities [rad/s], (K, B, nv).
        tau: Applied torques [N m], (K, B, nv).
        s: Sliding variables, (K, B, nv).
        bound: Bounds δψ, (K, B, nv), meaningful if ``has_bound``.
        reached: Instants logged per run, shape (B,) (K unless it diverged).
        divergence: What stopped each run, or None.
        has_bound: The law returned a bound (PPSMC's δψ).
        state: The law's state at t_k by field, each (K, B, nv), or None for
            a stateless law (see :class:`~toolkit.control.Controller`).
        loop: Which loop ran: ``"native"`` (compiled) or ``"python"``.
    """

    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    bound: np.ndarray
    reached: np.ndarray
    divergence: list[SimulationDiverged | None]
    has_bound: bool = False
    state: dict[str, np.ndarray] | None = None
    loop: str = "python"


def nonfinite_torque(t: float, tau: np.ndarray) -> SimulationDiverged:
    """The divergence of a run whose control torque at t [s] is not finite."""
    joint = int(np.argmin(np.isfinite(tau)))
    return SimulationDiverged(t, joint, "the control torque is not finite")


def too_fast(t: float, v: np.ndarray) -> SimulationDiverged:
    """The divergence of a run whose joint speed at t [s] is too high or NaN."""
    joint = int(np.argmax(np.where(np.isfinite(v), np.abs(v), np.inf)))
    return SimulationDiverged(
        t,
        joint,
        f"joint speed {v[joint]:.3g} rad/s is not finite or above {MAX_SPEED:g} rad/s",
    )


def undefined_law(
    t: float, e: np.ndarray, tau: np.ndarray, bound: np.ndarray | None
) -> SimulationDiverged:
    """Why a run's torque (nv,) is not finite, as the serial law would say.

    Its bound left (what the serial PPSMC raises), else a non-finite torque.
    ``e`` is the run's error (nv,) and ``bound`` its δψ (nv,), or None.
    """
    if bound is not None:
        ratio = np.abs(e) / bound
        i = int(np.argmax(np.where(np.isnan(ratio), np.inf, ratio)))
        if not ratio[i] < 1.0:
            return BoundViolation(t, i, float(e[i]), float(bound[i]))
    return nonfinite_torque(t, tau)


class _Runs:
    """Which runs are alive, where each stopped and why."""

    def __init__(self, size: int, count: int, batched: bool, error: Callable):
        self.size = size
        self._error = error
        self.alive = np.ones(size, dtype=bool)
        self.reached = np.full(size, count)
        self.divergence: list[SimulationDiverged | None] = [None] * size
        self._batched = batched

    def _rows(self, x: np.ndarray) -> np.ndarray:
        return x if self._batched else x[None]

    def _mask(self) -> np.ndarray:
        return self.alive[:, None] if self._batched else self.alive

    def zero_frozen(self, tau: np.ndarray) -> np.ndarray:
        """The torque with the stopped runs' rows set to 0."""
        return np.where(self._mask(), tau, 0.0)

    def checked(
        self, k: int, t: float, qm: np.ndarray, qd: np.ndarray, tau: np.ndarray, bound
    ) -> np.ndarray:
        """The torque at sample k with stopped runs at 0 and undefined runs stopped.

        Args:
            k: Sample index.
            t: Time of sample k [s].
            qm: Measured configurations at sample k.
            qd: Desired configurations at sample k.
            tau: The law's torques.
            bound: The law's bound δψ, or None.
        """
        tau = self.zero_frozen(tau)
        if math.isfinite(tau.sum()):
            return tau
        return self.undefined(k, t, self._error(qm, qd), tau, bound)

    def undefined(
        self, k: int, t: float, e: np.ndarray, tau: np.ndarray, bound
    ) -> np.ndarray:
        """Stop the runs whose torque at sample k is not finite; tau masked."""
        rows, errors = self._rows(tau), self._rows(e)
        bounds = None if bound is None else np.broadcast_to(bound, rows.shape)
        bad = self.alive & ~np.isfinite(rows).all(axis=1)
        for r in np.flatnonzero(bad).tolist():
            row_bound = None if bounds is None else bounds[r]
            self.stop(r, k, undefined_law(t, errors[r], rows[r], row_bound))
        return self.zero_frozen(tau)

    def speed(self, k: int, t: float, v: np.ndarray, limit_sq: float) -> None:
        """Stop the runs whose speed at sample k is too high or NaN."""
        rows = self._rows(v)
        fast = self.alive & ~(np.einsum("ij,ij->i", rows, rows) < limit_sq)
        for r in np.flatnonzero(fast).tolist():
            self.stop(r, k, too_fast(t, rows[r]))

    def stop(self, r: int, k: int, why: SimulationDiverged) -> None:
        """Run r stops: k instants logged, for the reason ``why``."""
        self.alive[r] = False
        self.reached[r] = k
        self.divergence[r] = why

    def stop_all(self, k: int, why: SimulationDiverged) -> None:
        """Every live run stops at sample k (a law that raised)."""
        for r in np.flatnonzero(self.alive).tolist():
            self.stop(r, k, why)

    def freeze(self, x: np.ndarray, last: np.ndarray) -> np.ndarray:
        """``x`` with the stopped runs' rows back at their last finite value."""
        return np.where(self._mask(), x, last)


def _torque_law(controller: Controller) -> Callable:
    """The controller's law for this loop, whose states are already checked.

    ``compute_unchecked`` (compute without its boundary checks) unless the
    class gives a ``compute`` of its own, which is then what the loop calls.
    """
    if type(controller).compute is Controller.compute:
        return controller.compute_unchecked
    return controller.compute


def _check_torque_shape(
    controller: Controller, tau: np.ndarray, shape: tuple[int, ...]
) -> None:
    """Refuse a law whose torque has another shape than the velocities'."""
    if np.shape(tau) != shape:
        raise DimensionMismatch(
            f"{type(controller).__name__} returned a torque of shape "
            f"{np.shape(tau)} for velocities of shape {shape}",
            fix=("tau", f"an array of shape {shape}"),
        )


def _measurement(controller: Controller) -> Callable:
    """How noise moves q: q + dq on a vector space, else the model's integrate."""
    model = controller.model
    if model.is_vector_space:
        return np.add
    return model.integrate


def _error(controller: Controller) -> Callable:
    """Error q - q_d of the measured state (``controller.error`` off vector spaces)."""
    return np.subtract if controller.model.is_vector_space else controller.error


#: measure(k, q, v) -> (q_m, v_m): what the controller sees at sample k.
Measure = Callable[[int, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def _measure(
    controller: Controller, arrays: LoopArrays, q: np.ndarray, v: np.ndarray
) -> Measure | None:
    """The controller's view of (q, v) at sample k; None when it is (q, v) itself.

    Chosen once per run, so a loop with perfect sensors pays nothing per step.
    With an estimator (reset here to the run's initial (q, v)), v_m is its
    estimate from the measured q (the noise on v is not used: v is not
    measured).
    """
    noise_q, noise_v, estimator = arrays.noise_q, arrays.noise_v, arrays.velocity
    shift = _measurement(controller)
    if estimator is None:
        if noise_q is None:
            return None

        def noisy(k: int, q: np.ndarray, v: np.ndarray):
            return shift(q, noise_q[k]), v + noise_v[k]  # type: ignore[index]

        return noisy
    estimator.reset(q, v)
    update = estimator.update
    if noise_q is None:

        def estimated(k: int, q: np.ndarray, v: np.ndarray):
            return q, update(q)

        return estimated

    def noisy_estimated(k: int, q: np.ndarray, v: np.ndarray):
        qm = shift(q, noise_q[k])
        return qm, update(qm)

    return noisy_estimated


def closed_loop(  # noqa: C901, PLR0913 - the per-step body inline; loop keywords
    plant: Plant,
    controller: Controller,
    desired: Desired,
    q: np.ndarray,
    v: np.ndarray,
    loop_arrays: LoopArrays,
    progress: Progress | None = None,
    *,
    loop: str | None = None,
    run_models: Sequence[RobotModel] | None = None,
    run_disturbances: Sequence[Any] | None = None,
    engine: str | None = None,
) -> Logs:
    """Run the loop from (q, v) over the desired samples; the logs of every run.

    Args:
        plant: The plant of the runs (reset here to (q, v)).
        controller: A serial controller for (nq,) states, a batched one
            (:meth:`~toolkit.control.Controller.batched`) for (B, nq).
        desired: The reference samples, (K, ·) or (K, B, ·).
        q: Initial configurations, (nq,) or (B, nq), checked by the caller.
        v: Initial velocities [rad/s], (nv,) or (B, nv).
        loop_arrays: Measurement noise, torque limit and velocity estimator.
        progress: Called as progress(steps, k) every :data:`PROGRESS_STRIDE`
            control steps and at the end (the native loop: once, at the end).
        loop: ``"auto"`` (native when every part of the run has a native
            version and the extension imports, else Python), ``"native"``
            or ``"python"``; None for :func:`default_loop`.
        run_models: The plant model of each run of a batch, which the
            native loop needs (:func:`~toolkit.sim.simulate_batch` passes them).
        run_disturbances: The disturbance of each run of a batch, likewise.
        engine: The old name of ``loop`` (a DeprecationWarning; "engine" now
            names only the experiment engine, :mod:`toolkit.study.engine`).

    Raises:
        InvalidParameter: ``loop="native"`` for a run the native loop
            cannot take (the message says why), or an unknown loop.
    """
    # Before any step, on either loop (the observer's L Ts < 1).
    controller.check_sampling(float(desired.t[1] - desired.t[0]))
    if engine is not None:
        warn_renamed("closed_loop(engine=)", "closed_loop(loop=)")
        loop = engine if loop is None else loop
    choice = loop_choice(loop)
    if choice != "python":
        compiled = _native_loop(
            choice,
            plant,
            controller,
            desired,
            q,
            v,
            loop_arrays,
            run_models,
            run_disturbances,
        )
        if compiled is not None:
            if progress is not None:
                _progress_after(progress, compiled, len(desired.t) - 1)
            return compiled
    t = desired.t
    count, batched = len(t), q.ndim == 2
    size = len(q) if batched else 1
    runs = _Runs(size, count, batched, _error(controller))
    logs = [np.empty((count, *x.shape)) for x in (q, v, v, v, v)]
    q_log, v_log, tau_log, s_log, bound_log = logs
    times, dt = t.tolist(), float(t[1] - t[0])
    qd, vd, ad = desired.q, desired.v, desired.a
    limit = loop_arrays.torque_limit
    saturation = None if limit is None else TorqueLimit(limit)
    measure = _measure(controller, loop_arrays, q, v)
    compute, step = _torque_law(controller), unchecked_step(plant)  # tau: checked
    terms = controller.precompute(t) or [None] * count
    limit_sq, last = MAX_SPEED**2, count - 1
    report = PROGRESS_STRIDE if progress is not None else count + 1
    all_alive, has_bound, k = True, False, 0
    controller.reset_state()
    advance, state_log = controller.advance, _StateLog(controller, count)
    plant.reset(q, v)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        try:
            for k in range(count):
                tk = times[k]
                qm, vm = q, v
                if measure is not None:
                    qm, vm = measure(k, q, v)
                tau, s, bound = compute(tk, qm, vm, qd[k], vd[k], ad[k], terms[k])
                if not k:  # the plant's unchecked step takes the state's shape only
                    _check_torque_shape(controller, tau, v.shape)
                # One check for all runs; stopped runs get no torque (their law
                # may be NaN).
                if not (all_alive and math.isfinite(tau.sum())):
                    tau = runs.checked(k, tk, qm, qd[k], tau, bound)
                    all_alive = False
                if saturation is not None:
                    tau = saturation.clip(tau)  # its shape checked at k = 0
                q_log[k] = q
                v_log[k] = v
                tau_log[k] = tau
                s_log[k] = s
                if bound is not None:
                    bound_log[k] = bound
                    has_bound = True
                state_log.record(k)
                if k == last or not (all_alive or runs.alive.any()):
                    break
                if k == report:
                    progress(PROGRESS_STRIDE, k)  # type: ignore[misc]
                    report += PROGRESS_STRIDE
                # The law's state over the same hold as tau (given the clipped
                # torque: a law that integrates must not wind up).
                advance(dt, None if saturation is None else tau)
                q, v = step(tk, tau, dt)
                # |v|² of all runs at once (NaN too; then run by run).
                if not (np.vdot(v, v) if batched else v.dot(v)) < limit_sq:
                    runs.speed(k + 1, times[k + 1], v, limit_sq)
                    all_alive = False
                if not all_alive:  # stopped runs keep a finite state, plant too
                    q, v = runs.freeze(q, q_log[k]), runs.freeze(v, v_log[k])
                    plant.reset(q, v)
        except SimulationDiverged as err:  # a serial law that raised (its bound)
            runs.stop_all(k, err)
    if progress is not None:
        progress(last - (report - PROGRESS_STRIDE), last)
    q_log, v_log, tau_log, s_log, bound_log = (x.reshape(count, size, -1) for x in logs)
    reached, divergence = runs.reached, runs.divergence
    state = state_log.arrays(size)
    return Logs(
        q_log, v_log, tau_log, s_log, bound_log, reached, divergence, has_bound, state
    )


def _progress_after(progress: Progress, logs: Logs, last: int) -> None:
    """The progress calls the Python loop makes, after a native run.

    One every :data:`PROGRESS_STRIDE` steps the loop went through (until
    its last live run stopped), then the rest at the end.
    """
    end = min(last, int(np.max(logs.reached)))
    report = PROGRESS_STRIDE
    while report < end:
        progress(PROGRESS_STRIDE, report)
        report += PROGRESS_STRIDE
    progress(last - (report - PROGRESS_STRIDE), last)


def _native_loop(  # noqa: PLR0913 - closed_loop's arguments, handed on
    choice: str,
    plant: Plant,
    controller: Controller,
    desired: Desired,
    q: np.ndarray,
    v: np.ndarray,
    arrays: LoopArrays,
    run_models: Sequence[RobotModel] | None,
    run_disturbances: Sequence[Any] | None = None,
) -> Logs | None:
    """The logs of the compiled loop, or None when auto falls back to Python."""
    from .. import native as extension
    from .native import native_plan, run_native

    plan = native_plan(
        plant, controller, desired, q, v, arrays, run_models, run_disturbances
    )
    if isinstance(plan, str):
        if choice == "native":
            raise InvalidParameter(
                f"the native loop cannot run this: {plan}; --loop auto "
                '(loop="auto") runs it on the Python loop',
                fix=("loop", "auto"),
            )
        extension.warn_once()  # not built or refused: said once per process
        return None
    logs = run_native(plan, Logs, undefined_law, too_fast, _native_threads[0])
    rows = np.maximum(logs.reached - 1, 0)
    last_q = logs.q[rows, np.arange(len(rows))]
    last_v = logs.v[rows, np.arange(len(rows))]
    if q.ndim == 1:
        last_q, last_v = last_q[0], last_v[0]
    plant.reset(last_q, last_v)  # where the Python loop leaves the plant
    if logs.state is not None and q.ndim == 1:  # and the law's state
        fields = (x[rows[0], 0].copy() for x in logs.state.values())
        controller.state = controller.state_type(*fields)
    return logs


class _StateLog:
    """The law's state at every sample, by field (nothing for a stateless law)."""

    def __init__(self, controller: Controller, count: int):
        self._controller, self._count = controller, count
        self._log: dict[str, np.ndarray] | None = None
        if not controller.stateful:
            self.record = self._skip  # type: ignore[method-assign]

    def _skip(self, k: int) -> None:
        """Nothing to log."""

    def record(self, k: int) -> None:
        """Write the law's current state (its state at t_k) at sample k."""
        fields = self._controller.state._asdict()
        if self._log is None:
            self._log = {
                n: np.full((self._count, *np.shape(x)), np.nan)
                for n, x in fields.items()
            }
        for n, x in fields.items():
            self._log[n][k] = x

    def arrays(self, size: int) -> dict[str, np.ndarray] | None:
        """The logs as (K, B, nv) arrays by field, or None (stateless)."""
        if self._log is None:
            return None
        return {n: x.reshape(self._count, size, -1) for n, x in self._log.items()}
