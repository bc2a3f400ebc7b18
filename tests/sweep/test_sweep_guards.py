"""Sweeps and tuning refuse bad input up front, in one line (issue #19).

Each class of the issue, each with a case that failed before: sizes refused
from arithmetic, a scheduler that does not speak Dask, the output folder's
own files, metrics and bounds validated before the search, infeasible
tuning, the check command and the generation count.
"""

from __future__ import annotations

import http.server
import json
import threading
import time

import pyarrow.parquet as pq
import pytest

from toolkit.cli import sweep as sweep_cli
from toolkit.cli import tune as tune_cli
from toolkit.cli.sweep import check_execution
from toolkit.exceptions import InvalidParameter
from toolkit.sweep.execution import max_workers
from toolkit.sweep.spec import MAX_RUNS, Axis, Sample, SweepSpec, spaced
from toolkit.sweep.tuning import BOUND_TOLERANCE, Bound, TuningResult, TuningSpec

FAST = ("--ctrl", "smc", "--duration", "0.2", "--workers", "0")


def run(main, *args):
    """Exit status of ``main(args)`` (SystemExit of argparse included)."""
    try:
        return main([str(a) for a in args])
    except SystemExit as stop:
        return stop.code


def one_line_error(capsys, start):
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith(f"error: {start}"), captured.err
    return captured


class TestSizes:
    """Sizes come from the spec's arithmetic, before any value is built."""

    def test_a_huge_axis_is_refused_from_its_count(self, capsys, tmp_path):
        """2e9 values: refused in well under a second, nothing allocated."""
        start = time.perf_counter()
        code = run(
            sweep_cli.main, *FAST, "--grid", "smc.k2=1:10:2000000000", "--out", tmp_path
        )
        assert code == 2
        assert time.perf_counter() - start < 1.0
        one_line_error(capsys, "--grid smc.k2=1:10:2000000000: N = 2000000000")
        with pytest.raises(InvalidParameter, match="more than a sweep may hold"):
            spaced(1.0, 10.0, MAX_RUNS + 1)

    def test_the_run_count_is_a_product_of_axis_sizes(self, capsys, tmp_path):
        """1001 x 1000 values: refused by the product, before any run is made."""
        code = run(
            sweep_cli.main, *FAST, "--grid", "smc.k2=1:10:1001", "--grid",
            "smc.lam=1:10:1000", "--out", tmp_path, "--dry-run",
        )  # fmt: skip
        assert code == 2
        one_line_error(capsys, "the sweep has 1001000 runs, more than 1000000")

    def test_a_dry_run_of_the_largest_sweep_counts_quickly(self, capsys, tmp_path):
        """10^6 runs: counted, not materialised (it took 5 minutes before)."""
        start = time.perf_counter()
        code = run(
            sweep_cli.main, *FAST, "--grid", "smc.k2=1:10:1000", "--grid",
            "smc.lam=1:10:1000", "--out", tmp_path, "--dry-run",
        )  # fmt: skip
        assert code == 0
        assert time.perf_counter() - start < 10.0
        out = capsys.readouterr().out
        assert "sweep: 1000000 runs" in out and "1000000 to run" in out
        assert not (tmp_path / "sweep.json").exists()

    def test_a_dry_run_checks_every_axis_value(self, capsys, tmp_path):
        code = run(
            sweep_cli.main, *FAST, "--grid", "smc.k2=-1:10:1000", "--grid",
            "smc.lam=1:10:1000", "--out", tmp_path, "--dry-run",
        )  # fmt: skip
        assert code == 2
        one_line_error(capsys, "--grid smc.k2=")

    def test_workers_are_capped(self, capsys, tmp_path):
        """--workers 10000 flooded 'Too many open files'; now one line."""
        code = run(sweep_cli.main, *FAST[:-1], "10000", "--out", tmp_path)
        assert code == 2
        one_line_error(capsys, f"--workers 10000: at most {max_workers()}")
        check_execution(max_workers(), 5.0)  # the cap itself is allowed
        code = run(tune_cli.main, "--tune", "smc.k2=1:40", "--workers", "10000")
        assert code == 2
        one_line_error(capsys, "--workers 10000")


@pytest.mark.parametrize("timeout", ["inf", "nan", "0", "-1"])
def test_connect_timeout_must_be_finite_and_positive(capsys, tmp_path, timeout):
    code = run(sweep_cli.main, *FAST, "--connect-timeout", timeout, "--out", tmp_path)
    assert code == 2
    one_line_error(capsys, "--connect-timeout must be a positive finite")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def test_a_scheduler_address_that_speaks_http_times_out(capsys, tmp_path):
    """An HTTP server on the port: refused within --connect-timeout (hung before)."""
    pytest.importorskip("distributed")
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        start = time.perf_counter()
        code = run(
            sweep_cli.main, "--ctrl", "smc", "--duration", "0.2", "--scheduler",
            address, "--connect-timeout", "1", "--out", tmp_path,
        )  # fmt: skip
        assert time.perf_counter() - start < 10.0
    finally:
        server.shutdown()
    assert code == 2
    answered = "no Dask scheduler answered within 1 s"
    one_line_error(capsys, f"--scheduler {address}: {answered}")


