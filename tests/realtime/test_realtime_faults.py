"""The real-time runner fails safe: a silent, blocked, dead or lying arm stops it.

And its report counts what happened: misses, their longest run, stale
inputs, clipped cycles, latencies; counts are bounded before allocating.
The stand-in dies with the process that started it and leaves no
``/dev/shm`` segment.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

if not os.environ.get("SMC_REQUIRE_MUJOCO"):
    pytest.importorskip("mujoco")

from tests.support.programs import EXAMPLES, spawned_children
from toolkit.control.saturation import TorqueLimit
from toolkit.exceptions import InvalidParameter
from toolkit.mujoco import MuJoCoPlant
from toolkit.realtime import ArmFault, InProcessArm, LoopOptions, StandInArm, run_loop
from toolkit.realtime.loop import MAX_CYCLES, MAX_RATE, _report
from toolkit.realtime.standin import _CONTROL
from toolkit.study import make_controller, paper_scenario, prepare

REALTIME = EXAMPLES / "realtime_loop.py"
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def experiment():
    return prepare(paper_scenario())


class Arm(InProcessArm):
    """The in-process arm, counting holds; ``fault(k)`` may replace read k."""

    def __init__(self, experiment, fault=None):
        super().__init__(
            MuJoCoPlant(experiment.model), experiment.q0, experiment.v0, 1e-3
        )
        self.fault, self.reads, self.holds = fault, 0, 0

    def read(self):
        k, self.reads = self.reads, self.reads + 1
        state = super().read()
        if self.fault is not None:
            return self.fault(k, state)
        return state

    def hold(self):
        self.holds += 1


def abandoned(timeout: float = 10.0) -> None:
    """Join the loop threads a timed-out run_loop left (once released)."""
    for thread in threading.enumerate():
        if thread.name == "run_loop":
            thread.join(timeout)
            assert not thread.is_alive()


def frozen_after(n):
    """An arm whose state stops advancing after read n (it stopped answering)."""
    kept = {}

    def fault(k, state):
        if k <= n:
            kept["state"] = state
        return kept["state"]

    return fault


class TestStaleLimit:
    @pytest.mark.parametrize("limit", [1, 5, 20])
    def test_unpaced_stops_after_exactly_the_limit(self, experiment, limit):
        """The state stops at read 30: cycles 31.. are stale; the limit-th ends it."""
        arm = Arm(experiment, frozen_after(30))
        options = LoopOptions(duration=0.5, paced=False, stale_limit=limit)
        result = run_loop(
            arm, make_controller(experiment, "smc"), experiment.reference, options
        )
        assert isinstance(result.error, ArmFault)
        assert "no new state for" in str(result.error)
        assert f"stale-input limit {limit}" in str(result.error)
        # cycle c reads read c + 1 (read 0 is the setup's): cycles 0..29 are
        # fresh, 30..28+limit stale and complete, 29+limit the limit-th: stop
        assert result.report.cycles == 29 + limit
        assert result.report.stale_inputs == limit - 1
        assert result.report.stale_run_max == limit - 1
        assert arm.holds == 1

    def test_paced_stops_within_a_bounded_number_of_cycles(self, experiment):
        """At 1 kHz with the default limit 20, the loop stops ~20 ms after the
        last fresh state: far before the 500 planned cycles."""
        arm = Arm(experiment, frozen_after(100))
        options = LoopOptions(duration=0.5)
        begun = time.monotonic()
        result = run_loop(
            arm, make_controller(experiment, "smc"), experiment.reference, options
        )
        assert isinstance(result.error, ArmFault)
        assert 99 + 20 <= result.report.cycles < 300
        assert time.monotonic() - begun < 0.5 + 5.0

    def test_a_live_arm_is_never_stopped(self, experiment):
        """A stale input now and then (every other cycle) is no stop."""

        kept: dict = {}

        def every_other(k, state):
            if k % 2 == 0 or "state" not in kept:
                kept["state"] = state
            return kept["state"]

        arm = Arm(experiment, every_other)
        options = LoopOptions(duration=0.2, paced=False, stale_limit=2)
        result = run_loop(
            arm, make_controller(experiment, "smc"), experiment.reference, options
        )
        assert result.error is None and result.report.cycles == 200
        assert result.report.stale_run_max == 1

    @pytest.mark.parametrize("value", [0, -1, 2.5, True, None])
    def test_bad_limit(self, value):
        with pytest.raises(InvalidParameter, match="LoopOptions.stale_limit "):
            LoopOptions(stale_limit=value)


class TestNoState:
    def test_none_at_the_first_read_is_refused(self, experiment):
        arm = Arm(experiment, lambda k, state: None)
        with pytest.raises(ArmFault, match=r"arm.read\(\) returned None at cycle 0"):
            run_loop(
                arm,
                make_controller(experiment, "smc"),
                experiment.reference,
                LoopOptions(duration=0.05),
            )
        assert arm.holds == 1

    def test_none_later_stops_the_loop(self, experiment):
        arm = Arm(experiment, lambda k, state: None if k == 11 else state)
        result = run_loop(
            arm,
            make_controller(experiment, "smc"),
            experiment.reference,
            LoopOptions(duration=0.05, paced=False),
        )
        assert isinstance(result.error, ArmFault)
        assert "returned None at cycle 10" in str(result.error)  # read 0 is setup
        assert result.report.cycles == len(result.t) == 10
        assert arm.holds == 1

    def test_a_state_of_the_wrong_size_is_refused(self, experiment):
        arm = Arm(experiment, lambda k, state: (state[0], state[1], state[2][:1]))
        with pytest.raises(ArmFault, match="v of shape"):
            run_loop(
                arm,
                make_controller(experiment, "smc"),
                experiment.reference,
                LoopOptions(duration=0.05),
            )


class TestBlockedArm:
    @pytest.mark.parametrize("at", [0, 25])
    def test_a_read_that_never_returns_is_bounded(self, experiment, at):
        """read blocks forever at read ``at``: run_loop returns (or, at the first
        read, raises) an ArmFault within the timeout, and zero torque is held."""
        never = threading.Event()

        def block(k, state):
            if k == at:
                never.wait()
            return state

        arm = Arm(experiment, block)
        options = LoopOptions(duration=2.0, timeout=0.3)
        begun = time.monotonic()
        try:
            if at == 0:
                with pytest.raises(ArmFault, match="did not return within 0.3 s"):
                    run_loop(
                        arm,
                        make_controller(experiment, "smc"),
                        experiment.reference,
                        options,
                    )
            else:
                result = run_loop(
                    arm,
                    make_controller(experiment, "smc"),
                    experiment.reference,
                    options,
                )
                assert isinstance(result.error, ArmFault)
                assert str(result.error).startswith("arm.read() did not return")
                assert result.report.cycles == at - 1  # read 0 is the setup's
            elapsed = time.monotonic() - begun
            assert elapsed < 2.0  # not the whole run, and not forever
            assert arm.holds >= 1
        finally:
            never.set()  # let the abandoned thread end
            abandoned()

    def test_a_controller_that_hangs_is_named(self, experiment):
        controller = make_controller(experiment, "smc")
        release = threading.Event()
        outputs = []

        class Hanging:
            def compute(self, *args):
                if len(outputs) == 5:
                    release.wait()
                    return outputs[-1]  # no model call from the abandoned thread
                outputs.append(controller.compute(*args))
                return outputs[-1]

            def advance(self, dt, applied=None):
                pass

        arm = Arm(experiment)
        try:
            result = run_loop(
                arm,
                Hanging(),
                experiment.reference,
                LoopOptions(duration=1.0, timeout=0.3),
            )
        finally:
            release.set()
            abandoned()
        assert isinstance(result.error, ArmFault)
        assert str(result.error).startswith("controller.compute() did not return")
        assert result.report.cycles == 5
        writes = arm._steps
        assert writes == 5  # no write after the watcher's hold

    @pytest.mark.parametrize("value", [0.0, -1.0, float("inf"), float("nan")])
    def test_bad_timeout(self, value):
        with pytest.raises(InvalidParameter, match="LoopOptions.timeout "):
            LoopOptions(timeout=value)


class TestSizes:
    @pytest.mark.parametrize(
        "rate,duration,match",
        [
            (1e9, 2.0, "LoopOptions.rate must be <= "),
            (MAX_RATE, MAX_CYCLES / MAX_RATE * 1.01, "cycles is more than"),
        ],
    )
    def test_counts_refused_before_allocating(self, rate, duration, match):
        begun = time.monotonic()
        with pytest.raises(InvalidParameter, match=match):
            LoopOptions(rate=rate, duration=duration)
        assert time.monotonic() - begun < 0.5

    def test_logs_bounded_before_allocating(self, experiment):
        """9.9e6 cycles of a 2-joint arm would be ~1.2 GiB of logs: refused
        before the first cycle (the arm holds), without allocating them."""
        arm = Arm(experiment)
        options = LoopOptions(rate=MAX_RATE, duration=99.0)
        begun = time.monotonic()
        with pytest.raises(InvalidParameter, match="MiB; shorten the duration"):
            run_loop(
                arm, make_controller(experiment, "smc"), experiment.reference, options
            )
        assert time.monotonic() - begun < 2.0
        assert arm.holds == 1 and arm.reads == 1

    def test_program_refuses_a_huge_rate_in_one_line(self):
        done = subprocess.run(
            [sys.executable, str(REALTIME), "--rate", "1e9", "--io", "inprocess"],
            capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        assert done.returncode == 2
        lines = done.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
        assert "rate" in lines[0]


class TestCounting:
    def options(self, **kwargs):
        return LoopOptions(rate=1000.0, duration=0.01, **kwargs)

    def test_misses_and_their_longest_run(self):
        """Deadlines k ms; a cycle ending after (k + 1) ms is missed."""
        options = self.options()
        starts = np.arange(10) * 1e-3 + 1e-5
        ends = starts + 1e-4
        ends[[2, 5, 6, 7]] += np.array([1.0, 1.5, 1.2, 1.0]) * 1e-3  # late ends
        times = np.arange(10) * 1e-3
        times[[4, 8, 9]] = times[[3, 7, 7]]  # stale: 4, and 8-9 in a row
        report = _report(options, 10, starts, ends, times, [], None)
        assert report.missed == 4 and report.miss_run_max == 3
        assert report.stale_inputs == 3 and report.stale_run_max == 2
        assert report.compute_max == pytest.approx(1.6e-3)
        assert report.wake_max == pytest.approx(1e-5)
        assert report.wake_p50 == pytest.approx(1e-5)
        assert report.compute_p50 == pytest.approx(1e-4)
        lines = report.lines()
        assert "missed deadlines 4 (40.00 %, at most 3 in a row)" in lines[0]
        assert "stale inputs 3 (at most 2 in a row)" in lines[0]
        assert "start latency p50/p99/max 10.0/10.0/10.0 us" in lines[1]
        assert lines[2].startswith("compute p50/p99/max 100.0/")
        assert lines[2].endswith("/1600.0 us (python law)")

    def test_an_end_exactly_on_the_next_deadline_is_no_miss(self):
        options = self.options()
        starts = np.arange(3) * 1e-3
        ends = starts + 1e-3  # each ends on the next deadline
        report = _report(options, 3, starts, ends, np.arange(3.0), [], None)
        assert report.missed == 0 and report.miss_run_max == 0

    def test_unpaced_misses_nothing(self):
        options = self.options(paced=False)
        starts = np.arange(3) * 5e-3
        report = _report(options, 3, starts, starts + 4e-3, np.arange(3.0), [], None)
        assert report.missed == 0 and report.wake_max == 0.0

    def test_clipped_cycles_are_counted(self, experiment):
        """Clipped: the cycles in which any joint's commanded torque exceeded the
        limit; the written torque is the clipped one."""
        limit = TorqueLimit(np.array([25.0, 1e3]))
        result = run_loop(
            Arm(experiment),
            make_controller(experiment, "smc"),
            experiment.reference,
            LoopOptions(duration=0.3, paced=False),
            limit=limit,
        )
        over = (np.abs(result.commanded) > limit.limit).any(axis=1)
        assert 0 < over.sum() < len(over)  # some cycles clip, some do not
        assert result.report.clipped == int(over.sum())
        np.testing.assert_array_equal(
            result.tau, np.clip(result.commanded, -limit.limit, limit.limit)
        )
        assert "clipped cycles" in result.report.lines()[0]


def standin_pids(parent: int) -> list[int]:
    """Pids of the stand-in processes (multiprocessing spawn) of ``parent``."""
    return [child.pid for child in spawned_children(parent)]


def arm_time(pid: int) -> float:
    """The stand-in's clock [s], read from its shared block (0 before it runs)."""
    psutil = pytest.importorskip("psutil")
    try:
        maps = psutil.Process(pid).memory_maps()
    except psutil.Error:
        return 0.0
    for mapped in maps:
        if mapped.path.startswith("/dev/shm/"):
            try:
                block = np.fromfile(mapped.path, dtype=np.float64)
            except OSError:
                return 0.0
            return float(block[_CONTROL + 1])  # the state record: [seq, t, ...]
    return 0.0


