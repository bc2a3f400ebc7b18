"""A sweep spec is validated before anything runs; ids are stable."""

import subprocess
import sys
import time
from pathlib import Path

import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.sweep import Axis, SweepSpec, make_chunks, parse_axis
from toolkit.sweep.spec import spec_from_document

SWEEP = Path(__file__).resolve().parent.parent / "examples" / "sweep.py"


def sweep_cli(*args, cwd=None, timeout=120):
    return subprocess.run(
        [sys.executable, str(SWEEP), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


class TestAxis:
    def test_values_split_on_semicolons(self):
        """KEY=V1,V2 gives the texts; with ';' vectors are kept whole."""
        assert parse_axis("smc.k2=5,8").values == ("5", "8")
        assert parse_axis("smc.k2=5,8;6,9").values == ("5,8", "6,9")

    def test_lin_and_log_ranges(self):
        """LO:HI:N and log:LO:HI:N give N spaced numbers, bounds included."""
        assert parse_axis("smc.lam=1:3:3").values == ("1", "2", "3")
        assert parse_axis("smc.k2=log:1:100:3").values == ("1", "10", "100")

    def test_unknown_key(self):
        """A key --set does not know is refused, naming it."""
        with pytest.raises(InvalidParameter) as err:
            Axis("smc.nope", ("1",))
        assert str(err.value) == (
            "--grid smc.nope: unknown --set key 'smc.nope' (see --list-keys)"
        )

    def test_repeated_value(self):
        """A value given twice is refused."""
        with pytest.raises(InvalidParameter, match="repeated value in 5;5"):
            parse_axis("smc.k2=5;5")

    def test_bad_range(self):
        """A malformed range names the expected form."""
        with pytest.raises(InvalidParameter, match="expected LO:HI:N"):
            parse_axis("smc.k2=1:3:2.5")
        with pytest.raises(InvalidParameter, match="positive bounds"):
            parse_axis("smc.k2=log:0:1:3")


class TestSweepSpec:
    def test_key_both_fixed_and_varied(self):
        """A key cannot be both --set and --grid."""
        with pytest.raises(InvalidParameter) as err:
            SweepSpec(("smc",), (parse_axis("smc.k2=5;8"),), ("smc.k2=3",))
        assert str(err.value) == "--set smc.k2=3: smc.k2 is also varied (--grid)"

    def test_unknown_controller(self):
        """An unknown controller is refused, listing the known ones."""
        with pytest.raises(InvalidParameter, match="unknown controller 'pid'"):
            SweepSpec(("pid",))

    def test_other_laws_gains_do_not_multiply_runs(self):
        """Varying smc.k2 multiplies the SMC runs only."""
        spec = SweepSpec(
            ("smc", "ppsmc"),
            (parse_axis("smc.k2=5;8;9"), parse_axis("circle.radius=0.08;0.1")),
        )
        runs = spec.runs()
        assert spec.size == len(runs) == 3 * 2 + 2
        assert [dict(r.values) for r in runs if r.controller == "ppsmc"] == [
            {"circle.radius": "0.08"},
            {"circle.radius": "0.1"},
        ]

    def test_ids_are_stable_and_distinct(self):
        """The same run has the same id in another spec order; runs differ."""
        a = SweepSpec(("smc", "ftsmc"), (parse_axis("smc.k2=5;8"),))
        b = SweepSpec(("ftsmc", "smc"), (parse_axis("smc.k2=8;5"),))
        ids_a = {(r.controller, r.values): r.run_id for r in a.runs()}
        ids_b = {(r.controller, r.values): r.run_id for r in b.runs()}
        assert ids_a == ids_b
        assert len(set(ids_a.values())) == len(ids_a)

    def test_changing_a_fixed_value_changes_the_ids(self):
        """A run of another duration is another run."""
        a = SweepSpec(("smc",), fixed=("scenario.duration=1",)).runs()[0]
        b = SweepSpec(("smc",), fixed=("scenario.duration=2",)).runs()[0]
        assert a.run_id != b.run_id

    def test_bad_value_fails_when_chunked(self):
        """A value that does not parse fails before anything is simulated."""
        spec = SweepSpec(("smc",), (parse_axis("smc.k2=5;x"),))
        with pytest.raises(InvalidParameter, match="--set smc.k2=x: expected"):
            make_chunks(spec, spec.base_scenario(), spec.runs(), 64)

    def test_chunks_group_batchable_runs(self):
        """Runs sharing the reference and shared gains go in one chunk."""
        spec = SweepSpec(
            ("smc", "ftsmc"),
            (
                parse_axis("smc.k2=5;8;9"),
                parse_axis("ftsmc.switching=sign;tanh"),
                parse_axis("circle.radius=0.08;0.1"),
            ),
        )
        chunks = make_chunks(spec, spec.base_scenario(), spec.runs(), 64)
        sizes = sorted(len(c.runs) for c in chunks)
        # smc: 3 per radius; ftsmc: the law is shared in a batch: 1 per (law, radius).
        assert sizes == [1, 1, 1, 1, 3, 3]

    def test_document(self):
        """A JSON spec gives the same spec as the options."""
        kwargs = spec_from_document(
            {"controllers": ["smc"], "grid": {"smc.k2": [5, "8,9"]}, "set": []}
        )
        spec = SweepSpec(**kwargs)
        assert spec.axes[0].values == ("5", "8,9")
        with pytest.raises(InvalidParameter, match="unknown field"):
            spec_from_document({"controler": ["smc"]})


class TestSweepCLIInput:
    def test_bad_value_exits_2_before_running(self, tmp_path):
        """A bad --grid value: exit 2, one line, no results written."""
        proc = sweep_cli("--ctrl", "smc", "--grid", "smc.k2=5;x", "--out", tmp_path)
        assert proc.returncode == 2
        assert proc.stderr.strip().splitlines() == [
            "error: --set smc.k2=x: expected numbers separated by commas (finite)"
        ]
        assert not (tmp_path / "chunks").exists()

    @pytest.mark.slow
    def test_unreachable_scheduler_fails_within_seconds(self, tmp_path):
        """Nobody at --scheduler: exit 2 with one line, within seconds."""
        import socket

        with socket.socket() as s:  # a loopback port nobody listens on
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        start = time.monotonic()
        proc = sweep_cli(
            "--ctrl",
            "smc",
            "--duration",
            "0.1",
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
            "--connect-timeout",
            "2",
            "--out",
            tmp_path,
        )
        elapsed = time.monotonic() - start
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith(
            f"error: --scheduler tcp://127.0.0.1:{port}: no Dask scheduler answered "
            "within 2 s"
        )
        assert len(proc.stderr.strip().splitlines()) == 1
        assert elapsed < 20