class TestOutputFolder:
    """The folder's own entries, checked before any run."""

    @pytest.mark.parametrize(
        "entry, folder",
        [("chunks", False), ("results.csv", True), ("figures", False),
         ("sweep.json", True)],
    )  # fmt: skip
    def test_entries_of_the_wrong_type_are_refused_up_front(
        self, capsys, tmp_path, entry, folder
    ):
        path = tmp_path / entry
        path.mkdir() if folder else path.write_text("x")
        code = run(sweep_cli.main, *FAST, "--out", tmp_path)
        assert code == 2
        want = "a file" if folder else "a folder"
        one_line_error(capsys, f"--out {tmp_path}: {path} is not {want}")
        assert sorted(p.name for p in tmp_path.iterdir()) == [entry]

    @pytest.mark.parametrize("content", [b"", b"PAR1 truncated"])
    def test_an_unreadable_chunk_is_skipped_and_its_runs_rerun(
        self, capsys, tmp_path, content
    ):
        args = (*FAST, "--grid", "smc.k2=5,8", "--chunk-size", "1", "--out", tmp_path)
        assert run(sweep_cli.main, *args) == 0
        chunks = sorted((tmp_path / "chunks").glob("chunk-*.parquet"))
        assert len(chunks) == 2
        chunks[0].write_bytes(content)
        capsys.readouterr()
        assert run(sweep_cli.main, *args) == 0
        captured = capsys.readouterr()
        warnings = [x for x in captured.err.splitlines() if x.startswith("warning")]
        assert len(warnings) == 1 and str(chunks[0]) in warnings[0], captured.err
        assert "1 already in" in captured.out and "1 to run" in captured.out
        ids = pq.read_table(tmp_path / "chunks").column("run_id").to_pylist()
        assert len(ids) == len(set(ids)) == 2  # every run exactly once
        # the chunk was rewritten in place: the next rerun is clean
        assert run(sweep_cli.main, *args) == 0
        assert "warning" not in capsys.readouterr().err

    def test_sweep_json_is_written_atomically(self, tmp_path, monkeypatch):
        """sweep.json goes through outputs.write_text (temp file + rename)."""
        seen = []
        real = sweep_cli.write_text
        monkeypatch.setattr(
            sweep_cli, "write_text", lambda p, t: seen.append(p) or real(p, t)
        )
        assert run(sweep_cli.main, *FAST, "--out", tmp_path) == 0
        assert seen == [tmp_path / "sweep.json"]
        assert json.loads(seen[0].read_text())["format"] == 2


class TestValidatedBeforeTheSearch:
    """--metric and --tune bounds are checked before anything runs."""

    @pytest.mark.parametrize("metric", ["status", "error", "divergence", "rmse.z"])
    def test_sweep_metric_must_be_a_numeric_metric_of_this_arm(
        self, capsys, tmp_path, metric
    ):
        code = run(sweep_cli.main, *FAST, "--metric", metric, "--out", tmp_path)
        assert code == 2
        one_line_error(capsys, f"--metric {metric}: not a numeric metric of this arm")
        assert not any(tmp_path.iterdir())

    @pytest.mark.parametrize("metric", ["status", "rmse.z", "diverged"])
    def test_tune_metric_must_be_a_numeric_metric(self, capsys, metric):
        code = run(
            tune_cli.main, "--tune", "smc.k2=1:40", "--duration", "0.2",
            "--metric", metric, "--workers", "0",
        )  # fmt: skip
        assert code == 2
        captured = one_line_error(capsys, f"--metric {metric}: not a numeric")
        assert "generation 1" not in captured.out

    @pytest.mark.parametrize(
        "bound, shown",
        [("smc.k2=-1:5", "smc.k2=-1:5: outside the gain's valid range (0, inf)"),
         ("smc.k2=0:5", "smc.k2=0:5: outside the gain's valid range (0, inf)")],
    )  # fmt: skip
    def test_bounds_outside_the_valid_range_are_refused(self, capsys, bound, shown):
        code = run(tune_cli.main, "--tune", bound, "--workers", "0")
        assert code == 2
        captured = one_line_error(capsys, f"--tune {shown}")
        assert "RuntimeError" not in captured.err

    def test_an_infeasible_tuning_exits_1(self, capsys, tmp_path):
        """Every candidate penalised: exit 1 and one error line (was exit 0)."""
        code = run(
            tune_cli.main, "--ctrl", "ppsmc", "--tune", "ppsmc.c=10:20",
            "--set", "scenario.start_offset=0.1,0.1", "--set", "ppsmc.psi0=0.02",
            "--set", "ppsmc.psi_inf=0.01", "--duration", "0.2", "--popsize", "5",
            "--maxiter", "1", "--workers", "0", "--json", tmp_path / "t.json",
        )  # fmt: skip
        assert code == 1
        captured = capsys.readouterr()
        errors = [x for x in captured.err.splitlines() if x.startswith("error")]
        assert errors == [
            next(x for x in errors if x.startswith("error: no feasible gains"))
        ]
        assert json.loads((tmp_path / "t.json").read_text())["feasible"] is False


