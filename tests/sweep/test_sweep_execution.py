"""The real Dask path of a sweep: a local cluster's workers, Ctrl+C, failures.

Not an in-process stand-in: these start a LocalCluster of worker processes
(on 127.0.0.1) through :func:`toolkit.sweep.dask_client` as the programs
do, with :func:`toolkit.cli.workers.starting_workers`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from toolkit.cli.grammar import parse_axis  # noqa: E402
from toolkit.cli.terminal import fail  # noqa: E402
from toolkit.cli.workers import starting_workers  # noqa: E402
from toolkit.exceptions import SweepError  # noqa: E402
from toolkit.sweep import SweepSpec, dask_client, execute, make_chunks  # noqa: E402
from toolkit.sweep.execution import _local_cluster  # noqa: E402


def blocked_signals(pid: int) -> int:
    """The SigBlk mask of process ``pid`` (its main thread)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigBlk:"):
            return int(line.split()[1], 16)
    raise AssertionError("no SigBlk line")


def spawned_children() -> list:
    """This process's multiprocessing children, but its resource tracker."""
    found = []
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            line = " ".join(child.cmdline())
            if "spawn_main" in line and "resource_tracker" not in line:
                found.append(child)
    return found


def all_gone(pids, timeout=30.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not any(psutil.pid_exists(p) and _alive(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def client():
    """Two workers started as the programs start them."""
    with dask_client(workers=2, starting=starting_workers) as client:
        yield client


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
class TestWorkersAndCtrlC:
    def test_workers_have_sigint_blocked_and_survive_it(self, client):
        """A terminal's Ctrl+C reaches the workers too: they keep running."""
        pids = sorted(client.run(os.getpid).values())
        assert len(pids) == 2
        for pid in pids:
            assert blocked_signals(pid) & (1 << (signal.SIGINT - 1))
            os.kill(pid, signal.SIGINT)
        time.sleep(0.5)
        assert sorted(client.run(os.getpid).values()) == pids
        assert client.submit(sum, [1, 2]).result(timeout=30) == 3

    def test_this_thread_keeps_ctrl_c(self, client):
        """The mask is the cluster's threads' and workers', not the caller's."""
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])

    def test_a_ctrl_c_held_during_the_start_still_closes_the_cluster(self):
        """The guard delivers a Ctrl+C as the cluster is up: it propagates and
        no worker process is left (none half-started, none orphaned)."""

        @contextlib.contextmanager
        def interrupted_at_the_end():
            yield
            raise KeyboardInterrupt

        before = {p.pid for p in spawned_children()}
        with pytest.raises(KeyboardInterrupt):
            with dask_client(workers=1, starting=interrupted_at_the_end):
                pytest.fail("the body must not run")
        started = {p.pid for p in spawned_children()} - before
        assert all_gone(started)


class TestStartingWorkers:
    def test_a_ctrl_c_during_the_block_is_delivered_at_its_end(self):
        reached = []
        with pytest.raises(KeyboardInterrupt):
            with starting_workers():
                assert signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
                os.kill(os.getpid(), signal.SIGINT)  # pending, not delivered
                time.sleep(0.05)
                reached.append(True)
        assert reached == [True]
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])

    def test_a_sigterm_during_the_block_goes_to_the_previous_handler(self):
        class Stop(Exception):
            pass

        def handler(signum, frame):
            raise Stop

        previous = signal.signal(signal.SIGTERM, handler)
        try:
            reached = []
            with pytest.raises(Stop):
                with starting_workers():
                    os.kill(os.getpid(), signal.SIGTERM)  # recorded, held
                    time.sleep(0.05)
                    reached.append(True)
            assert reached == [True]
            assert signal.getsignal(signal.SIGTERM) is handler
        finally:
            signal.signal(signal.SIGTERM, previous)

    def test_nothing_held_without_a_signal(self):
        before = signal.getsignal(signal.SIGTERM)
        with starting_workers():
            pass
        assert signal.getsignal(signal.SIGTERM) is before


class TestClusterThatDoesNotStart:
    def test_nanny_failed_to_start_is_one_sweep_error(self, capsys):
        """A worker that died as it started: one error line naming the fix."""

        class Distributed:
            @staticmethod
            def LocalCluster(**kwargs):  # noqa: N802 (distributed's name)
                raise RuntimeError("Nanny failed to start.")

        with pytest.raises(SweepError) as caught:
            _local_cluster(Distributed, 2)
        assert fail(caught.value) == 2
        line = capsys.readouterr().err
        assert line.count("\n") == 1
        assert line.startswith("error: the local Dask cluster did not start")
        assert "Nanny failed to start." in line
        assert line.rstrip().endswith("(use --workers 0)")


class TestExecuteOnWorkers:
    def spec(self):
        # radius 0.08 makes PPSMC undefined at t = 0: that run fails, on a worker
        return SweepSpec(
            ("ppsmc",),
            (parse_axis("circle.radius=0.08;0.1;0.12"),),
            {"scenario.duration": 0.2},
        )

    def test_rows_of_a_chunk_stay_aligned_when_a_run_fails_on_a_worker(self, client):
        """The failed run's row is in its place; the others match in-process."""
        spec = self.spec()
        chunks = make_chunks(spec, spec.base_scenario(), spec.runs(), 3)
        local: dict = {}
        execute(chunks, lambda c, rows: local.setdefault(c.chunk_id, rows))
        remote: dict = {}
        execute(chunks, lambda c, rows: remote.setdefault(c.chunk_id, rows), client)
        assert remote.keys() == local.keys()
        for chunk in chunks:
            rows = remote[chunk.chunk_id]
            assert [r["run_id"] for r in rows] == [r.run_id for r in chunk.runs]
            assert rows == local[chunk.chunk_id]
        statuses = [r["status"] for rows in remote.values() for r in rows]
        assert sorted(statuses) == ["failed", "ok", "ok"]

    def test_an_exception_in_the_callback_cancels_what_is_left(self, client):
        spec = SweepSpec(
            ("smc",), (parse_axis("smc.k2=2:20:6"),), {"scenario.duration": 0.5}
        )
        chunks = make_chunks(spec, spec.base_scenario(), spec.runs(), 1)
        seen = []

        def on_chunk(chunk, rows):
            seen.append(chunk.chunk_id)
            raise RuntimeError("stop")

        with pytest.raises(RuntimeError, match="stop"):
            execute(chunks, on_chunk, client)
        assert len(seen) == 1

        def left(dask_scheduler):
            return [k for k in dask_scheduler.tasks if str(k).startswith("sweep-")]

        end = time.monotonic() + 30
        while client.run_on_scheduler(left) and time.monotonic() < end:
            time.sleep(0.05)
        assert client.run_on_scheduler(left) == []
