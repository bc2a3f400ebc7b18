"""Faults of a sweep and a tuning: a killed main process, a killed worker, a full disk.

After each, a rerun of the same command resumes: every run exactly once in
the chunks and in results.csv, and nothing half-written (every chunk file
reads, no temporary file is left). The full-disk cases mount a small tmpfs
(root only; skipped otherwise).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.support.programs import EXAMPLES, spawned_children


@pytest.fixture(autouse=True)
def python_loop(monkeypatch):
    """The sweeps here run on the Python loop: a fault must land mid-sweep, and
    the compiled loop ends these 12 short runs before a poll can see 3 chunks."""
    monkeypatch.setenv("SMC_LOOP", "python")


pytestmark = pytest.mark.slow

SWEEP = EXAMPLES / "sweep.py"
TUNE = EXAMPLES / "tune_gains.py"

#: 12 quick runs, one per chunk, so that a kill lands between chunk files.
ARGS = ("--ctrl", "smc", "--duration", "0.4", "--grid", "smc.k2=2:20:12",
        "--chunk-size", "1")  # fmt: skip


def run_ids(out: Path) -> list[str]:
    """Run ids of every chunk file (each file must read: none half-written)."""
    ids = []
    for path in sorted((out / "chunks").glob("chunk-*.parquet")):
        ids += pq.read_table(path).column("run_id").to_pylist()
    return ids


def temporaries(out: Path) -> list[Path]:
    return [p for p in out.rglob("*") if p.name.endswith(".tmp")]


def run_ids_or_none(out: Path) -> list[str]:
    """The chunk files so far (none yet: empty)."""
    if not (out / "chunks").is_dir():
        return []
    return sorted((out / "chunks").glob("chunk-*.parquet"))


def csv_rows(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as handle:
        return list(csv.DictReader(handle))


def sweep(*args, timeout=180):
    return subprocess.run(
        [sys.executable, str(SWEEP), *map(str, args)],
        capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL,
    )  # fmt: skip


def wait_for(predicate, timeout=120.0, proc=None):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        if proc is not None and proc.poll() is not None:
            return False
        time.sleep(0.05)
    return False


def dask_workers(pid: int, count: int = 1, timeout: float = 60.0) -> list:
    """The worker processes the program ``pid`` started (at least ``count``).

    Found by what the program starts, whatever the process titles: the
    children spawned by multiprocessing (the nannies' workers), not its
    resource tracker; waited for, within ``timeout``.
    """
    found: list = []

    def spawned() -> bool:
        found[:] = spawned_children(pid)
        return len(found) >= count

    wait_for(spawned, timeout)
    return list(found)


def group_gone(pgid: int, timeout: float = 30.0) -> bool:
    """True once no process of the group ``pgid`` is left (no orphan)."""

    def empty() -> bool:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        return False

    return wait_for(empty, timeout)


def assert_complete(out: Path, count: int) -> None:
    ids = run_ids(out)
    assert len(ids) == len(set(ids)) == count  # every run exactly once
    rows = csv_rows(out)
    assert len(rows) == count and {r["run_id"] for r in rows} == set(ids)
    assert {r["status"] for r in rows} == {"ok"}
    assert temporaries(out) == []


def test_sigkill_of_the_main_process_then_resume(tmp_path):
    out = tmp_path / "sweep"
    proc = subprocess.Popen(
        [sys.executable, str(SWEEP), *ARGS, "--workers", "0", "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )  # fmt: skip
    chunks = out / "chunks"
    started = wait_for(
        lambda: chunks.is_dir() and len(list(chunks.glob("chunk-*.parquet"))) >= 3,
        proc=proc,
    )
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert started, "the sweep ended before it could be killed"
    saved = len(run_ids(out))  # every file written reads: none half-written
    assert 3 <= saved < 12
    resumed = sweep(*ARGS, "--workers", "0", "--out", out)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{saved} already in {out}, {12 - saved} to run" in resumed.stdout
    assert_complete(out, 12)


def test_sigkill_of_a_worker_is_survived(tmp_path):
    """A LocalCluster of 2 workers on 127.0.0.1; one worker is SIGKILLed."""
    pytest.importorskip("psutil")
    pytest.importorskip("distributed")
    out = tmp_path / "sweep"
    args = (*ARGS[:-2], "--chunk-size", "1", "--duration", "1.0")
    proc = subprocess.Popen(
        [sys.executable, str(SWEEP), *args, "--workers", "2", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        stdin=subprocess.DEVNULL,
    )  # fmt: skip
    chunks = out / "chunks"
    try:
        assert wait_for(
            lambda: chunks.is_dir() and any(chunks.glob("chunk-*.parquet")), proc=proc
        ), "no chunk finished"
        workers = dask_workers(proc.pid)
        assert workers, "no worker process found"
        workers[-1].send_signal(signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    ids = run_ids(out)
    assert len(set(ids)) == 12
    rows = csv_rows(out)
    assert len(rows) == 12 and {r["status"] for r in rows} == {"ok"}, stderr
    assert len(stderr.splitlines()) <= 2, stderr  # quiet: no worker tracebacks
    again = sweep(*args, "--workers", "0", "--out", out)
    assert again.returncode == 0 and "12 already in" in again.stdout


@contextlib.contextmanager
def small_disk(size="2m"):
    """A tmpfs of ``size`` mounted on a fresh folder (root only)."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    folder = Path(tempfile.mkdtemp(prefix="smc-full-disk-"))
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True, text=True,
    )  # fmt: skip
    if done.returncode != 0:
        folder.rmdir()
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)
        folder.rmdir()


