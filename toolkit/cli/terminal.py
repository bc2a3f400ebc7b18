"""What the command-line programs do at the terminal: errors, progress, signals."""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import select
import signal
import sys
from collections.abc import Callable, Sequence
from types import TracebackType

from ..exceptions import SchedulerUnreachable, ToolkitError

#: How the command lines spell the parameters an error's ``fix`` names.
FLAGS = {
    "lock": "--lock",
    "frame": "--ee-frame",
    "robot": "--robot",
    "host": "--viewer-host",
    "package_dirs": "--package-dir",
    "workers": "--workers",
    "list_keys": "--list-keys",
}


def fail(err: ToolkitError) -> int:
    """Print ``error: <one line>`` on stderr and return exit status 2.

    An error that names its fix gets the option that applies it, e.g.
    ``(use --lock base)``.
    """
    text = " ".join(str(err).split())
    if isinstance(err, SchedulerUnreachable):
        text = f"--scheduler {text}"
    fix = getattr(err, "fix", None)
    if fix is not None and fix[0] in FLAGS:
        text += f" (use {' '.join(filter(None, (FLAGS[fix[0]], fix[1])))})"
    print(f"error: {text}", file=sys.stderr)
    return 2


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is so it stops like Ctrl+C."""


def on_sigterm() -> None:
    """Make SIGTERM raise :class:`Terminated` (exit 143) in the main thread."""

    def handler(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, handler)


class Interrupted(Exception):
    """A run stopped by Ctrl+C or SIGTERM: which controller, at what time."""

    def __init__(self, controller: str, time: float):
        """Store where the run stopped."""
        self.controller = controller
        self.time = time
        super().__init__(f"{controller} stopped at t = {time:.3f} s (simulated)")

    @property
    def exit_code(self) -> int:
        """143 after SIGTERM, 130 after Ctrl+C."""
        return 143 if isinstance(self.__context__, Terminated) else 130


#: Exit status when stdout was closed before the program had written it all
#: (``prog | head -1``): 128 + SIGPIPE, what a shell reports for a program the
#: signal ended. Nothing is printed: the reader left on purpose.
EXIT_PIPE = 141

#: errno values of a write to a device or file system that is full.
FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def _say(line: str) -> None:
    """Print one line on stderr, unless stderr is gone too (a closed pipe)."""
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)


def _reader_gone() -> bool:
    """Whether stdout's or stderr's reader has closed its end (a pipe, a socket)."""
    try:
        poll = select.poll()
        for stream in (sys.stdout, sys.stderr):
            poll.register(stream.fileno(), select.POLLOUT)
        return any(
            event & (select.POLLERR | select.POLLHUP) for _, event in poll.poll(0)
        )
    except (OSError, ValueError, AttributeError):  # closed, or not a file
        return True


def _flushed() -> bool:
    """Flush stdout; False when it cannot take the rest (closed, full)."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        return False
    return True


def _drop_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush cannot fail."""
    with contextlib.suppress(OSError, ValueError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)


def _interruption(err: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl+C or SIGTERM behind ``err``, if its causes hold one.

    A signal that arrives while an extension module initialises (``import
    mujoco`` takes a second) reaches the program as an ``ImportError`` whose
    cause is the interruption.
    """
    seen: set[int] = set()
    cause: BaseException | None = err
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return None


def _interrupted(stop: KeyboardInterrupt, stage: str) -> int:
    """Say where the program stopped; its exit status (130 or 143)."""
    _say(f"interrupted {stage}".rstrip())
    return 143 if isinstance(stop, Terminated) else 130


