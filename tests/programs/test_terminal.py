"""run_program, the one wrapper of every program: pipes, full devices, signals.

Each case runs a small ``main`` in a child process (the wrapper installs
signal handlers and exits), with this checkout's toolkit.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).resolve().parents[2]

PROGRAM = """
import sys, time
from toolkit.cli.terminal import run_program

def main():
    {body}
    return 0

run_program(main, "in the test")
"""


def environment(buffered: bool = True) -> dict[str, str]:
    """This checkout's toolkit; stdout buffered as a user's (or not)."""
    env = {**os.environ, "PYTHONPATH": str(CHECKOUT)}
    env.pop("PYTHONUNBUFFERED", None)
    return env if buffered else {**env, "PYTHONUNBUFFERED": "1"}


def start(body: str, buffered: bool = True, **streams) -> subprocess.Popen:
    code = PROGRAM.format(body=body)
    return subprocess.Popen(
        [sys.executable, "-c", code],
        env=environment(buffered),
        stdin=subprocess.DEVNULL,
        **streams,
    )


def closed_pipe() -> int:
    read, write = os.pipe()
    os.close(read)
    return write


@pytest.mark.parametrize("buffered", [True, False], ids=["buffered", "unbuffered"])
def test_a_closed_pipe_exits_141_without_a_word(buffered):
    """1 MB to a pipe nobody reads any more: 141, nothing on stderr (no
    BrokenPipeError, no "Exception ignored" from the interpreter's flush)."""
    write = closed_pipe()
    process = start(
        "print('x' * 1_000_000)", buffered, stdout=write, stderr=subprocess.PIPE
    )
    os.close(write)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 141 and err == b"", err


def test_a_small_output_to_a_closed_pipe_is_caught_at_the_last_flush():
    """A line that sits in the buffer until exit: 141 too, quietly."""
    write = closed_pipe()
    process = start("print('one line')", stdout=write, stderr=subprocess.PIPE)
    os.close(write)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 141 and err == b"", err


@pytest.mark.parametrize("buffered", [True, False], ids=["buffered", "unbuffered"])
@pytest.mark.parametrize("size", [10, 1_000_000])
def test_a_full_device_is_one_line_and_exit_2(size, buffered):
    """stdout on /dev/full, whether the write fails in main or at the flush."""
    with open("/dev/full", "wb") as full:
        process = start(
            f"print('x' * {size})", buffered, stdout=full, stderr=subprocess.PIPE
        )
        _, err = process.communicate(timeout=120)
    assert process.returncode == 2, err
    assert err.decode() == (
        "error: writing the output failed: No space left on device "
        "(free some space or write elsewhere)\n"
    )


def test_an_interruption_with_output_pending_to_a_closed_pipe_is_one_line():
    """Ctrl+C while stdout holds unflushed text for a closed pipe: the one
    ``interrupted`` line and 130, nothing from the interpreter's flush."""
    write = closed_pipe()
    process = start(
        "print('pending'); raise KeyboardInterrupt",
        stdout=write,
        stderr=subprocess.PIPE,
    )
    os.close(write)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.decode() == "interrupted in the test\n"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
def test_a_signal_in_main_is_one_line(sig):
    """130 for Ctrl+C, 143 for SIGTERM, the output so far still written."""
    process = start(
        "print('started', flush=True); time.sleep(60)",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout.readline() == b"started\n"
    process.send_signal(sig)
    out, err = process.communicate(timeout=120)
    assert process.returncode == (130 if sig == signal.SIGINT else 143), err
    assert err.decode() == "interrupted in the test\n"


def test_an_ignored_sigint_stays_ignored():
    """A program started with SIGINT ignored (a shell's background job) keeps
    it so: the wrapper puts Python's Ctrl+C back only where it was on."""
    process = subprocess.Popen(
        [sys.executable, "-c", PROGRAM.format(body="print('started', flush=True); "
                                              "time.sleep(1.5)")],
        env=environment(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )  # fmt: skip
    assert process.stdout.readline() == b"started\n"
    time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 0 and err == b"", err


def test_a_broken_pipe_that_is_not_the_output_is_not_hidden():
    """A BrokenPipeError from another pipe (a child process that died) while
    stdout's reader is still there is no quiet 141: it stays an error."""
    body = (
        "import os; r, w = os.pipe(); os.close(r); "
        "os.write(w, b'x')  # EPIPE, stdout untouched"
    )
    process = start(body, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, err = process.communicate(timeout=120)
    assert process.returncode not in (0, 141), err
    assert b"BrokenPipeError" in err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
def test_a_signal_inside_an_extension_import_is_one_line(sig):
    """A signal while a native module initialises reaches the program as an
    ImportError caused by it (``import mujoco`` under SIGTERM): still one line,
    130 or 143, no traceback."""
    stop = "Terminated()" if sig == signal.SIGTERM else "KeyboardInterrupt()"
    body = (
        "from toolkit.cli.terminal import Terminated\n"
        "    try:\n"
        f"        raise {stop}\n"
        "    except KeyboardInterrupt as err:\n"
        "        try:\n"
        '            raise ImportError("initialization failed") from err\n'
        "        except ImportError as failed:\n"
        '            raise ImportError("MuJoCo is not installed") from failed'
    )
    process = start(body, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, err = process.communicate(timeout=60)
    assert err.decode() == "interrupted in the test\n"
    assert process.returncode == (143 if sig == signal.SIGTERM else 130)


def test_an_import_error_of_its_own_is_not_an_interruption():
    """An ImportError without a signal behind it stays an error (traceback, 1)."""
    process = start('raise ImportError("no such module")', stderr=subprocess.PIPE)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 1 and b"ImportError: no such module" in err
