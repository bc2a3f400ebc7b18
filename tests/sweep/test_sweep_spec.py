"""A sweep spec is validated before anything runs; ids are stable."""

import subprocess
import sys
import time
from pathlib import Path

import pytest

from toolkit.cli.grammar import parse_axis, parse_sample, spec_from_document
from toolkit.exceptions import InvalidParameter
from toolkit.study.parameters import ParameterError, UnknownParameter
from toolkit.sweep import Axis, SweepSpec, make_chunks, spec_document

SWEEP = Path(__file__).resolve().parents[2] / "examples" / "sweep.py"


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
        """KEY=V1,V2 gives typed values; with ';' vectors are kept whole."""
        assert parse_axis("smc.k2=5,8").values == ((5.0,), (8.0,))
        assert parse_axis("smc.k2=5,8;6,9").values == ((5.0, 8.0), (6.0, 9.0))
        assert parse_axis("circle.radius=0.08,0.1").values == (0.08, 0.1)

    def test_lin_and_log_ranges(self):
        """LO:HI:N and log:LO:HI:N give N spaced numbers, bounds included."""
        assert parse_axis("smc.lam=1:3:3").values == ((1.0,), (2.0,), (3.0,))
        assert parse_axis("smc.k2=log:1:100:3").values == ((1.0,), (10.0,), (100.0,))

    def test_unknown_key(self):
        """An unknown key is refused, naming it (the CLI adds its option)."""
        with pytest.raises(UnknownParameter) as err:
            Axis("smc.nope", (1.0,))
        assert str(err.value).startswith("unknown key 'smc.nope'; valid keys: smc.lam")
        with pytest.raises(InvalidParameter) as err:
            parse_axis("smc.nope=1")
        assert str(err.value) == (
            "--grid smc.nope: unknown --set key 'smc.nope' (see --list-keys)"
        )

    def test_typed_values_are_checked_by_the_schema(self):
        """A value of the wrong type is refused by the axis, naming the key."""
        with pytest.raises(ParameterError) as err:
            Axis("smc.k2", ("5",))
        assert str(err.value) == (
            "smc.k2=5: expected finite numbers (one, or one per joint)"
        )
        with pytest.raises(ParameterError, match="circle.radius"):
            Axis("circle.radius", (float("nan"),))

    def test_repeated_value(self):
        """A value given twice is refused."""
        with pytest.raises(InvalidParameter) as err:
            parse_axis("smc.k2=5;5")
        assert str(err.value) == "--grid smc.k2: repeated value [5.0]"

    def test_bad_range(self):
        """A malformed range names the expected form."""
        with pytest.raises(InvalidParameter, match="expected LO:HI:N"):
            parse_axis("smc.k2=1:3:2.5")
        with pytest.raises(InvalidParameter, match="positive bounds"):
            parse_axis("smc.k2=log:0:1:3")


class TestSweepSpec:
    def test_key_both_fixed_and_varied(self):
        """A key cannot be both fixed and varied."""
        with pytest.raises(InvalidParameter) as err:
            SweepSpec(("smc",), (parse_axis("smc.k2=5;8"),), {"smc.k2": 3.0})
        assert str(err.value) == "smc.k2: both fixed and varied (a grid axis)"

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
            {"circle.radius": 0.08},
            {"circle.radius": 0.1},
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
        a = SweepSpec(("smc",), fixed={"scenario.duration": 1.0}).runs()[0]
        b = SweepSpec(("smc",), fixed={"scenario.duration": 2.0}).runs()[0]
        assert a.run_id != b.run_id

    def test_equal_values_give_equal_ids(self):
        """An id hashes the typed value, not its spelling: 5 and 5.0 are one run."""
        a = SweepSpec(("smc",), (parse_axis("smc.k2=5;8"),)).runs()
        b = SweepSpec(("smc",), (Axis("smc.k2", (5.0, (8.0,))),)).runs()
        assert [r.run_id for r in a] == [r.run_id for r in b]

    def test_bad_value_fails_when_parsed(self):
        """Text that does not parse fails in the grammar, naming the option."""
        with pytest.raises(InvalidParameter) as err:
            parse_axis("smc.k2=5;x")
        assert str(err.value) == (
            "--grid smc.k2=x: expected numbers separated by commas (finite)"
        )

    def test_rejected_value_fails_when_chunked(self):
        """A value its object rejects fails before anything is simulated."""
        spec = SweepSpec(("smc",), (parse_axis("smc.k2=5;-1"),))
        with pytest.raises(ParameterError) as err:
            make_chunks(spec, spec.base_scenario(), spec.runs(), 64)
        assert str(err.value) == (
            "smc.k2=[-1.0]: SMCGains.k2 must be positive and finite, got [-1.0]"
        )
        assert err.value.key == "smc.k2"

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
        assert spec.axes[0].values == ((5.0,), (8.0, 9.0))
        with pytest.raises(InvalidParameter, match="unknown field"):
            spec_from_document({"controler": ["smc"]})

    def test_document_round_trips(self):
        """spec_document read back is the same spec: the same run ids."""
        spec = SweepSpec(
            ("smc", "ppsmc"),
            (
                parse_axis("smc.k2=5;6,9"),
                parse_axis("scenario.disturbance=none;paper;sin:1/0.5+step:0.1/2"),
                parse_axis("circle.radius=log:0.05:0.1:3"),
            ),
            {"scenario.duration": 0.2, "ftsmc.switching": "tanh", "smc.phi": 0.1},
            distributions=(parse_sample("scenario.payload=uniform:0:0.3"),),
            samples=2,
            seed=3,
        )
        again = SweepSpec(**spec_from_document(spec_document(spec)))
        assert [r.run_id for r in again.runs()] == [r.run_id for r in spec.runs()]
        runs = spec.runs()
        assert len({r.run_id for r in runs}) == spec.size == 2 * 3 * 3 * 2 + 9 * 2

    def test_document_of_another_format_is_refused(self):
        """A format this version does not read is one clear error."""
        with pytest.raises(InvalidParameter, match="format 3; this smc-toolkit reads"):
            spec_from_document({"format": 3})


