"""A sweep spec is validated before anything runs; ids are stable."""

import subprocess
import sys
import time
from pathlib import Path

import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.sweep import Axis, SweepSpec, make_chunks, parse_axis
from toolkit.sweep.spec import parse_sample, spec_from_document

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
        payload = [float(d["scenario.payload"]) for d in draws]
        assert all(0 <= p < 2 for p in payload)
        assert all(repr(float(d["scenario.payload"])) == d["scenario.payload"]
                   for d in draws)  # fmt: skip
        seeds = {d["scenario.seed"] for d in draws}
        assert seeds == {str(i) for i in range(10)}
        k2 = [float(d["smc.k2"]) for d in draws if "smc.k2" in d]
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
             "--sample smc.switching: cannot be sampled (takes string values); "
             "numeric keys only"),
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
        """A drawn key cannot be fixed or varied; --samples needs a --sample."""
        payload = (parse_sample("scenario.payload=uniform:0:1"),)
        with pytest.raises(InvalidParameter, match="also fixed"):
            SweepSpec(("smc",), fixed=("scenario.payload=1",), distributions=payload)
        with pytest.raises(InvalidParameter, match="also varied"):
            SweepSpec(("smc",), (parse_axis("scenario.payload=0,1"),),
                      distributions=payload)  # fmt: skip
        with pytest.raises(InvalidParameter, match="--samples needs at least one"):
            SweepSpec(("smc",), samples=3)
        with pytest.raises(InvalidParameter, match="--samples must be >= 1"):
            SweepSpec(("smc",), distributions=payload, samples=0)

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