def gone(pid: int, timeout: float = 15.0) -> bool:
    psutil = pytest.importorskip("psutil")
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def segment_gone(name: str, timeout: float = 15.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not Path("/dev/shm", name).exists():
            return True
        time.sleep(0.05)
    return False


#: A loop against the stand-in, printing the stand-in's pid and block name.
LOOP = textwrap.dedent(
    """
    import sys
    from toolkit.realtime import LoopOptions, StandInArm, run_loop
    from toolkit.study import make_controller, paper_scenario, prepare
    e = prepare(paper_scenario())
    with StandInArm(e.model, e.q0, e.v0) as arm:
        print(arm._process.pid, arm.name, flush=True)
        run_loop(arm, make_controller(e, "smc"), e.reference,
                 LoopOptions(duration=30.0))
    """
)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/dev/shm").is_dir(), reason="no /dev/shm here")
class TestStandInFaults:
    @pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
    def test_the_stand_in_dies_with_its_loop(self, tmp_path, signum):
        """SIGKILL or SIGTERM of the loop's process: no orphan, no segment."""
        proc = subprocess.Popen(
            [sys.executable, "-c", LOOP], cwd=tmp_path, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )  # fmt: skip
        try:
            pid, name = proc.stdout.readline().split()
            time.sleep(0.5)  # the loop runs
            assert Path("/dev/shm", name).exists()
            proc.send_signal(signum)
            proc.wait(timeout=30)
            assert gone(int(pid)), "the stand-in outlived its loop"
            assert segment_gone(name), f"/dev/shm/{name} left behind"
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=30)
            with contextlib.suppress(NameError, ProcessLookupError, ValueError):
                os.kill(int(pid), signal.SIGKILL)  # a stand-in left by a failure
            with contextlib.suppress(NameError, FileNotFoundError):
                Path("/dev/shm", name).unlink()

    def test_a_ctrl_c_to_the_process_group_is_one_line(self, tmp_path):
        """A terminal's Ctrl+C reaches the loop and the stand-in: the stand-in
        ignores it (no traceback of its own) and the loop's process stops it;
        no process of the group and no segment is left."""
        program = LOOP.replace(
            "LoopOptions(duration=30.0)",
            "LoopOptions(duration=30.0, stale_limit=10**9)",
        )
        program = "try:\n" + textwrap.indent(program, "    ") + (
            "except KeyboardInterrupt:\n"
            "    sys.stderr.write('interrupted\\n')\n"
            "    sys.exit(130)\n"
        )  # fmt: skip
        program = "import sys\n" + program
        proc = subprocess.Popen(
            [sys.executable, "-c", program], cwd=tmp_path, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
            env={**os.environ, "PYTHONPATH": str(ROOT)}, start_new_session=True,
        )  # fmt: skip
        pid = name = None
        try:
            pid, name = proc.stdout.readline().split()
            time.sleep(0.5)  # the loop runs
            os.killpg(proc.pid, signal.SIGINT)
            _, stderr = proc.communicate(timeout=60)
            assert gone(int(pid)), "the stand-in outlived its loop"
            end = time.monotonic() + 30
            while time.monotonic() < end:
                try:
                    os.killpg(proc.pid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.05)
            else:
                pytest.fail("processes of the group were left")
        finally:
            if proc.poll() is None:
                proc.kill()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        assert proc.returncode == 130, stderr
        assert stderr == "interrupted\n", stderr
        assert segment_gone(name, 5.0)

    def test_a_killed_stand_in_stops_the_loop(self, experiment):
        """SIGKILL of the stand-in mid-run: an ArmFault at the next stale read,
        not a whole run of stale inputs; the block is still unlinked on close.
        (The stale-input limit is off: the read finds the process dead.)"""
        options = LoopOptions(duration=5.0, stale_limit=10**9)
        stop: dict = {}
        with StandInArm(experiment.model, experiment.q0, experiment.v0) as arm:
            name, pid = arm.name, arm._process.pid

            def kill_soon():
                time.sleep(0.3)
                stop["t"] = time.perf_counter()
                os.kill(pid, signal.SIGKILL)

            killer = threading.Thread(target=kill_soon)
            killer.start()
            result = run_loop(
                arm, make_controller(experiment, "smc"), experiment.reference, options
            )
            ended = time.perf_counter()
            killer.join()
        assert isinstance(result.error, ArmFault), result.error
        assert str(result.error).startswith("the arm stand-in died (exit code -9)")
        assert result.report.cycles < 5000
        assert ended - stop["t"] < 1.0
        assert segment_gone(name, 1.0)

    def test_the_program_stops_in_one_line_when_the_stand_in_is_killed(self):
        """SIGKILL of the stand-in once the loop runs (its clock is past 0.5 s):
        one error line, exit 1, no JSON: not a run of stale inputs reported as
        a success."""
        proc = subprocess.Popen(
            [sys.executable, str(REALTIME), "--io", "standin", "--duration", "10",
             "--ctrl", "smc"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            stdin=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            end = time.monotonic() + 120
            running = None
            # (a machine so loaded that it starves the stand-in for 20 periods
            # stops the loop first, as it should: the same one line)
            while running is None and time.monotonic() < end and proc.poll() is None:
                running = next(
                    (p for p in standin_pids(proc.pid) if arm_time(p) > 0.5), None
                )
                time.sleep(0.1)
            assert running is not None or proc.poll() is not None, "no stand-in"
            with contextlib.suppress(ProcessLookupError, TypeError):
                os.kill(running, signal.SIGKILL)  # type: ignore[arg-type]
            stdout, stderr = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 1, stderr
        errors = [x for x in stderr.splitlines() if x.startswith("error")]
        assert len(errors) == 1, stderr
        assert "stand-in died" in errors[0] or "no new state" in errors[0], stderr
        assert "Traceback" not in stderr
        assert stdout == ""


class TestSeqlock:
    def test_a_record_left_mid_write_is_given_up_on(self):
        """A writer killed mid-write leaves the counter odd: the reader returns
        None after a bounded number of tries instead of spinning forever."""
        from toolkit.realtime.standin import _publish, _snapshot

        record = np.zeros(4)
        _publish(record, (1.0, np.array([2.0, 3.0])))
        np.testing.assert_array_equal(_snapshot(record), [1.0, 2.0, 3.0])
        record[0] += 1.0  # the writer died between its two increments
        begun = time.monotonic()
        assert _snapshot(record) is None
        assert time.monotonic() - begun < 5.0

    def test_the_stand_in_ticks_on_past_a_command_left_mid_write(self, experiment):
        """The loop died in the middle of a write: the stand-in keeps its clock
        (and its parent check) instead of hanging on the command."""
        with StandInArm(experiment.model, experiment.q0, experiment.v0) as arm:
            arm.read()
            arm.write(np.zeros(2))
            arm._command[0] += 1.0  # odd for good
            before = arm.counters()["ticks"]
            end = time.monotonic() + 30.0
            while arm.counters()["ticks"] < before + 20 and time.monotonic() < end:
                time.sleep(0.01)
            assert arm.counters()["ticks"] >= before + 20
