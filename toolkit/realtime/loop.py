r"""The fixed-rate loop: absolute deadlines, sleep then spin, a report at the end.

Cycle k starts at the deadline t_0 + k T (T = 1 / rate): the loop sleeps
until ``spin`` before it, then spins on ``time.perf_counter`` to it, reads
the arm, asks the reference for (q_d, q̇_d, q̈_d) at the arm's time, calls the
controller, saturates the torque (an optional
:class:`~toolkit.control.saturation.TorqueLimit`, the simulator's
saturation; the cycles it clipped are counted), writes it and advances a
stateful law's state over the period. A cycle that ends after the next deadline
is *missed*: it is counted and the next cycle starts at once, so every
planned cycle runs and the schedule never drifts. The loop ends after its
cycles, or at the first toolkit error of the reference or the controller
(e.g. :class:`~toolkit.exceptions.BoundViolation`), which the result holds;
either way the arm is told to hold zero torque. Buffers are allocated
before the first cycle; the garbage collector is frozen inside it
(:func:`~toolkit.realtime.realtime_settings`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..control.controller import Controller
from ..control.saturation import TorqueLimit
from ..exceptions import DimensionMismatch, InvalidParameter, ToolkitError
from .arm import ArmIO
from .scheduling import RealtimeSettings, realtime_settings


class Reference(Protocol):
    """A desired trajectory that can be asked for any time."""

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, q̇_d, q̈_d) at t [s]."""


class Law(Protocol):
    """The controller contract of docs/own_loop.md.

    A law with state (a toolkit controller) also has ``advance(dt)``, which
    the loop calls once a cycle after the write, with dt the period.
    """

    def compute(self, t, q, v, q_d, v_d, a_d):  # noqa: D102 (the contract)
        ...