def run_program(main: Callable[[], int], stage: str = "") -> None:
    """Run a command-line ``main`` and exit with its status.

    SIGTERM ends it like Ctrl+C (:func:`on_sigterm`); an interruption that
    ``main`` did not handle itself prints one line and exits 130 (Ctrl+C) or
    143 (SIGTERM). Its output goes through here too: stdout is flushed
    before the exit, a closed pipe (``prog | head -1``) ends the program
    quietly with :data:`EXIT_PIPE` (141), and a full device (``prog >
    /dev/full``, a full disk) prints one line and exits 2.

    Args:
        main: The program; returns its exit status.
        stage: What was interrupted, for the message (e.g. "before the run").
    """
    on_sigterm()
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        # Python's own Ctrl+C (KeyboardInterrupt), in place of a script's
        # guard for the time its imports took.
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        code = main()
        sys.stdout.flush()
    except KeyboardInterrupt as stop:
        code = _interrupted(stop, stage)
    except BrokenPipeError:
        if not _reader_gone():
            raise  # another pipe than the output's: not the reader leaving
        code = EXIT_PIPE
    except OSError as err:
        if err.errno not in FULL:
            raise
        where = f" {err.filename}" if err.filename else ""
        _say(
            f"error: writing the output{where} failed: {err.strerror} "
            "(free some space or write elsewhere)"
        )
        code = 2
    except Exception as err:  # a native module's import turns a signal into one
        behind = _interruption(err)
        if behind is None:
            raise
        code = _interrupted(behind, stage)
    for sig in (signal.SIGINT, signal.SIGTERM):  # the work is over: exiting
        signal.signal(sig, signal.SIG_IGN)
    if code == EXIT_PIPE or not _flushed():
        _drop_stdout()  # what is left in its buffer has nowhere to go
    sys.exit(code)


def add_execution_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers``, ``--scheduler``, ``--connect-timeout`` (sweep, tune)."""
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local Dask worker processes, one thread each; 0 runs in this "
        "process without Dask (default: %(default)s, the CPU count)",
    )
    parser.add_argument(
        "--scheduler",
        default=os.environ.get("DASK_SCHEDULER_ADDRESS"),
        help="address of a running Dask scheduler (tcp://HOST:PORT) instead of "
        "a local cluster (default: $DASK_SCHEDULER_ADDRESS if set)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=5.0,
        help="seconds to wait for --scheduler (default: %(default)s)",
    )


def fix_negative_values(
    argv: Sequence[str] | None, options: Sequence[str]
) -> list[str]:
    """Join ``--opt -1,0`` into ``--opt=-1,0`` so argparse takes the value.

    argparse reads a value that starts with a minus sign as an option unless
    it looks like a plain negative number.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    out: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        if (
            arg in options
            and i + 1 < len(args)
            and args[i + 1].startswith("-")
            and not args[i + 1].startswith("--")
        ):
            out.append(f"{arg}={args[i + 1]}")
            i += 2
            continue
        out.append(arg)
        i += 1
    return out


class ProgressBar:
    """tqdm progress on stderr in control steps, only when stderr is a terminal.

    Shown after ``delay`` [s] of wall time (tqdm's ``delay``), so short runs
    print nothing extra; piped output never sees it. A bar that was shown
    ends on its final count and a newline, so the next line starts clean.
    """

    def __init__(self, total: int, label: str, delay: float = 2.0):
        """Prepare a bar over ``total`` control steps."""
        self.total = total
        self.label = label
        self.simulated_time = 0.0
        self._dt = 0.0
        self._bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, desc=label, unit="step", delay=delay, file=sys.stderr
            )

    def describe(self, name: str, dt: float) -> None:
        """Start the next run (controller ``name``, control period ``dt`` [s])."""
        self._dt = dt
        self.simulated_time = 0.0
        if self._bar is not None:
            # No refresh: that would draw the bar at 0 % before its delay,
            # and tqdm's close() then leaves it without a newline.
            self._bar.set_description(name, refresh=False)

    def advance(self, steps: int, k: int) -> None:
        """``steps`` more control steps done; the run is at step k."""
        self.simulated_time = k * self._dt
        if self._bar is not None:
            self._bar.update(steps)

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        bar = self._bar
        if bar is None:
            return
        shown = bar.last_print_t >= bar.start_t + bar.delay
        if shown:
            bar.refresh()  # the final count, whatever the refresh interval
        bar.close()  # leaves a shown bar with its newline, clears nothing else
