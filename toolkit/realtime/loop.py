r"""The fixed-rate loop: absolute deadlines, sleep then spin, a report at the end.

Cycle k starts at the deadline t_0 + k T (T = 1 / rate): the loop sleeps
until ``spin`` before it, then spins on ``time.perf_counter`` to it, reads
the arm, asks the reference for (q_d, q̇_d, q̈_d) at the arm's time, calls the
controller, saturates the torque (an optional
:class:`~toolkit.control.saturation.TorqueLimit`, the simulator's
saturation; the cycles it clipped are counted), writes it and advances the
law's state over the period. The controller is anything with the
:class:`Law` protocol: a toolkit controller, whose law the loop runs
compiled when it can (:class:`~toolkit.sim.native_law.NativeLaw`, no
Python inside; ``loop``), or a law of one's own in an :class:`OwnLaw`. A cycle
that ends after the next deadline is *missed*: it is counted and the next
cycle starts at once, so every planned cycle runs and the schedule never
drifts. The loop ends after its
cycles, or at the first toolkit error of the reference or the controller
(e.g. :class:`~toolkit.exceptions.BoundViolation`), which the result holds;
either way the arm is told to hold zero torque. Buffers are allocated
before the first cycle; the garbage collector is frozen inside it
(:func:`~toolkit.realtime.realtime_settings`).

It fails safe: an arm that stops publishing new states (``stale_limit``
consecutive cycles, and as many periods of wall time, like a real arm's
driver that gives up after 20 missed packets), a cycle that does not end
within ``timeout`` seconds (a blocked ``arm.read``), or a read that is not
a state stops the loop with an :class:`~toolkit.realtime.arm.ArmFault`.
The cycles run in a thread of their own while the calling thread watches
them, so even a call that never returns cannot hang :func:`run_loop`.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from .. import native
from ..control.controller import Controller, ControlOutput
from ..control.saturation import TorqueLimit
from ..exceptions import DimensionMismatch, InvalidParameter, ToolkitError
from ..sim.loop import loop_choice
from ..sim.native_law import NativeLaw, native_law_reason
from .arm import ArmFault, ArmIO
from .scheduling import RealtimeSettings, realtime_settings

#: Largest loop rate [Hz]: a period under 10 µs is below what the loop keeps.
MAX_RATE = 1e5

#: Most cycles of one run (their logs are allocated before the first cycle).
MAX_CYCLES = 10_000_000

#: Largest size of one run's logs [bytes] (512 MiB).
MAX_LOG_BYTES = 512 * 2**20


class Reference(Protocol):
    """A desired trajectory that can be asked for any time."""

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, q̇_d, q̈_d) at t [s]."""


@runtime_checkable
class Law(Protocol):
    """What the loop calls each cycle: the controller contract of docs/own_loop.md.

    A toolkit :class:`~toolkit.control.controller.Controller` is one, and so
    is its compiled :class:`~toolkit.sim.native_law.NativeLaw`; a law of
    one's own with ``compute`` only (or the older ``advance(dt)``) becomes
    one in an :class:`OwnLaw`.
    """

    def compute(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
    ) -> ControlOutput:
        """Torque, s and bound (or None) at the arm's time t [s] and state."""
        ...

    def advance(self, dt: float, applied: npt.ArrayLike | None = None) -> None:
        """Move the law's state over the period dt [s] the torque was held.

        Called once a cycle after the write; ``applied`` is the torque
        written when a limit may have clipped it (None: the law's own).
        """
        ...