def fill(folder: Path) -> Path:
    """Fill the filesystem of ``folder`` to the last byte."""
    ballast = folder / "ballast"
    fd = os.open(ballast, os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        for size in (65536, 1):
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0" * size)
    finally:
        os.close(fd)
    return ballast


def one_error(stderr: str, start: str) -> None:
    errors = [x for x in stderr.splitlines() if x.startswith("error")]
    assert len(errors) == 1 and errors[0].startswith(start), stderr
    assert "Traceback" not in stderr, stderr


def test_full_disk_for_out_plots_and_tune_json(tmp_path):
    small = ("--ctrl", "smc", "--duration", "0.2", "--grid", "smc.k2=5,8",
             "--workers", "0")  # fmt: skip
    with small_disk() as disk:
        out = disk / "sweep"
        # full before the start: sweep.json fails in one line, nothing written
        ballast = fill(disk)
        full = sweep(*small, "--out", out)
        assert full.returncode == 1
        one_error(full.stderr, f"error: writing {out / 'sweep.json'} failed: ")
        assert "No space left on device" in full.stderr
        assert sorted(p.name for p in out.iterdir()) == []
        ballast.unlink()
        # room again: the same command runs
        first = sweep(*small, "--out", out)
        assert first.returncode == 0, first.stderr
        before = (out / "results.csv").read_bytes()
        # full after the runs: results.csv and figures fail in one line,
        # the old results.csv is whole, no temporary file is left
        fill(disk)
        late = sweep(*small, "--out", out, "--plots")
        assert late.returncode == 1
        one_error(late.stderr, f"error: writing {out / 'results.csv'} failed: ")
        assert (out / "results.csv").read_bytes() == before
        assert temporaries(out) == []
        # tune --json: the search runs, the write fails in one line, no file
        target = disk / "tuned.json"
        tuned = subprocess.run(
            [sys.executable, str(TUNE), "--tune", "smc.k2=1:40", "--duration",
             "0.2", "--popsize", "3", "--maxiter", "1", "--workers", "0",
             "--json", str(target)],
            capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        assert tuned.returncode == 1
        one_error(tuned.stderr, f"error: writing {target} failed: ")
        assert not target.exists() and temporaries(disk) == []
        assert json.loads((out / "sweep.json").read_text())["format"] == 2


@contextlib.contextmanager
def port_8787_taken():
    """Hold port 8787 (as another Dask would), if it is free."""
    import socket

    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen()
    except OSError:
        pass  # someone else holds it: as good
    try:
        yield
    finally:
        holder.close()


@pytest.mark.parametrize("target", ["group", "process"])
@pytest.mark.parametrize("program", ["sweep", "tune", "tune-starting"])
def test_ctrl_c_on_two_workers_is_one_line_and_130(tmp_path, program, target):
    """Ctrl+C during a 2-worker sweep or tune (or as its workers start): one line.

    ``group`` is a terminal's Ctrl+C: SIGINT to the whole foreground process
    group, the workers included (they ignore it and the program stops
    them); ``process`` is a kill -INT of the program alone. Either way no
    process of the group is left, and a sweep resumes where it stopped.

    Before: 40-100 lines of worker tracebacks (34 for the group's signal,
    which the workers took), and a warning that port 8787 (a dashboard the
    docs say is not started) was taken.
    """
    pytest.importorskip("distributed")
    out = tmp_path / "sweep"
    if program == "sweep":
        command = [str(SWEEP), *ARGS, "--duration", "1.0", "--out", str(out)]
    else:
        command = [str(TUNE), "--tune", "smc.k2=1:40", "--tune", "smc.lam=1:30",
                   "--duration", "1.0", "--popsize", "20",
                   "--maxiter", "50"]  # fmt: skip
    with port_8787_taken():
        proc = subprocess.Popen(
            [sys.executable, *command, "--workers", "2"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            stdin=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        try:
            if program == "sweep":
                assert wait_for(lambda: bool(run_ids_or_none(out)), proc=proc)
            else:
                line = proc.stdout.readline()  # the plan: workers are starting
                assert line.startswith("tuning smc"), line
                if program == "tune":  # the workers run the next generation
                    line = proc.stdout.readline()
                    assert line.startswith("generation 1"), line
                else:  # the workers are still starting
                    time.sleep(0.5)
            if target == "group":
                os.killpg(proc.pid, signal.SIGINT)
            else:
                proc.send_signal(signal.SIGINT)
            _, stderr = proc.communicate(timeout=60)
            assert group_gone(proc.pid), "processes of the program were left"
        finally:
            if proc.poll() is None:
                proc.kill()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted"), stderr
    if program == "sweep":  # the resume promise: the same command finishes
        saved = len(run_ids(out))
        assert f"{saved} of 12 runs saved" in lines[0]
        resumed = sweep(*ARGS, "--duration", "1.0", "--workers", "0", "--out", out)
        assert resumed.returncode == 0, resumed.stderr
        assert f"{saved} already in {out}, {12 - saved} to run" in resumed.stdout
        assert_complete(out, 12)


def test_a_worker_killed_as_the_cluster_starts_is_one_line(tmp_path):
    """A worker SIGKILLed as soon as it is spawned: "Nanny failed to start"
    was a traceback; now one error line and exit 2, or (when Dask got the
    worker back in time) a complete sweep; no process left either way."""
    pytest.importorskip("distributed")
    out = tmp_path / "sweep"
    proc = subprocess.Popen(
        [sys.executable, str(SWEEP), "--ctrl", "smc", "--duration", "0.2", "--grid",
         "smc.k2=2:20:4", "--workers", "2", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        stdin=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    try:
        workers = dask_workers(proc.pid, timeout=120)
        assert workers, "no worker process found"
        workers[0].kill()
        stdout, stderr = proc.communicate(timeout=180)
        assert group_gone(proc.pid), "processes of the program were left"
    finally:
        if proc.poll() is None:
            proc.kill()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert "Traceback" not in stderr, stderr
    if proc.returncode == 2:
        lines = stderr.splitlines()
        assert len(lines) == 1, stderr
        assert lines[0].startswith("error: the local Dask cluster did not start")
        assert lines[0].endswith("(use --workers 0)")
    else:
        assert proc.returncode == 0, stderr
        assert_complete(out, 4)
