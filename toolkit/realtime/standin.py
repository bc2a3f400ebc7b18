"""An arm stand-in in another process: MuJoCo on its own clock, shared memory.

:class:`StandInArm` starts a process that owns a
:class:`~toolkit.mujoco.MuJoCoPlant` and steps it every ``dt`` on absolute
deadlines of its own, as a robot's controller box does: at each tick it
takes the latest torque command, holds it over one step and publishes the
new state (t, q, v). The loop's side (this object) reads the latest state
and writes commands; both directions go through one shared-memory block
guarded by sequence counters (a seqlock: a reader retries while a write is
under way). The clock starts at the first command, half a period later,
so a state is published between two of the loop's cycles.

Watchdog: a command older than ``watchdog`` seconds of the arm's time (the
loop stopped, or is late) is replaced by zero torque, and counted as a trip
unless it was zero already (the loop's final ``hold``).

The stand-in dies with the process that started it: it checks its parent
every tick (and while it waits for the first command), and when the parent
is gone (SIGKILL, SIGTERM, a crash) it unlinks the shared-memory block and
exits, so neither a process nor a ``/dev/shm`` segment is left behind. A
read that finds the stand-in dead raises :class:`~toolkit.realtime.arm.ArmFault`.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import signal
import time
from collections.abc import Iterator
from multiprocessing import shared_memory
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidParameter, ToolkitError
from .arm import ArmFault
from .scheduling import RealtimeSettings

if TYPE_CHECKING:
    from ..robot.model import PinocchioModel

#: Shortest step of the stand-in [s] (100 kHz).
MIN_DT = 1e-5

# Control words at the start of the block.
_STOP, _READY, _STARTED, _TRIPS, _TICKS, _LATE, _REFUSED, _CONTROL = range(8)


class _Layout:
    """Offsets: control words, state [seq, t, q, v], command [seq, t, tau]."""

    def __init__(self, nq: int, nv: int):
        self.nq, self.nv = nq, nv
        self.state = _CONTROL
        self.command = self.state + 2 + nq + nv
        self.size = self.command + 2 + nv

    def views(self, buffer) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(control, state, command) float64 views of the block."""
        block = np.ndarray((self.size,), dtype=np.float64, buffer=buffer)
        return (
            block[: self.state],
            block[self.state : self.command],
            block[self.command :],
        )


def _publish(record: np.ndarray, values: tuple) -> None:
    """Seqlock write: odd counter, the values, even counter."""
    record[0] += 1.0
    i = 1
    for value in values:
        size = np.size(value)
        record[i : i + size] = value
        i += size
    record[0] += 1.0


#: Tries of a seqlock read before it gives up (a writer killed mid-write
#: leaves the counter odd for good): some 10 ms.
_TRIES = 10_000


def _snapshot(record: np.ndarray, tries: int = _TRIES) -> np.ndarray | None:
    """Seqlock read: a copy taken while no write was under way.

    None when no consistent copy came within ``tries`` (the writer stopped
    in the middle of a write, or is that slow): the reader keeps what it
    had, and never spins forever.
    """
    for _ in range(tries):
        before = record[0]
        copy = record[1:].copy()
        if before == record[0] and before % 2.0 == 0.0:
            return copy
    return None