class OwnLaw:
    """A law of one's own as a :class:`Law`: its ``compute``, and ``advance``.

    Wraps anything with ``compute(t, q, v, q_d, v_d, a_d)`` returning a
    :class:`~toolkit.control.controller.ControlOutput` (or anything with
    ``tau`` and ``bound``): ``advance(dt, applied)`` calls the law's own
    ``advance(dt)`` if it has one (the contract before the torque limit),
    else does nothing. ``run_loop(arm, OwnLaw(my_law), reference, options)``.
    """

    def __init__(self, law: Any):
        """Keep the law; find its ``advance(dt)`` once."""
        self.law = law
        self.compute = law.compute
        self._advance = getattr(law, "advance", None)

    def advance(self, dt: float, applied: npt.ArrayLike | None = None) -> None:
        """The law's ``advance(dt)``, if it has one."""
        if self._advance is not None:
            self._advance(dt)


def _positive_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1


@dataclass(frozen=True)
class LoopOptions:
    """Rate and length of the loop, and the process settings inside it.

    Attributes:
        rate: Cycles per second [Hz], > 0 and <= :data:`MAX_RATE`.
        duration: Length [s], > 0; the loop runs round(duration x rate)
            cycles, at most :data:`MAX_CYCLES`.
        spin: Time before each deadline spent spinning instead of sleeping
            [s], >= 0 (the sleep's wake-up latency; 200 µs here).
        settings: GC, priority and affinity (:class:`RealtimeSettings`).
        paced: Wait for each deadline (default); False starts each cycle
            as soon as the previous one ends, for a simulated arm whose
            time is its own (``InProcessArm``): the same cycles and logs,
            as fast as the machine goes (no deadline is then missed; the
            jitter and compute figures describe that unpaced run).
        stale_limit: Consecutive cycles whose state is not newer than the
            previous one's (and, paced, as many periods of wall time) after
            which the arm is taken as gone: the loop stops with an
            :class:`~toolkit.realtime.arm.ArmFault` (libfranka stops after
            20 consecutive missed packets). An integer >= 1.
        timeout: Wall time [s] a cycle may take before the loop stops with
            an ``ArmFault`` (a blocked ``arm.read`` or ``write``); > 0.
    """

    rate: float = 1000.0
    duration: float = 1.0
    spin: float = 2e-4
    settings: RealtimeSettings = field(default_factory=RealtimeSettings)
    paced: bool = True
    stale_limit: int = 20
    timeout: float = 1.0

    def __post_init__(self):
        """Validate."""
        for name in ("rate", "duration", "timeout"):
            value = getattr(self, name)
            if not (
                isinstance(value, (int, float))
                and not isinstance(value, bool)
                and math.isfinite(value)
                and value > 0
            ):
                raise InvalidParameter(
                    f"LoopOptions.{name} must be finite and > 0, got {value!r}"
                )
        if not (
            isinstance(self.spin, (int, float))
            and math.isfinite(self.spin)
            and 0.0 <= self.spin
        ):
            raise InvalidParameter(
                f"LoopOptions.spin must be >= 0 s, got {self.spin!r}"
            )
        if not _positive_int(self.stale_limit):
            raise InvalidParameter(
                f"LoopOptions.stale_limit must be an integer >= 1, got "
                f"{self.stale_limit!r}"
            )
        if self.rate > MAX_RATE:
            raise InvalidParameter(
                f"LoopOptions.rate must be <= {MAX_RATE:g} Hz, got {self.rate:g} "
                "(a period under 10 us is below what the loop can keep)"
            )
        planned = self.duration * self.rate
        if planned > MAX_CYCLES:
            raise InvalidParameter(
                f"LoopOptions: duration x rate = {planned:g} cycles is more than "
                f"{MAX_CYCLES:g}; shorten the duration or lower the rate"
            )
        if self.cycles < 1:
            raise InvalidParameter(
                f"LoopOptions: duration x rate = {planned:g} is less than one cycle"
            )

    @property
    def period(self) -> float:
        """T = 1 / rate [s]."""
        return 1.0 / self.rate

    @property
    def cycles(self) -> int:
        """Planned number of cycles."""
        return round(self.duration * self.rate)


