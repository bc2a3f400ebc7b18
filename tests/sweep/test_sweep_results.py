"""A sweep gives the metrics circle_tracking gives, on any scheduler, resumably."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

import toolkit
from tests.sweep.test_sweep_spec import SWEEP, sweep_cli

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "circle_tracking.py"
#: The environment children get: this checkout's toolkit first.
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def read_csv(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def number(text):
    return None if text == "" else float(text)


def comparable(rows):
    """Rows keyed by run id, every column but the batch size."""
    return {
        r["run_id"]: {k: v for k, v in r.items() if k != "batch_size"} for r in rows
    }


@pytest.fixture(scope="module")
def reference_sweep(tmp_path_factory):
    """A small in-process sweep (no Dask) of the three paper controllers."""
    out = tmp_path_factory.mktemp("sweep") / "out"
    proc = sweep_cli(
        "--ctrl", "all", "--duration", "1", "--grid", "smc.k2=5;8",
        "--grid", "scenario.seed=0;1", "--set", "scenario.noise_q=1e-4",
        "--workers", "0", "--out", out,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out, read_csv(out / "results.csv"), proc


class TestSweepResults:
    def test_table_shape(self, reference_sweep):
        """One row per run with the --json metric names; all completed."""
        out, rows, proc = reference_sweep
        assert len(rows) == 4 + 2 + 2  # smc: k2 x seed; ftsmc, ppsmc: seed
        assert {r["status"] for r in rows} == {"ok"}
        for name in ("rmse.x", "max_error.q1", "settling_time_s", "peak_torque.q1"):
            assert name in rows[0]
        assert [int(r["index"]) for r in rows] == list(range(8))
        assert "wrote " in proc.stdout and "done: 8 runs (8 ok" in proc.stdout
        assert len(list((out / "chunks").glob("chunk-*.parquet"))) >= 3

    def test_equals_circle_tracking_json(self, reference_sweep, tmp_path):
        """Each run's metrics equal circle_tracking --json's to 1e-9."""
        _, rows, _ = reference_sweep
        for seed in ("0", "1"):
            doc_path = tmp_path / f"ct{seed}.json"
            proc = subprocess.run(
                [
                    sys.executable, str(EXAMPLE), "--no-viewer", "--ctrl", "all",
                    "--duration", "1", "--set", "smc.k2=8", "--noise", "1e-4,0",
                    "--seed", seed, "--json", str(doc_path),
                ],
                capture_output=True, text=True, timeout=300, env=ENV,
            )  # fmt: skip
            assert proc.returncode == 0, proc.stderr
            results = json.loads(doc_path.read_text())["results"]
            for name, entry in results.items():
                row = next(
                    r
                    for r in rows
                    if r["controller"] == name
                    and r["scenario.seed"] == seed
                    and r["smc.k2"] in ("8", "")
                )
                compared = 0
                for metric, values in entry.items():
                    if isinstance(values, dict):
                        for label, value in values.items():
                            got = number(row[f"{metric}.{label}"])
                            assert got == pytest.approx(value, rel=1e-9, abs=1e-12)
                            compared += 1
                    elif isinstance(values, (int, float)) and metric != "diverged":
                        assert number(row[metric]) == pytest.approx(values, rel=1e-9)
                assert (
                    compared == 12
                )  # rmse, max_error: x, y, q1, q2; peak, chatter: q1, q2

    def test_failing_run_is_recorded(self, tmp_path):
        """A run whose law is undefined at t = 0 is a failed row, the rest run."""
        proc = sweep_cli(
            "--ctrl", "ppsmc", "--duration", "0.2",
            "--grid", "circle.radius=0.08;0.1", "--workers", "0", "--out", tmp_path,
            "--plots",
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        rows = read_csv(tmp_path / "results.csv")
        assert [r["status"] for r in rows] == ["failed", "ok"]
        assert rows[0]["error"].startswith("InitialConditionError: PPSMC initial")
        assert rows[0]["rmse.x"] == ""
        assert "warning: 1 runs failed" in proc.stderr
        figure = tmp_path / "figures" / "rmse_x_vs_circle_radius.png"
        assert f"wrote {figure}" in proc.stdout and figure.stat().st_size > 0


def test_local_cluster_is_loopback_and_imports_this_toolkit():
    """The local cluster listens on 127.0.0.1; workers import this toolkit."""
    from toolkit.sweep import dask_client

    with dask_client(workers=1) as client:
        info = client.scheduler_info()
        assert info["address"].startswith("tcp://127.0.0.1:")
        assert all(a.startswith("tcp://127.0.0.1:") for a in info["workers"])
        files = client.run(lambda: __import__("toolkit").__file__)
        assert set(files.values()) == {toolkit.__file__}
        pids = set(client.run(os.getpid).values())
    time.sleep(0.5)
    assert not any(psutil.pid_exists(p) for p in pids)


@pytest.fixture
def loopback_scheduler(tmp_path):
    """A dask scheduler and one worker on 127.0.0.1, stopped afterwards."""
    info = tmp_path / "scheduler.json"
    common = {"env": ENV, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [
            sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
            "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
            str(info),
        ],
        **common,
    )  # fmt: skip
    procs = [scheduler]
    try:
        deadline = time.monotonic() + 30
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                ],
                **common,
            )  # fmt: skip
        )
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.mark.slow
def test_scheduler_on_loopback_gives_the_same_table(
    reference_sweep, loopback_scheduler, tmp_path
):
    """The same sweep on a separate scheduler + worker gives the same rows."""
    _, rows, _ = reference_sweep
    proc = sweep_cli(
        "--ctrl", "all", "--duration", "1", "--grid", "smc.k2=5;8",
        "--grid", "scenario.seed=0;1", "--set", "scenario.noise_q=1e-4",
        "--scheduler", loopback_scheduler, "--chunk-size", "1", "--out", tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert comparable(read_csv(tmp_path / "results.csv")) == comparable(rows)


@pytest.mark.slow
def same_rows(got, want, rel=1e-12):
    """The rows of two results.csv alike: same runs and columns, numbers equal
    to ``rel`` relative (the Python and the compiled loop agree to 1e-12)."""
    got, want = comparable(got), comparable(want)
    assert got.keys() == want.keys()
    for run_id, row in want.items():
        assert got[run_id].keys() == row.keys(), run_id
        for key, text in row.items():
            mine = got[run_id][key]
            try:
                a, b = float(mine), float(text)
            except ValueError:
                assert mine == text, (run_id, key)
                continue
            assert a == b or abs(a - b) <= rel * max(abs(a), abs(b)), (run_id, key)


def test_interrupt_then_resume(reference_sweep, tmp_path, monkeypatch):
    """SIGINT keeps finished chunks and stops the cluster; a rerun completes.

    On the Python loop: the compiled one ends the 8 runs before the signal."""
    monkeypatch.setenv("SMC_LOOP", "python")
    _, rows, _ = reference_sweep
    args = [
        "--ctrl", "all", "--duration", "1", "--grid", "smc.k2=5;8",
        "--grid", "scenario.seed=0;1", "--set", "scenario.noise_q=1e-4",
        "--chunk-size", "1", "--out", str(tmp_path),
    ]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, str(SWEEP), *args, "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**ENV, "SMC_LOOP": "python"},
    )
    chunks = tmp_path / "chunks"
    deadline = time.monotonic() + 120
    children = []
    while time.monotonic() < deadline and proc.poll() is None:
        children = psutil.Process(proc.pid).children(recursive=True) or children
        if chunks.is_dir() and any(chunks.glob("chunk-*.parquet")):
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    children = psutil.Process(proc.pid).children(recursive=True) or children
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted: " in err and "run the same command again" in err
    gone, alive = psutil.wait_procs(children, timeout=20)
    assert not alive, alive
    saved = len(list(chunks.glob("chunk-*.parquet")))
    assert 1 <= saved < 8
    resumed = sweep_cli(*args, "--workers", "0")
    assert resumed.returncode == 0, resumed.stderr
    assert f"{saved} already in" in resumed.stdout
    same_rows(read_csv(tmp_path / "results.csv"), rows)


def test_worker_killed_mid_sweep_is_survived():
    """SIGKILL to a busy worker: Dask reschedules; same table, each run once."""
    from toolkit.cli.grammar import parse_axis
    from toolkit.sweep import SweepSpec, dask_client, execute, make_chunks

    spec = SweepSpec(
        ("smc",),
        (parse_axis("smc.k2=2;4;6;8;10;12;14;16"),),
        {"scenario.duration": 1.0},
    )
    chunks = make_chunks(spec, spec.base_scenario(), spec.runs(), 1)
    expected: dict[str, dict] = {}
    execute(chunks, lambda c, rows: expected.update((r["run_id"], r) for r in rows))
    seen: list[str] = []
    got: dict[str, dict] = {}
    killed: list[int] = []
    with dask_client(workers=2) as client:
        pids = client.run(os.getpid)

        def on_chunk(chunk, rows):
            seen.extend(r["run_id"] for r in rows)
            got.update((r["run_id"], r) for r in rows)
            if killed:
                return
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:  # a worker with a chunk running
                busy = [w for w, keys in client.processing().items() if keys]
                if busy and busy[0] in pids:
                    killed.append(pids[busy[0]])
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return
                time.sleep(0.01)

        execute(chunks, on_chunk, client)
        pids = {**pids, **client.run(os.getpid)}
    assert killed and not psutil.pid_exists(killed[0])
    assert sorted(seen) == sorted(expected)  # every run exactly once
    assert {r["status"] for r in got.values()} == {"ok"}
    assert got == expected
    time.sleep(0.5)
    assert not any(psutil.pid_exists(p) for p in pids.values())


def test_lost_chunks_run_again_on_resume(tmp_path):
    """Rows of a lost chunk are not outcomes: resume reruns them; theirs win."""
    from toolkit.cli.grammar import parse_axis
    from toolkit.cli.parsing import format_disturbance
    from toolkit.sweep import SweepSpec, make_chunks
    from toolkit.sweep.execution import _chunk_failed
    from toolkit.sweep.results import ResultStore, columns

    spec = SweepSpec(("smc",), (parse_axis("smc.k2=2;4"),), {"scenario.duration": 0.2})
    names = columns(spec, ["x", "y"], 2)
    store = ResultStore(tmp_path, spec, names, disturbance_text=format_disturbance)
    chunks = make_chunks(spec, spec.base_scenario(), spec.runs(), 1)
    from toolkit.sweep import run_chunk

    store.write_chunk("zzz-lost", _chunk_failed(chunks[0], RuntimeError("gone")))
    store.write_chunk(chunks[1].chunk_id, run_chunk(chunks[1]))
    assert store.done_ids() == {chunks[1].runs[0].run_id}
    store.write_chunk("aaa-rerun", run_chunk(chunks[0]))  # sorts before the lost
    assert store.done_ids() == {r.run_id for r in spec.runs()}
    assert {r["status"] for r in store.table(spec.runs())} == {"ok"}


class TestTypedResults:
    """Parameter columns, run ids and sweep.json are typed and stable."""

    ARGS = ("--ctrl", "smc", "--duration", "0.2", "--workers", "0")

    def test_another_sweep_into_the_same_out_is_refused(self, tmp_path):
        """A folder holds one sweep: another is refused in one line, the same resumes.

        (Before, a second sweep mixed its chunks and figures with the first's.)
        """
        first = sweep_cli(*self.ARGS, "--grid", "smc.k2=5,8", "--out", tmp_path)
        assert first.returncode == 0, first.stderr
        assert [r["smc.k2"] for r in read_csv(tmp_path / "results.csv")] == ["5", "8"]
        second = sweep_cli(*self.ARGS, "--grid", "smc.k2=5;6,9", "--out", tmp_path)
        assert second.returncode == 2
        assert second.stderr == (
            f"error: {tmp_path} holds another sweep (its sweep.json differs); use "
            "a new --out or delete it\n"
        )
        assert second.stdout == ""
        third = sweep_cli(*self.ARGS, "--grid", "smc.k2=5,8", "--out", tmp_path)
        assert third.returncode == 0, third.stderr
        assert f"2 already in {tmp_path}, 0 to run" in third.stdout

    def test_text_and_number_values_of_one_axis_share_one_schema(self, tmp_path):
        """Numbers and vectors of one key in one sweep: one list column."""
        import pyarrow.parquet as pq

        proc = sweep_cli(*self.ARGS, "--grid", "smc.k2=5;6,9;8", "--out", tmp_path)
        assert proc.returncode == 0, proc.stderr
        rows = read_csv(tmp_path / "results.csv")
        assert [(r["smc.k2"], r["status"]) for r in rows] == [
            ("5", "ok"),
            ("6,9", "ok"),
            ("8", "ok"),
        ]
        table = pq.read_table(tmp_path / "chunks")  # every chunk file at once
        assert str(table.schema.field("smc.k2").type) == "list<element: double>"
        assert sorted(map(tuple, table.column("smc.k2").to_pylist())) == [
            (5.0,), (6.0, 9.0), (8.0,)
        ]  # fmt: skip

    def test_sweep_json_reads_back_with_the_same_ids(self, tmp_path):
        """--spec OUT/sweep.json is the same sweep: every run is already done."""
        proc = sweep_cli(
            *self.ARGS, "--grid", "smc.k2=5;6,9", "--grid",
            "scenario.disturbance=none;sin:1/0.5", "--set", "circle.radius=0.09",
            "--sample", "scenario.payload=uniform:0:0.3", "--samples", "2",
            "--out", tmp_path,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        manifest = json.loads((tmp_path / "sweep.json").read_text())
        assert manifest["format"] == 2
        table = read_csv(tmp_path / "results.csv")
        again = sweep_cli(
            "--spec", tmp_path / "sweep.json", "--workers", "0", "--out", tmp_path
        )
        assert again.returncode == 0, again.stderr
        assert "8 runs (smc over 2 axes, 2 draws of 1 keys per point)" in again.stdout
        assert f"8 already in {tmp_path}, 0 to run" in again.stdout
        assert read_csv(tmp_path / "results.csv") == table
        assert json.loads((tmp_path / "sweep.json").read_text()) == manifest

    def test_folder_of_an_older_version_is_refused(self, tmp_path):
        """A format-1 sweep.json (or chunks without one): one line, exit 2."""
        (tmp_path / "sweep.json").write_text('{"robot": "planar_2dof"}\n')
        proc = sweep_cli(*self.ARGS, "--out", tmp_path)
        assert proc.returncode == 2
        assert proc.stderr == (
            f"error: {tmp_path} was written by an older smc-toolkit (format 1); "
            "use a new --out\n"
        )
        (tmp_path / "sweep.json").unlink()
        (tmp_path / "chunks").mkdir()
        (tmp_path / "chunks" / "chunk-0.parquet").write_bytes(b"")
        proc = sweep_cli(*self.ARGS, "--out", tmp_path)
        assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1
        assert "use a new --out" in proc.stderr


def test_run_ids_hash_the_urdf_contents(tmp_path):
    """Editing the robot file changes the ids; the same bytes elsewhere do not."""
    from toolkit.cli.grammar import parse_axis
    from toolkit.sweep import SweepSpec

    source = ROOT / "toolkit" / "robot" / "urdf" / "planar_2dof.urdf"
    first, second = tmp_path / "a" / "arm.urdf", tmp_path / "b" / "arm.urdf"
    for path in (first, second):
        path.parent.mkdir()
        path.write_bytes(source.read_bytes())

    def ids(path):
        axis = parse_axis("smc.k2=5;8")
        return [r.run_id for r in SweepSpec(("smc",), (axis,), robot=str(path)).runs()]

    before = ids(first)
    assert ids(second) == before
    text = first.read_text()
    assert '<mass value="' in text
    first.write_text(text.replace('<mass value="', '<mass value="1', 1))
    after = ids(first)
    assert set(after).isdisjoint(before) and len(set(after)) == 2