@dataclass(frozen=True)
class LoopOptions:
    """Rate and length of the loop, and the process settings inside it.

    Attributes:
        rate: Cycles per second [Hz], > 0.
        duration: Length [s], > 0; the loop runs round(duration x rate) cycles.
        spin: Time before each deadline spent spinning instead of sleeping
            [s], >= 0 (the sleep's wake-up latency; 200 µs here).
        settings: GC, priority and affinity (:class:`RealtimeSettings`).
        paced: Wait for each deadline (default); False starts each cycle
            as soon as the previous one ends, for a simulated arm whose
            time is its own (``InProcessArm``): the same cycles and logs,
            as fast as the machine goes (no deadline is then missed; the
            jitter and compute figures describe that unpaced run).
    """

    rate: float = 1000.0
    duration: float = 1.0
    spin: float = 2e-4
    settings: RealtimeSettings = field(default_factory=RealtimeSettings)
    paced: bool = True

    def __post_init__(self):
        """Validate."""
        for name in ("rate", "duration"):
            value = getattr(self, name)
            if not (
                isinstance(value, (int, float)) and math.isfinite(value) and value > 0
            ):
                raise InvalidParameter(
                    f"LoopOptions.{name} must be finite and > 0, got {value!r}"
                )
        if not (math.isfinite(self.spin) and 0.0 <= self.spin):
            raise InvalidParameter(
                f"LoopOptions.spin must be >= 0 s, got {self.spin!r}"
            )
        if self.cycles < 1:
            raise InvalidParameter(
                f"LoopOptions: duration x rate = {self.duration * self.rate:g} is "
                "less than one cycle"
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

    @property
    def miss_fraction(self) -> float:
        """Fraction of missed cycles, missed / cycles (0 for no cycle)."""
        return self.missed / self.cycles if self.cycles else 0.0

    def lines(self) -> list[str]:
        """The report as text lines, for a program to print."""
        us = 1e6
        return [
            f"cycles {self.cycles}/{self.planned}, missed deadlines {self.missed} "
            f"({100 * self.miss_fraction:.2f} %), stale inputs {self.stale_inputs}"
            + ("" if self.clipped is None else f", clipped cycles {self.clipped}"),
            f"period jitter p50/p99/max {self.jitter_p50 * us:.1f}/"
            f"{self.jitter_p99 * us:.1f}/{self.jitter_max * us:.1f} us, start "
            f"latency max {self.wake_max * us:.1f} us",
            f"compute p50/p99 {self.compute_p50 * us:.1f}/"
            f"{self.compute_p99 * us:.1f} us",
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
        error: The toolkit error that stopped the loop, or None.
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


def _report(options, count, starts, ends, times, notes, clipped) -> LoopReport:
    period = options.period
    deadlines = np.arange(count) * period
    starts, ends = starts[:count], ends[:count]
    if not options.paced:  # no deadline to keep, none missed
        deadlines = np.full(count, np.inf)
    jitter = np.abs(np.diff(starts) - period) if count > 1 else np.zeros(1)
    compute = ends - starts if count else np.zeros(1)
    stale = int(np.sum(times[1:count] <= times[: max(count - 1, 0)]))
    return LoopReport(
        planned=options.cycles,
        cycles=count,
        missed=int(np.sum(ends > deadlines + period)),
        stale_inputs=stale,
        jitter_p50=float(np.percentile(jitter, 50)),
        jitter_p99=float(np.percentile(jitter, 99)),
        jitter_max=float(jitter.max()),
        compute_p50=float(np.percentile(compute, 50)),
        compute_p99=float(np.percentile(compute, 99)),
        wake_max=float((starts - deadlines).max()) if options.paced and count else 0.0,
        notes=tuple(notes),
        clipped=clipped,
    )


def run_loop(
    arm: ArmIO,
    controller: Law,
    reference: Reference,
    options: LoopOptions,
    limit: TorqueLimit | None = None,
) -> LoopResult:
    """Drive ``arm`` with ``controller`` tracking ``reference`` at a fixed rate.

    Args:
        arm: The arm's I/O (:class:`~toolkit.realtime.ArmIO`), at its start.
        controller: Anything with the ``compute(t, q, v, q_d, v_d, a_d)``
            contract (a toolkit controller).
        reference: Anything with ``at(t)``: ``JointTrajectory`` or
            :class:`~toolkit.task.streaming.StreamingReference`.
        options: Rate, duration, spin and process settings.
        limit: The actuators' :class:`~toolkit.control.saturation.TorqueLimit`
            (e.g. ``TorqueLimit.from_model(model)``): the torque is clipped
            there before it is written, as the simulator saturates, and
            the report counts the cycles it clipped; None writes the law's
            torque as it is.

    Returns:
        The :class:`LoopResult`; ``error`` holds the toolkit error that
        stopped the loop early, if any (other exceptions propagate, after
        the arm is told to hold zero torque).

    Raises:
        DimensionMismatch: a limit for another number of joints than the arm's.
    """
    count, period, spin = options.cycles, options.period, options.spin
    if isinstance(controller, Controller):  # before any I/O: L Ts < 1 and such
        controller.check_sampling(period)
    q0 = arm.read()[1]
    nq, nv = len(q0), arm.nv
    if limit is not None and limit.limit.shape != (nv,):
        raise DimensionMismatch(
            f"run_loop: limit has shape {limit.limit.shape} for a {nv}-joint arm; "
            "use TorqueLimit.from_model(model)"
        )
    paced, advance = options.paced, getattr(controller, "advance", None)
    # A toolkit law is told the clipped torque (ISMC's anti-windup); a law of
    # one's own keeps the contract's advance(dt).
    told = limit is not None and isinstance(controller, Controller)
    times, starts, ends = np.zeros(count), np.zeros(count), np.zeros(count)
    q_log, v_log = np.zeros((count, nq)), np.zeros((count, nv))
    tau_log, bound_log = np.zeros((count, nv)), np.full((count, nv), np.nan)
    law_log = tau_log if limit is None else np.zeros((count, nv))
    clock, sleep = time.perf_counter, time.sleep
    read, write, at, compute = arm.read, arm.write, reference.at, controller.compute
    error: ToolkitError | None = None
    k = 0
    with realtime_settings(options.settings) as notes:
        origin = clock() + period
        try:
            for k in range(count):
                deadline = origin + k * period
                remaining = deadline - clock()
                if paced and remaining > spin:
                    sleep(remaining - spin)
                while paced and clock() < deadline:
                    pass
                start = clock()
                t, q, v = read()
                q_d, v_d, a_d = at(t)
                out = compute(t, q, v, q_d, v_d, a_d)
                tau = out.tau if limit is None else limit.apply(out.tau)
                write(tau)
                if told:  # a toolkit law, over the held period, as clipped
                    advance(period, tau)  # type: ignore[misc]
                elif advance is not None:  # a stateful law, over the held period
                    advance(period)
                ends[k] = clock() - origin
                starts[k], times[k] = start - origin, t
                q_log[k], v_log[k], tau_log[k], law_log[k] = q, v, tau, out.tau
                if out.bound is not None:
                    bound_log[k] = out.bound
            k = count
        except ToolkitError as err:
            error = err
        finally:
            arm.hold()
    clipped = None
    if limit is not None:
        clipped = int(limit.clipped_joints(law_log[:k]).any(axis=1).sum())
    report = _report(options, k, starts, ends, times, notes, clipped)
    return LoopResult(
        report,
        times[:k],
        q_log[:k],
        v_log[:k],
        tau_log[:k],
        bound_log[:k],
        error,
        law_log[:k],
    )