@dataclass(frozen=True)
class LoopReport:
    """Timing of a loop run; times in [s].

    Attributes:
        planned: Cycles the options asked for.
        cycles: Cycles completed (planned, unless an error stopped the loop).
        missed: Cycles that ended after the next deadline.
        stale_inputs: Cycles whose state time did not advance over the
            previous cycle's (the arm had not published a new state).
        jitter_p50, jitter_p99, jitter_max: |start-to-start period - T|.
        compute_p50, compute_p99: read + reference + controller + write.
        wake_max: Largest lateness of a cycle's start after its deadline.
        notes: What the operating system refused (priority, affinity).
        clipped: Cycles whose torque the limit clipped, or None without a
            limit.
        miss_run_max: Longest run of consecutive missed cycles.
        stale_run_max: Longest run of consecutive stale inputs.
        compute_max: Longest cycle (read to the end of the cycle).
        wake_p50, wake_p99: Lateness of the cycles' starts after their
            deadlines (the sleep's wake-up latency, or the previous cycle's
            overrun); 0 for an unpaced run.
        law: Which law ran: ``"native"`` (the compiled
            :class:`~toolkit.sim.native_law.NativeLaw`) or ``"python"``.
    """

    planned: int
    cycles: int
    missed: int
    stale_inputs: int
    jitter_p50: float
    jitter_p99: float
    jitter_max: float
    compute_p50: float
    compute_p99: float
    wake_max: float
    notes: tuple[str, ...] = ()
    clipped: int | None = None
    miss_run_max: int = 0
    stale_run_max: int = 0
    compute_max: float = 0.0
    wake_p50: float = 0.0
    wake_p99: float = 0.0
    law: str = "python"

    @property
    def miss_fraction(self) -> float:
        """Fraction of missed cycles, missed / cycles (0 for no cycle)."""
        return self.missed / self.cycles if self.cycles else 0.0

    def lines(self) -> list[str]:
        """The report as text lines, for a program to print."""
        us = 1e6
        return [
            f"cycles {self.cycles}/{self.planned}, missed deadlines {self.missed} "
            f"({100 * self.miss_fraction:.2f} %, at most {self.miss_run_max} in a "
            f"row), stale inputs {self.stale_inputs} (at most "
            f"{self.stale_run_max} in a row)"
            + ("" if self.clipped is None else f", clipped cycles {self.clipped}"),
            f"period jitter p50/p99/max {self.jitter_p50 * us:.1f}/"
            f"{self.jitter_p99 * us:.1f}/{self.jitter_max * us:.1f} us, start "
            f"latency p50/p99/max {self.wake_p50 * us:.1f}/{self.wake_p99 * us:.1f}/"
            f"{self.wake_max * us:.1f} us",
            f"compute p50/p99/max {self.compute_p50 * us:.1f}/"
            f"{self.compute_p99 * us:.1f}/{self.compute_max * us:.1f} us "
            f"({self.law} law)",
            *self.notes,
        ]


@dataclass(frozen=True)
class LoopResult:
    """The report, the logs of the completed cycles, and what stopped the loop.

    Attributes:
        report: The :class:`LoopReport`.
        t: Arm time of each cycle's state [s], (K,).
        q, v: The state read, (K, nq) and (K, nv).
        tau: The torque written [N m], (K, nv) (saturated, with a limit).
        bound: The controller's bound, (K, nv), NaN where it returned None.
        error: The toolkit error that stopped the loop, or None: the
            reference's or the controller's (e.g. ``BoundViolation``), or an
            :class:`~toolkit.realtime.arm.ArmFault` (the arm stopped
            answering, blocked, or returned no state).
        commanded: The law's torque before the limit [N m], (K, nv) (the
            written one without a limit).
    """

    report: LoopReport
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    bound: np.ndarray
    error: ToolkitError | None = None
    commanded: np.ndarray | None = None

    def logs(self) -> dict:
        """Keyword arguments t, q, v, tau, bound for ``entry_from_logs``.

        Cycles with a stale input (a state time not after the previous one)
        are left out, so t increases; bound is None for a law without one.
        """
        keep = np.ones(len(self.t), dtype=bool)
        if len(self.t) > 1:
            keep[1:] = self.t[1:] > np.maximum.accumulate(self.t)[:-1]
        bound = None if np.isnan(self.bound).all() else self.bound[keep]
        return {
            "t": self.t[keep],
            "q": self.q[keep],
            "v": self.v[keep],
            "tau": self.tau[keep],
            "bound": bound,
        }