class TestSweepCLIInput:
    def test_bad_value_exits_2_before_running(self, tmp_path):
        """A bad --grid value: exit 2, one line, no results written."""
        proc = sweep_cli("--ctrl", "smc", "--grid", "smc.k2=5;x", "--out", tmp_path)
        assert proc.returncode == 2
        assert proc.stderr.strip().splitlines() == [
            "error: --grid smc.k2=x: expected numbers separated by commas (finite)"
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


class TestMonteCarlo:
    def spec(self, seed=7, samples=5, **kwargs):
        return SweepSpec(
            ("smc", "ppsmc"),
            (parse_axis("circle.radius=0.08;0.1"),),
            distributions=(
                parse_sample("scenario.payload=uniform:0:2"),
                parse_sample("scenario.seed=uniform:0:9"),
                parse_sample("smc.k2=loguniform:1:100"),
            ),
            samples=samples,
            seed=seed,
            **kwargs,
        )

    def test_n_draws_for_every_grid_point(self):
        """Each controller's grid point gets N runs; other laws' keys are not drawn."""
        runs = self.spec().runs()
        assert len(runs) == self.spec().size == 2 * 2 * 5
        smc = [r for r in runs if r.controller == "smc"]
        ppsmc = [r for r in runs if r.controller == "ppsmc"]
        assert [r.sample for r in smc] == [0, 1, 2, 3, 4] * 2
        assert all(len(r.values) == 4 for r in smc)
        assert all("smc.k2" not in dict(r.values) for r in ppsmc)

    def test_reproducible_from_the_seed(self):
        """The same spec gives the same ids and values; another seed others."""
        a, b, c = self.spec().runs(), self.spec().runs(), self.spec(seed=8).runs()
        assert [(r.run_id, r.values) for r in a] == [(r.run_id, r.values) for r in b]
        assert {r.run_id for r in a}.isdisjoint(r.run_id for r in c)
        assert len({r.run_id for r in a}) == len(a)

    def test_draws_do_not_depend_on_order_or_grid(self):
        """A key's draws are the same whatever the other keys and the grid."""
        alone = SweepSpec(
            ("smc",),
            distributions=(parse_sample("scenario.payload=uniform:0:2"),),
            samples=5,
            seed=7,
        )
        payloads = [dict(r.values)["scenario.payload"] for r in alone.runs()]
        mixed = [dict(r.values) for r in self.spec().runs()]
        assert [m["scenario.payload"] for m in mixed[:5]] == payloads
        assert [m["scenario.payload"] for m in mixed[5:10]] == payloads

    def test_values_follow_their_distribution(self):
        """Floats in range and round-trip exactly; integer keys drawn as integers."""
        draws = [dict(r.values) for r in self.spec(samples=200).runs()]
        payload = [d["scenario.payload"] for d in draws]
        assert all(isinstance(p, float) and 0 <= p < 2 for p in payload)
        seeds = {d["scenario.seed"] for d in draws}
        assert seeds == set(range(10))
        assert all(type(d["scenario.seed"]) is int for d in draws)
        assert all(len(d["smc.k2"]) == 1 for d in draws if "smc.k2" in d)
        k2 = [d["smc.k2"][0] for d in draws if "smc.k2" in d]
        assert all(1 <= k < 100 for k in k2) and min(k2) < 3 and max(k2) > 30

    @pytest.mark.parametrize(
        "text, message",
        [
            ("scenario.payload=uniform:1:1",
             "--sample scenario.payload=uniform:1:1: need LO < HI, got 1:1"),
            ("scenario.payload=normal:0:-1",
             "--sample scenario.payload=normal:0:-1: STD must be >= 0, got -1"),
            ("scenario.payload=loguniform:0:1",
             "--sample scenario.payload=loguniform:0:1: loguniform needs LO > 0, "
             "got 0"),
            ("scenario.payload=beta:0:1",
             "--sample scenario.payload=beta:0:1: unknown distribution 'beta'; use "
             "KEY=uniform:LO:HI, KEY=normal:MEAN:STD, KEY=loguniform:LO:HI"),
            ("scenario.nope=uniform:0:1",
             "--sample scenario.nope: unknown --set key 'scenario.nope' (see "
             "--list-keys)"),
            ("smc.switching=uniform:0:1",
             "--sample smc.switching=uniform:0:1: cannot be sampled (takes string "
             "values); numeric keys only"),
            ("scenario.payload=uniform:a:1",
             "--sample scenario.payload=uniform:a:1: expected uniform:LO:HI "
             "(numbers)"),
            ("scenario.seed=uniform:0.2:0.8",
             "--sample scenario.seed=uniform:0.2:0.8: no integer between 0.2 and "
             "0.8"),
        ],
    )  # fmt: skip
    def test_bad_distribution(self, text, message):
        """Bad distributions and keys are refused with one exact line."""
        with pytest.raises(InvalidParameter) as err:
            parse_sample(text)
        assert str(err.value) == message

    def test_spec_conflicts(self):
        """A drawn key cannot be fixed or varied; several samples need a key."""
        payload = (parse_sample("scenario.payload=uniform:0:1"),)
        with pytest.raises(InvalidParameter, match="both drawn and fixed"):
            SweepSpec(("smc",), fixed={"scenario.payload": 1.0}, distributions=payload)
        with pytest.raises(InvalidParameter, match="both drawn and varied"):
            SweepSpec(("smc",), (parse_axis("scenario.payload=0,1"),),
                      distributions=payload)  # fmt: skip
        with pytest.raises(InvalidParameter, match="needs a key to draw"):
            SweepSpec(("smc",), samples=3)
        with pytest.raises(InvalidParameter, match="samples must be >= 1"):
            SweepSpec(("smc",), distributions=payload, samples=0)
        proc = sweep_cli("--ctrl", "smc", "--samples", "3", "--dry-run")
        assert proc.returncode == 2
        assert proc.stderr == (
            "error: --samples needs at least one --sample KEY=DIST\n"
        )

    def test_document(self):
        """A JSON spec's sample, samples and seed give the same runs."""
        kwargs = spec_from_document(
            {"controllers": ["smc", "ppsmc"], "grid": {"circle.radius": [0.08, 0.1]},
             "sample": {"scenario.payload": "uniform:0:2",
                        "scenario.seed": "uniform:0:9",
                        "smc.k2": "loguniform:1:100"},
             "samples": 5, "seed": 7}
        )  # fmt: skip
        assert [r.run_id for r in SweepSpec(**kwargs).runs()] == [
            r.run_id for r in self.spec().runs()
        ]

    def test_cli_bad_distribution_exits_2(self, tmp_path):
        """A bad --sample: exit 2 and one line before anything runs."""
        proc = sweep_cli(
            "--ctrl", "smc", "--sample", "scenario.payload=uniform:2:1",
            "--samples", "3", "--out", tmp_path,
        )  # fmt: skip
        assert proc.returncode == 2
        assert proc.stderr.strip().splitlines() == [
            "error: --sample scenario.payload=uniform:2:1: need LO < HI, got 2:1"
        ]
        assert not (tmp_path / "chunks").exists()

    def test_cli_monte_carlo_table_and_figures(self, tmp_path):
        """Drawn columns, the same table twice, and the distribution figures."""
        args = (
            "--ctrl", "smc,ppsmc", "--duration", "0.3", "--set",
            "scenario.noise_q=1e-4", "--sample", "scenario.payload=uniform:0:0.5",
            "--sample", "scenario.seed=uniform:0:99", "--samples", "3", "--seed",
            "4", "--workers", "0", "--plots", "--plot-metrics",
            "rmse.x,peak_torque.q1",
        )  # fmt: skip
        first = sweep_cli(*args, "--out", tmp_path / "a")
        second = sweep_cli(*args, "--out", tmp_path / "b")
        assert first.returncode == second.returncode == 0, first.stderr
        a = (tmp_path / "a" / "results.csv").read_text()
        assert a == (tmp_path / "b" / "results.csv").read_text()
        header = a.splitlines()[0]
        assert '"controller","sample","scenario.payload","scenario.seed","status"' in (
            header
        )
        assert "monte carlo ppsmc: median rmse.x" in first.stdout
        for name in ("mc_rmse_x", "mc_peak_torque_q1", "mc_failure_rate"):
            figure = tmp_path / "a" / "figures" / f"{name}.png"
            assert f"wrote {figure}" in first.stdout and figure.stat().st_size > 0