def _wait(deadline: float, spin: float) -> None:
    remaining = deadline - time.perf_counter()
    if remaining > spin:
        time.sleep(remaining - spin)
    while time.perf_counter() < deadline:
        pass


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread while the stand-in process starts.

    A terminal's Ctrl+C goes to the whole process group: the stand-in would
    die of it with a traceback of its own. A signal mask is inherited across
    fork and exec, so the stand-in keeps SIGINT blocked for good and is
    stopped by :meth:`StandInArm.close`, which the loop's process runs (a
    SIGINT that arrives in the meantime is delivered here once unblocked).
    No handler is installed. (multiprocessing's resource tracker, which
    unblocks SIGINT after it starts, is already running: the shared block
    registered with it.)
    """
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


def _serve(
    name: str,
    robot: tuple,
    nq: int,
    nv: int,
    start: tuple,
    timing: tuple,
    parent: int,
):
    """The stand-in process: attach the block, run the arm, detach."""
    shm = shared_memory.SharedMemory(name=name)
    orphaned = False
    try:
        orphaned = _tick(shm, robot, nq, nv, start, timing, parent)
    finally:
        shm.close()
        if orphaned or os.getppid() != parent:  # its creator cannot unlink it
            try:
                shm.unlink()
            except OSError:
                pass


def _tick(
    shm, robot: tuple, nq: int, nv: int, start: tuple, timing: tuple, parent: int
) -> bool:
    """The stand-in's loop; True when it ended because its parent died.

    (The views of the block die with this frame.)
    """
    from ..mujoco import MuJoCoPlant
    from ..robot.model import PinocchioModel

    urdf, package_dirs, lock = robot
    q0, v0 = start
    dt, watchdog, spin, priority = timing
    control, state, command = _Layout(nq, nv).views(shm.buf)
    if priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, AttributeError):
            control[_REFUSED] = 1.0
    gc.collect()
    gc.freeze()
    gc.disable()
    plant = MuJoCoPlant(PinocchioModel.from_urdf(urdf, package_dirs, lock))
    plant.reset(q0, v0)
    _publish(state, (0.0, q0, v0))
    control[_READY] = 1.0
    getppid = os.getppid
    while command[0] == 0.0 and not control[_STOP]:
        if getppid() != parent:
            return True
        time.sleep(1e-4)  # the clock starts at the first command
    origin = time.perf_counter() + dt / 2
    control[_STARTED] = 1.0
    zero, t, k = np.zeros(nv), 0.0, 0
    last = np.zeros(1 + nv)  # the last command read: stamp, tau
    while not control[_STOP]:
        if getppid() != parent:  # the loop's process died: so does the arm
            return True
        deadline = origin + k * dt
        _wait(deadline, spin)
        if time.perf_counter() > deadline + dt / 2:
            control[_LATE] += 1.0
        received = _snapshot(command)
        if received is None:  # the loop stopped mid-write: the last command
            received = last
        last = received
        tau = received[1:]
        if t - received[0] > watchdog:
            if tau.any():  # a stale zero command (after hold) is no trip
                control[_TRIPS] += 1.0
            tau = zero
        q, v = plant.step(t, tau, dt)
        k += 1
        t = k * dt
        _publish(state, (t, q, v))
        control[_TICKS] = k
    return False


class StandInArm:
    """The arm stand-in: an :class:`~toolkit.realtime.ArmIO` over shared memory.

    Use it as a context manager (or call :meth:`close`): the process is
    stopped and joined and the shared memory unlinked whatever happens.

    Args:
        model: The robot, loaded from a URDF (the stand-in reloads it).
        q0: Start configuration, shape (nq,).
        v0: Start velocity [rad/s], shape (nv,).
        dt: The arm's step [s], > 0 (its clock, like a robot's 1 kHz).
        watchdog: Largest age [s] of a command before the arm applies zero
            torque instead; default 2.5 dt.
        spin: Spin before each of the arm's ticks [s].
        priority: SCHED_FIFO priority 1..99 of the stand-in process, or None
            (a refusal is noted in :attr:`notes`, not raised).
        start_timeout: Wall time [s] allowed for the process to start.

    Raises:
        InvalidParameter: bad dt or watchdog, a model without URDF.
        ToolkitError: the process did not start (its error is on stderr).
    """

    def __init__(
        self,
        model: PinocchioModel,
        q0: np.ndarray,
        v0: np.ndarray,
        dt: float = 1e-3,
        watchdog: float | None = None,
        spin: float = 1e-4,
        priority: int | None = None,
        start_timeout: float = 60.0,
    ):
        """Create the block, start the process and wait until it is ready."""
        if not dt >= MIN_DT:
            raise InvalidParameter(f"StandInArm.dt must be >= {MIN_DT:g} s, got {dt!r}")
        watchdog = 2.5 * dt if watchdog is None else float(watchdog)
        if not watchdog > 0.0:
            raise InvalidParameter(
                f"StandInArm.watchdog must be > 0 s, got {watchdog!r}"
            )
        if model.urdf_path is None:
            raise InvalidParameter("StandInArm needs a model loaded from a URDF file")
        self.dt, self.watchdog = float(dt), watchdog
        self._nv = model.nv
        layout = _Layout(model.nq, model.nv)
        self._shm: shared_memory.SharedMemory | None = shared_memory.SharedMemory(
            create=True, size=8 * layout.size
        )
        self.name = self._shm.name
        self._control, self._state, self._command = layout.views(self._shm.buf)
        self._control[:] = 0.0
        self._state[:] = 0.0
        self._command[:] = 0.0
        self._nq = model.nq
        self._zero = np.zeros(model.nv)
        self._last_t = 0.0
        self._last_state = np.zeros(1 + model.nq + model.nv)
        self.diagnostics: dict[str, int] = {}
        self._notes: list[str] = []
        robot = (str(model.urdf_path), model.package_dirs, model.locked_joints)
        start = (np.array(q0, dtype=float), np.array(v0, dtype=float))
        context = multiprocessing.get_context("spawn")
        self._process = context.Process(
            target=_serve,
            args=(
                self.name,
                robot,
                model.nq,
                model.nv,
                start,
                (self.dt, watchdog, spin, RealtimeSettings(priority).priority),
                os.getpid(),
            ),
            daemon=True,
        )
        try:
            with _sigint_blocked():  # the stand-in never sees a Ctrl+C
                self._process.start()
            limit = time.monotonic() + start_timeout
            while not self._control[_READY]:
                if not self._process.is_alive() or time.monotonic() > limit:
                    raise ToolkitError(
                        f"the arm stand-in did not start (exit code "
                        f"{self._process.exitcode}); its error is on stderr"
                    )
                time.sleep(1e-3)
        except BaseException:
            self.close()
            raise

    @property
    def nv(self) -> int:
        """Number of actuated joints."""
        return self._nv

    @property
    def alive(self) -> bool:
        """True while the stand-in process runs."""
        return self._process.is_alive()

    def read(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The latest published state (t, q, v).

        Raises:
            ArmFault: the state did not change since the last read and the
                stand-in process is dead (killed, or it failed).
        """
        values = _snapshot(self._state)
        if values is None:  # the stand-in stopped mid-write: the last state
            values = self._last_state
        self._last_state = values
        t = float(values[0])
        if t == self._last_t and self._shm is not None:
            if not self._process.is_alive():
                raise ArmFault(
                    f"the arm stand-in died (exit code {self._process.exitcode}) "
                    f"at t = {t:.3f} s"
                )
        self._last_t = t
        return t, values[1 : 1 + self._nq], values[1 + self._nq :]

    def write(self, tau: np.ndarray) -> None:
        """Publish the command tau [N m], stamped with the last state's time."""
        _publish(self._command, (self._last_t, tau))

    def hold(self) -> None:
        """Command zero torque."""
        _publish(self._command, (self._last_t, self._zero))

    @property
    def notes(self) -> list[str]:
        """What the operating system refused the stand-in (its priority)."""
        if self._shm is not None and self._control[_REFUSED]:
            self._notes = ["the stand-in's SCHED_FIFO priority was refused"]
        return list(self._notes)

    def counters(self) -> dict[str, int]:
        """The arm's ticks, watchdog trips (zero torque) and late ticks so far."""
        control = self._control
        return {
            "ticks": int(control[_TICKS]),
            "watchdog_trips": int(control[_TRIPS]),
            "late_ticks": int(control[_LATE]),
        }

    def close(self) -> None:
        """Stop and join the process, then release and unlink the block."""
        if self._shm is None:
            return
        try:
            self.diagnostics = self.counters()
            self._notes = self.notes
            self._control[_STOP] = 1.0
            if self._process.pid is not None:
                self._process.join(timeout=5.0)
                if self._process.is_alive():
                    self._process.kill()
                    self._process.join(timeout=5.0)
        finally:
            del self._control, self._state, self._command
            self._shm.close()
            self._shm.unlink()
            self._shm = None

    def __enter__(self) -> StandInArm:
        """The arm itself."""
        return self

    def __exit__(self, *exc) -> None:
        """Close, whatever happened."""
        self.close()