def _longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True in ``mask``."""
    if not mask.any():
        return 0
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return int((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max())


def _report(  # noqa: PLR0913 - the loop's records
    options, count, starts, ends, times, notes, clipped, law="python"
) -> LoopReport:
    period = options.period
    deadlines = np.arange(count) * period
    starts, ends = starts[:count], ends[:count]
    if not options.paced:  # no deadline to keep, none missed
        deadlines = np.full(count, np.inf)
    jitter = np.abs(np.diff(starts) - period) if count > 1 else np.zeros(1)
    compute = ends - starts if count else np.zeros(1)
    stale = times[1:count] <= times[: max(count - 1, 0)]
    missed = ends > deadlines + period
    if options.paced and count:
        wake = starts - deadlines
    else:
        wake = np.zeros(1)
    return LoopReport(
        planned=options.cycles,
        cycles=count,
        missed=int(np.sum(missed)),
        stale_inputs=int(np.sum(stale)),
        jitter_p50=float(np.percentile(jitter, 50)),
        jitter_p99=float(np.percentile(jitter, 99)),
        jitter_max=float(jitter.max()),
        compute_p50=float(np.percentile(compute, 50)),
        compute_p99=float(np.percentile(compute, 99)),
        wake_max=float(wake.max()),
        notes=tuple(notes),
        clipped=clipped,
        miss_run_max=_longest_run(missed),
        stale_run_max=_longest_run(stale),
        compute_max=float(compute.max()),
        wake_p50=float(np.percentile(wake, 50)),
        wake_p99=float(np.percentile(wake, 99)),
        law=law,
    )


#: What a cycle is doing, for the message of a cycle that does not end.
_PHASES = ("arm.read()", "reference.at()", "controller.compute()", "arm.write()",
           "controller.advance()")  # fmt: skip
_READ, _REFERENCE, _COMPUTE, _WRITE, _ADVANCE = range(5)


def _state(value: Any, cycle: int) -> tuple[float, np.ndarray, np.ndarray]:
    """``value`` as (t, q, v), or ArmFault naming what arm.read() returned."""
    try:
        t, q, v = value
    except (TypeError, ValueError):
        shown = type(value).__name__ if value is not None else "None"
        raise ArmFault(
            f"arm.read() returned {shown} at cycle {cycle}, not a state (t, q, v)"
        ) from None
    return t, q, v


class _Cycles:
    """The loop itself, run in a thread of its own, and what it has done."""

    def __init__(
        self,
        arm: ArmIO,
        controller: Law,
        reference: Reference,
        options: LoopOptions,
        limit: TorqueLimit | None,
        law: str = "python",
    ) -> None:
        self.arm, self.controller, self.reference = arm, controller, reference
        self.law = law  # which law runs, for the report
        self.options, self.limit = options, limit
        self.halt = False  # set by the watching thread: stop after this cycle
        self.busy_since = math.inf  # clock at the start of the cycle's work
        self.phase = _READ
        self.k = 0  # cycles completed
        self.started = False  # past the checks and the allocation
        self.error: BaseException | None = None
        self.notes: list[str] = []
        self.logs: tuple[np.ndarray, ...] | None = None
        self.nq = self.nv = 0

    def _first_state(self):
        """Read and check the arm's first state; the sizes of the logs."""
        arm = self.arm
        self.busy_since = time.perf_counter()
        t, q0, v0 = _state(arm.read(), 0)
        self.busy_since = math.inf
        nv = arm.nv
        q0, v0 = np.asarray(q0), np.asarray(v0)
        if q0.ndim != 1 or v0.shape != (nv,):
            raise ArmFault(
                f"arm.read() gave q of shape {q0.shape} and v of shape {v0.shape} "
                f"for a {nv}-joint arm; expected q (nq,) and v ({nv},)"
            )
        if not (isinstance(t, (int, float, np.floating)) and math.isfinite(t)):
            raise ArmFault(f"arm.read() gave the time {t!r}, not a finite number")
        return len(q0), nv

    def run(self) -> None:
        """The thread's body: checks, allocation, the cycles, hold."""
        try:
            self._run()
        except BaseException as err:  # handed to the watching thread
            self.error = err

    def _run(self) -> None:
        options, limit, arm = self.options, self.limit, self.arm
        try:
            nq, nv = self._first_state()
            self.nq, self.nv = nq, nv
            count = options.cycles
            size = 8 * count * (3 + nq + (4 if limit is None else 5) * nv)
            if size > MAX_LOG_BYTES:
                raise InvalidParameter(
                    f"run_loop: the logs of {count} cycles of a {nv}-joint arm "
                    f"would take {size / 2**20:.0f} MiB, more than "
                    f"{MAX_LOG_BYTES / 2**20:.0f} MiB; shorten the duration or "
                    "lower the rate"
                )
            if limit is not None and limit.limit.shape != (nv,):
                raise DimensionMismatch(
                    f"run_loop: limit has shape {limit.limit.shape} for a "
                    f"{nv}-joint arm; use TorqueLimit.from_model(model)"
                )
        except BaseException:
            arm.hold()
            raise
        times, starts, ends = np.zeros(count), np.zeros(count), np.zeros(count)
        q_log, v_log = np.zeros((count, nq)), np.zeros((count, nv))
        tau_log, bound_log = np.zeros((count, nv)), np.full((count, nv), np.nan)
        law_log = tau_log if limit is None else np.zeros((count, nv))
        self.logs = (times, starts, ends, q_log, v_log, tau_log, bound_log, law_log)
        self.started = True
        settings = options.settings
        scheduler = RealtimeSettings(settings.priority, settings.cpus, False)
        with realtime_settings(scheduler) as notes:
            self.notes = notes
            try:
                self._cycles(count)
            except ToolkitError as err:
                self.error = err
            finally:
                arm.hold()

    def _cycles(self, count: int) -> None:
        options, limit, controller = self.options, self.limit, self.controller
        period, spin, paced = options.period, options.spin, options.paced
        stale_limit = options.stale_limit
        stale_span = stale_limit * period if paced else 0.0
        assert self.logs is not None  # allocated by _run
        times, starts, ends, q_log, v_log, tau_log, bound_log, law_log = self.logs
        clock, sleep = time.perf_counter, time.sleep
        read, write = self.arm.read, self.arm.write
        at, compute, advance = self.reference.at, controller.compute, controller.advance
        last_t, fresh_at, stale_run = -math.inf, 0.0, 0
        origin = clock() + period
        for k in range(count):
            if self.halt:
                return
            deadline = origin + k * period
            remaining = deadline - clock()
            if paced and remaining > spin:
                sleep(remaining - spin)
            while paced and clock() < deadline:
                pass
            start = self.busy_since = clock()
            self.phase = _READ
            t, q, v = _state(read(), k)
            if self.halt:  # the watcher gave up on this read
                return
            if t > last_t:
                last_t, fresh_at, stale_run = t, start, 0
            else:
                stale_run += 1
                if stale_run >= stale_limit and start - fresh_at >= stale_span:
                    raise ArmFault(
                        f"the arm sent no new state for {stale_run} consecutive "
                        f"cycles ({1e3 * (start - fresh_at):.1f} ms, stale-input "
                        f"limit {stale_limit}): it stopped answering"
                    )
            self.phase = _REFERENCE
            q_d, v_d, a_d = at(t)
            self.phase = _COMPUTE
            out = compute(t, q, v, q_d, v_d, a_d)
            tau = out.tau if limit is None else limit.apply(out.tau)
            if self.halt:  # the watcher gave up: no command after its hold
                return
            self.phase = _WRITE
            write(tau)
            self.phase = _ADVANCE  # the law's state over the held period
            advance(period, None if limit is None else tau)  # as clipped
            ends[k] = clock() - origin
            self.busy_since = math.inf
            starts[k], times[k] = start - origin, t
            q_log[k], v_log[k], tau_log[k], law_log[k] = q, v, tau, out.tau
            if out.bound is not None:
                bound_log[k] = out.bound
            self.k = k + 1

    def stuck(self, now: float) -> bool:
        """True when the cycle under way has run longer than the timeout."""
        return now - self.busy_since > self.options.timeout

    def give_up(self) -> None:
        """Stop the cycles, record the fault, and hold (bounded) from here."""
        self.halt = True
        timeout = self.options.timeout
        where = _PHASES[self.phase] if self.started else "arm.read()"
        self.error = ArmFault(
            f"{where} did not return within {timeout:g} s (cycle {self.k}): the "
            "loop stopped and commanded zero torque"
        )
        holder = threading.Thread(target=self.arm.hold, daemon=True)
        holder.start()
        holder.join(timeout)

    def result(self) -> LoopResult:
        """The result of the cycles completed (copies: the thread may go on)."""
        k, options = self.k, self.options
        if self.logs is None:
            empty = np.zeros(0)
            logs: tuple[np.ndarray, ...] = (empty, empty, empty) + tuple(
                np.zeros((0, n)) for n in (self.nq, self.nv, self.nv, self.nv, self.nv)
            )
        else:
            logs = tuple(np.array(a[:k]) for a in self.logs)
        times, starts, ends, q_log, v_log, tau_log, bound_log, law_log = logs
        clipped = None
        if self.limit is not None:
            clipped = int(self.limit.clipped_joints(law_log).any(axis=1).sum())
        report = _report(options, k, starts, ends, times, self.notes, clipped, self.law)
        error = self.error if isinstance(self.error, ToolkitError) else None
        return LoopResult(
            report, times, q_log, v_log, tau_log, bound_log, error, law_log
        )