def test_maxiter_counts_generations_and_bounds_are_flagged(capsys, tmp_path):
    """--maxiter 3 runs 3 populations; a gain tuned onto its bound is flagged."""
    code = run(
        tune_cli.main, "--tune", "smc.k2=1:40", "--tune", "smc.lam=1:30",
        "--duration", "0.3", "--popsize", "3", "--maxiter", "3", "--workers", "0",
        "--json",
        tmp_path / "t.json",
    )  # fmt: skip
    assert code == 0
    captured = capsys.readouterr()
    generations = [x for x in captured.out.splitlines() if x.startswith("generation")]
    assert [x.split(":")[0] for x in generations] == [
        "generation 1", "generation 2", "generation 3"
    ]  # fmt: skip
    doc = json.loads((tmp_path / "t.json").read_text())
    assert doc["generations"] == 3 and doc["evaluations"] == 3 * 6
    near = [
        key
        for key, (low, high) in doc["bounds"].items()
        if min(doc["best"][key] - low, high - doc["best"][key])
        <= BOUND_TOLERANCE * (high - low)
    ]
    assert doc["on_bound"] == near
    assert ("warning: tuned onto the search bound" in captured.err) == bool(near)


def test_on_bound_flags_exactly_the_gains_at_a_bound():
    spec = TuningSpec(
        SweepSpec(("smc",)),
        (Bound("smc.k2", 1.0, 11.0), Bound("smc.lam", 1.0, 11.0)),
    )

    def result(k2, lam):
        best = {"smc.k2": k2, "smc.lam": lam}
        return TuningResult(best, 1.0, True, 1, 1, ())

    width = 10.0 * BOUND_TOLERANCE
    assert result(1.0, 6.0).on_bound(spec) == ["smc.k2"]
    on = 0.99 * width
    assert result(11.0 - on, 1.0 + on).on_bound(spec) == ["smc.k2", "smc.lam"]
    assert result(11.0 - 1.01 * width, 1.0 + 1.01 * width).on_bound(spec) == []


def test_check_command_names_the_console_script_outside_the_checkout():
    """Run as smc-tune (a pip install): smc-circle-tracking, not examples/."""
    assert tune_cli.circle_tracking_program("/usr/bin/smc-tune") == [
        "smc-circle-tracking"
    ]
    assert tune_cli.circle_tracking_program("/nowhere/tune_gains.py") == [
        "smc-circle-tracking"
    ]


class TestAxesThatChangeNothing:
    """A varied or drawn key that concerns none of the sweep's controllers is
    refused before planning (it used to be accepted and silently ignored)."""

    def test_another_laws_gain(self):
        with pytest.raises(InvalidParameter, match=r"^ppsmc\.psi0 changes none"):
            SweepSpec(("smc",), axes=(Axis("ppsmc.psi0", (0.3, 0.4)),))

    def test_a_drawn_gain_of_another_law(self):
        sample = Sample("ppsmc.psi0", "uniform", 0.3, 0.4)
        with pytest.raises(InvalidParameter, match=r"^ppsmc\.psi0 changes none"):
            SweepSpec(("smc",), distributions=(sample,), samples=3)

    def test_the_observer_gain_without_an_observed_law(self):
        with pytest.raises(InvalidParameter, match="disturbance observer"):
            SweepSpec(("smc", "ppsmc"), axes=(Axis("observer.gain", (50.0, 90.0)),))

    def test_keys_of_a_listed_law_or_the_scenario_are_taken(self):
        spec = SweepSpec(
            ("smc+dob", "ppsmc"),
            axes=(
                Axis("observer.gain", (50.0, 90.0)),
                Axis("ppsmc.psi0", (0.3, 0.4)),
                Axis("circle.radius", (0.05, 0.08)),
            ),
        )
        assert (
            spec.size == 2 * 2 + 2 * 2
        )  # smc+dob: gain x radius; ppsmc: psi0 x radius
