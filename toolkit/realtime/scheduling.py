"""Process settings of a real-time loop: GC, SCHED_FIFO priority, CPU affinity.

:func:`realtime_settings` applies them for the duration of a ``with`` block
and restores the previous ones after, whatever happens inside. What the
operating system refuses (no permission for SCHED_FIFO, a CPU not in the
process's set) is not an error: it becomes one line in the notes the block
yields, which the loop's report carries and a program may print.
"""

from __future__ import annotations

import gc
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from ..exceptions import InvalidParameter


@dataclass(frozen=True)
class RealtimeSettings:
    """What to ask of the operating system for the loop.

    Attributes:
        priority: SCHED_FIFO priority 1..99, or None to keep the scheduler.
        cpus: CPUs to pin the process to (e.g. an isolated core), or None.
        freeze_gc: Collect, freeze and disable the garbage collector inside
            the loop (re-enabled after).
    """

    priority: int | None = None
    cpus: tuple[int, ...] | None = None
    freeze_gc: bool = True

    def __post_init__(self):
        """Validate the priority and the CPU numbers."""
        p = self.priority
        if p is not None and (isinstance(p, bool) or int(p) != p or not 1 <= p <= 99):
            raise InvalidParameter(
                f"RealtimeSettings.priority must be an integer in 1..99 or None, "
                f"got {p!r}"
            )
        if self.cpus is not None:
            cpus = tuple(self.cpus)
            if not cpus or any(
                isinstance(c, bool) or int(c) != c or c < 0 for c in cpus
            ):
                raise InvalidParameter(
                    f"RealtimeSettings.cpus must be CPU numbers >= 0, got {self.cpus!r}"
                )
            object.__setattr__(self, "cpus", tuple(int(c) for c in cpus))


def _set_priority(priority: int, notes: list[str]):
    """SCHED_FIFO at ``priority``; returns the (policy, param) to restore."""
    if not hasattr(os, "sched_setscheduler"):
        notes.append("SCHED_FIFO not available on this platform; normal priority")
        return None
    previous = (os.sched_getscheduler(0), os.sched_getparam(0))
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as err:
        notes.append(
            f"SCHED_FIFO priority {priority} not permitted ({err.strerror}): running "
            "at normal priority; allow it with CAP_SYS_NICE or an rtprio limit"
        )
        return None
    return previous


def _set_affinity(cpus: tuple[int, ...], notes: list[str]):
    """Pin to ``cpus``; returns the CPU set to restore."""
    if not hasattr(os, "sched_setaffinity"):
        notes.append("CPU affinity not available on this platform; not pinned")
        return None
    previous = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, set(cpus))
    except OSError as err:
        notes.append(
            f"CPU affinity {sorted(cpus)} refused ({err.strerror}): not pinned"
        )
        return None
    return previous


@contextmanager
def realtime_settings(settings: RealtimeSettings) -> Iterator[list[str]]:
    """Apply ``settings`` inside the block; yield the notes of what was refused.

    The garbage collector is collected, frozen and disabled (objects made
    before the loop are never scanned again, none is collected inside it),
    then unfrozen and re-enabled as it was. Scheduler and affinity are
    restored to what they were.
    """
    notes: list[str] = []
    gc_was_enabled = gc.isenabled()
    priority = affinity = None
    try:
        if settings.cpus is not None:
            affinity = _set_affinity(settings.cpus, notes)
        if settings.priority is not None:
            priority = _set_priority(settings.priority, notes)
        if settings.freeze_gc:
            gc.collect()
            gc.freeze()
            gc.disable()
        yield notes
    finally:
        if settings.freeze_gc:
            gc.unfreeze()
            if gc_was_enabled:
                gc.enable()
        if priority is not None:
            os.sched_setscheduler(0, *priority)
        if affinity is not None:
            os.sched_setaffinity(0, affinity)