def run_loop(
    arm: ArmIO,
    controller: Law,
    reference: Reference,
    options: LoopOptions,
    limit: TorqueLimit | None = None,
    loop: str | None = None,
) -> LoopResult:
    """Drive ``arm`` with ``controller`` tracking ``reference`` at a fixed rate.

    Args:
        arm: The arm's I/O (:class:`~toolkit.realtime.ArmIO`), at its start.
        controller: A :class:`Law`: a toolkit controller, its
            :class:`~toolkit.sim.native_law.NativeLaw`, or a law of one's
            own in an :class:`OwnLaw`.
        reference: Anything with ``at(t)``: ``JointTrajectory`` or
            :class:`~toolkit.task.ik.stream.StreamingReference`.
        options: Rate, duration, spin, process settings, and the limits of
            a failing arm (``stale_limit``, ``timeout``).
        limit: The actuators' :class:`~toolkit.control.saturation.TorqueLimit`
            (e.g. ``TorqueLimit.from_model(model)``): the torque is clipped
            there before it is written, as the simulator saturates, and
            the report counts the cycles it clipped; None writes the law's
            torque as it is.
        loop: Which law a toolkit controller runs as: ``"native"`` (its
            compiled :class:`~toolkit.sim.native_law.NativeLaw`: C++ that
            no other Python thread interrupts), ``"python"``, or ``"auto"``
            (native when the law has a native version and the extension
            is built); None: the process's default loop
            (:func:`~toolkit.sim.loop.set_default_loop`, ``SMC_LOOP``,
            else auto). ``report.law`` says which ran; the controller's
            ``state`` is the native law's at the end.

    Returns:
        The :class:`LoopResult`; ``error`` holds the toolkit error that
        stopped the loop early, if any: the reference's or the
        controller's, or an :class:`~toolkit.realtime.arm.ArmFault` (the
        arm stopped answering for ``stale_limit`` cycles, a cycle did not
        end within ``timeout`` seconds, or ``arm.read`` returned no state).
        Other exceptions propagate, after the arm is told to hold zero
        torque; so does a Ctrl+C in the calling thread, after the cycle
        under way. After a timeout the cycles' (daemon) thread is left in the
        call that blocked; if that call ever returns, the thread ends there,
        writing no torque.

    Raises:
        DimensionMismatch: a limit for another number of joints than the arm's.
        InvalidParameter: logs larger than :data:`MAX_LOG_BYTES`; a
            controller that is not a :class:`Law`; ``loop="native"`` for a
            law without a native version (the message says why).
        ArmFault: the first ``arm.read`` is not a state of the arm's size.
    """
    law = choose_law(controller, loop)
    if isinstance(controller, (Controller, NativeLaw)):  # before any I/O: L Ts < 1
        controller.check_sampling(options.period)
    which = "native" if isinstance(law, NativeLaw) else "python"
    cycles = _Cycles(arm, law, reference, options, limit, which)
    memory = RealtimeSettings(freeze_gc=options.settings.freeze_gc)
    poll = min(0.05, options.timeout / 4)
    with realtime_settings(memory):
        thread = threading.Thread(target=cycles.run, name="run_loop", daemon=True)
        thread.start()
        try:
            while thread.is_alive():
                thread.join(poll)
                if thread.is_alive() and cycles.stuck(time.perf_counter()):
                    cycles.give_up()
                    break
        except BaseException:  # Ctrl+C or SIGTERM here: stop after the cycle
            cycles.halt = True
            thread.join(options.timeout)
            if thread.is_alive():
                cycles.give_up()
            raise
    error = cycles.error
    if error is not None and (
        not cycles.started or not isinstance(error, ToolkitError)
    ):
        raise error
    if isinstance(law, NativeLaw) and law is not controller and not thread.is_alive():
        law.write_state()  # the controller ends where its compiled law did
    return cycles.result()


def choose_law(controller: Any, loop: str | None = None) -> Law:
    """The law :func:`run_loop` calls each cycle for ``controller`` and ``loop``.

    A toolkit controller's :class:`~toolkit.sim.native_law.NativeLaw` for
    ``loop="native"``, and for ``"auto"`` when its law has a native version
    and the extension is built; else the controller itself (any other
    :class:`Law` too). None: the process's default loop.

    Raises:
        InvalidParameter: an unknown loop, a controller that is not a
            :class:`Law`, or ``"native"`` for a law without a native version.
    """
    choice = loop_choice(loop)
    if isinstance(controller, NativeLaw):
        return controller
    if not isinstance(controller, Law):
        raise InvalidParameter(
            f"run_loop: the controller ({type(controller).__name__}) has no "
            "compute(t, q, v, q_d, v_d, a_d) and advance(dt, applied); a law of "
            "your own runs as run_loop(arm, OwnLaw(law), ...)",
            fix=("controller", "OwnLaw(law)"),
        )
    if choice == "python":
        return controller
    reason = native_law_reason(controller)
    if reason is None:  # a toolkit controller with a native version
        return NativeLaw(controller)  # type: ignore[arg-type]
    if choice == "native":
        raise InvalidParameter(
            f"run_loop: the native law cannot run this controller: {reason}; "
            'loop="auto" runs it as the Python law',
            fix=("loop", "auto"),
        )
    if isinstance(controller, Controller):
        native.warn_once()  # not built or refused: said once per process
    return controller
