"""Velocity sensing in the simulator: exact, Levant's differentiator, filtered FD."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.programs import circle_tracking as cli
from tests.support.scopes import per_module
from toolkit.cli.parsing import format_disturbance
from toolkit.control import PPSMC, SMC, SMCGains
from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.conditions import Conditions, LoopConditions, loop_conditions
from toolkit.sim.differentiators import FilteredDifference, LevantDifferentiator
from toolkit.sim.noise import MeasurementNoise
from toolkit.sim.sensing import (
    DEFAULT_CUTOFF,
    DEFAULT_LIPSCHITZ,
    LEVANT_ORDER,
    Sensing,
    velocity_estimator,
)
from toolkit.study import paper_scenario, prepare
from toolkit.study.engine import Trial, batch_key, experiment_for, run_trials
from toolkit.study.parameters import ParameterError, valid_keys, with_parameters
from toolkit.study.report import study_document
from toolkit.sweep.spec import SweepSpec
from toolkit.task import Timing

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "circle_tracking.py"
FIELDS = ("t", "q", "v", "tau", "s", "ee_position")
NOISE = MeasurementNoise(1e-4, 1e-3, seed=3)


@pytest.fixture(scope=per_module)
def experiment():
    """The paper's experiment, 1 s."""
    return prepare(dataclasses.replace(paper_scenario(), timing=Timing(1.0)))


def run(experiment, sensing=None, noise=None, cls=SMC, gains=None):
    """One serial run of the paper arm with this sensing (None: LoopConditions())."""
    loop = (
        LoopConditions(noise)
        if sensing is None
        else LoopConditions(noise, None, sensing)
    )
    controller = cls(experiment.model, gains or cls.gains_type())
    return simulate(
        experiment.model,
        controller,
        experiment.reference,
        experiment.q0,
        experiment.v0,
        loop,
    )


def assert_same(a, b):
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), name)


class Spy(SMC):
    """SMC that records the (q, v) each compute sees."""

    seen: list

    def compute(self, t, q, v, q_d, v_d, a_d, terms=None):
        self.seen.append((np.array(q), np.array(v)))
        return super().compute_unchecked(t, q, v, q_d, v_d, a_d, terms)


class TestSensing:
    def test_defaults(self):
        """Exact by default; the stated constants of Levant and the filter."""
        s = Sensing()
        assert s.exact and s.velocity == "exact"
        assert s.levant_lipschitz == (DEFAULT_LIPSCHITZ,) == (2000.0,)
        assert s.fd_cutoff == DEFAULT_CUTOFF == 50.0
        assert LoopConditions().sensing == s

    @pytest.mark.parametrize(
        "kwargs, message",
        [
            (
                {"velocity": "foo"},
                "velocity must be one of exact, levant, fd, got 'foo'",
            ),
            (
                {"fd_cutoff": -1.0},
                "fd_cutoff must be a positive finite number [Hz], got -1.0",
            ),
            (
                {"fd_cutoff": float("nan")},
                "fd_cutoff must be a positive finite number [Hz], got nan",
            ),
            (
                {"levant_lipschitz": (10.0, 0.0)},
                "levant_lipschitz must be positive finite numbers [rad/s^3], got "
                "(10.0, 0.0)",
            ),
            (
                {"levant_lipschitz": ()},
                "levant_lipschitz must be positive finite numbers [rad/s^3], got ()",
            ),
        ],
    )
    def test_bad_settings(self, kwargs, message):
        """A bad source or setting is refused, naming it and the value."""
        with pytest.raises(InvalidParameter) as err:
            Sensing(**kwargs)
        assert str(err.value) == message

    def test_per_joint_lipschitz(self, experiment):
        """L is one value or one per joint; another count is refused before a run."""
        assert Sensing("levant", (1.0, 2.0)).lipschitz_for(2).tolist() == [1.0, 2.0]
        assert Sensing("levant", 5).lipschitz_for(3).tolist() == [5.0] * 3
        with pytest.raises(DimensionMismatch) as err:
            loop_conditions(
                experiment.model, Conditions(), Sensing("levant", (1, 2, 3))
            )
        assert str(err.value) == (
            "levant_lipschitz has 3 values for a 2-joint arm; give 1 or 2"
        )

    def test_estimators_built(self):
        """Exact builds nothing; levant and fd build their estimator at Ts."""
        assert velocity_estimator([Sensing()], 1e-3, 2) is None
        levant = velocity_estimator([Sensing("levant", (300.0,))], 1e-3, 2)
        assert isinstance(levant, LevantDifferentiator)
        assert levant.order == LEVANT_ORDER and levant.dt == 1e-3
        assert levant.lipschitz.tolist() == [300.0, 300.0]
        fd = velocity_estimator([Sensing("fd", fd_cutoff=20.0)], 2e-3, 2)
        assert isinstance(fd, FilteredDifference)
        assert fd.cutoff.tolist() == [20.0] and fd.dt == 2e-3

    def test_batch_shares_the_source(self):
        """Runs of a batch with different sources are refused, naming them."""
        with pytest.raises(InvalidParameter) as err:
            velocity_estimator([Sensing("fd"), Sensing("levant")], 1e-3, 2)
        assert str(err.value) == (
            "the runs of a batch must share the velocity sensing, got fd, levant; "
            "run them in separate batches"
        )

    def test_arm_whose_q_is_not_a_vector_is_refused(self):
        """Estimating v needs q to be a vector (no continuous joints); exact not."""

        class Circular:
            nv, is_vector_space = 2, False

        with pytest.raises(InvalidParameter) as err:
            loop_conditions(Circular(), Conditions(), Sensing("fd"))
        assert str(err.value) == (
            "velocity estimation differentiates q element by element, and this "
            "arm's configuration is not a vector (continuous or free joints); use "
            "velocity exact"
        )
        assert loop_conditions(Circular(), Conditions()).sensing.exact

    def test_loop_conditions_refuse_other_values(self):
        """LoopConditions.sensing must be a Sensing."""
        with pytest.raises(InvalidParameter):
            LoopConditions(None, None, "levant")  # type: ignore[arg-type]


class TestLoop:
    def test_exact_is_unchanged(self, experiment):
        """Exact (any settings) gives the numbers of a run without the option."""
        for noise in (None, NOISE):
            plain = run(experiment, None, noise)
            assert_same(run(experiment, Sensing(), noise), plain)
            tuned = Sensing("exact", (7.0,), 3.0)
            assert_same(run(experiment, tuned, noise), plain)

    @pytest.mark.parametrize("source", ["levant", "fd"])
    @pytest.mark.parametrize("cls", [SMC, PPSMC])
    def test_estimated_runs_converge(self, source, cls):
        """SMC and PPSMC converge on the paper arm with an estimated velocity."""
        ex = prepare(dataclasses.replace(paper_scenario(), timing=Timing(3.0)))
        result = run(ex, Sensing(source), NOISE, cls)
        assert not result.diverged
        last = result.t >= 2.0
        error = np.linalg.norm(result.ee_position - result.ee_desired, axis=1)
        assert error[last].max() < 2e-3  # m, after a 0.05 m start offset
        exact = run(ex, None, NOISE, cls)
        assert not np.array_equal(result.tau, exact.tau)  # the estimate was used

    @pytest.mark.parametrize("source", ["levant", "fd"])
    def test_controller_sees_the_estimate_of_the_measured_q(self, experiment, source):
        """The law's v is the estimator's, fed the noisy q, reset with (q0, v0)."""
        spy = Spy(experiment.model, SMCGains())
        spy.seen = []
        sensing = Sensing(source)
        result = simulate(
            experiment.model,
            spy,
            experiment.reference,
            experiment.q0,
            experiment.v0,
            LoopConditions(NOISE, None, sensing),
        )
        count = len(result.t)
        noise_q, _ = NOISE.samples(count, 2)
        measured = np.array([q for q, _ in spy.seen])
        np.testing.assert_array_equal(measured, result.q + noise_q)
        estimator = velocity_estimator([sensing], float(result.t[1] - result.t[0]), 2)
        estimator.reset(experiment.q0, experiment.v0)
        expected = np.array([estimator.update(q) for q in measured])
        np.testing.assert_array_equal(np.array([v for _, v in spy.seen]), expected)
        assert not np.allclose(expected, result.v, atol=1e-3)  # not the true v

    def test_levant_starts_at_v0(self, experiment):
        """Without noise Levant's first estimate is v0 exactly (z(0) = (q0, v0, 0))."""
        spy = Spy(experiment.model, SMCGains())
        spy.seen = []
        v0 = np.array([0.3, -0.2])
        simulate(
            experiment.model,
            spy,
            experiment.reference,
            experiment.q0,
            v0,
            LoopConditions(None, None, Sensing("levant")),
        )
        np.testing.assert_array_equal(spy.seen[0][1], v0)

    @pytest.mark.parametrize("source", ["levant", "fd"])
    def test_batch_equals_serial(self, experiment, source):
        """Batched runs (own noise, L or cutoff) equal their serial runs bit for bit."""
        settings = [
            Sensing(source, (2000.0,), 50.0),
            Sensing(source, (500.0, 3000.0), 20.0),
            Sensing(source, (800.0,), 80.0),
        ]
        noises = [NOISE, None, MeasurementNoise(2e-4, 0.0, seed=9)]
        gains = [SMCGains(), SMCGains(k2=(4.0, 3.0)), SMCGains(lam=(8.0, 8.0))]
        runs = [
            RunInputs(
                g,
                experiment.q0,
                experiment.v0,
                experiment.reference,
                loop_conditions=LoopConditions(n, None, s),
            )
            for s, n, g in zip(settings, noises, gains)
        ]
        batch = simulate_batch(SMC, experiment.model, runs)
        for r, result in zip(runs, batch):
            alone = run(
                experiment,
                r.loop_conditions.sensing,
                r.loop_conditions.noise,
                SMC,
                r.gains,
            )
            assert_same(result, alone)

    def test_batch_refuses_mixed_sources(self, experiment):
        """simulate_batch refuses runs with different velocity sources."""
        runs = [
            RunInputs(
                SMCGains(),
                experiment.q0,
                experiment.v0,
                experiment.reference,
                loop_conditions=LoopConditions(None, None, Sensing(s)),
            )
            for s in ("exact", "fd")
        ]
        with pytest.raises(InvalidParameter, match="share the velocity sensing"):
            simulate_batch(SMC, experiment.model, runs)


class TestStudy:
    def test_keys(self):
        """sensing.velocity, .levant_lipschitz and .fd_cutoff are typed keys."""
        keys = valid_keys()
        for name in ("velocity", "levant_lipschitz", "fd_cutoff"):
            assert f"sensing.{name}" in keys
        scenario = with_parameters(
            paper_scenario(),
            {
                "sensing.velocity": "fd",
                "sensing.fd_cutoff": 20,
                "sensing.levant_lipschitz": (100.0, 200.0),
            },
        )
        assert scenario.sensing == Sensing("fd", (100.0, 200.0), 20.0)
        assert not scenario.is_paper
        with pytest.raises(ParameterError) as err:
            with_parameters(paper_scenario(), {"sensing.fd_cutoff": -1.0})
        assert str(err.value) == (
            "sensing.fd_cutoff=-1.0: fd_cutoff must be a positive finite number "
            "[Hz], got -1.0"
        )

    def test_engine_distinguishes_the_settings(self):
        """Trials differing only in sensing get their own loop, batch and run id."""
        base = dataclasses.replace(paper_scenario(), timing=Timing(0.5))
        scenarios = [
            base,
            with_parameters(base, {"sensing.velocity": "levant"}),
            with_parameters(base, {"sensing.velocity": "fd"}),
            with_parameters(
                base, {"sensing.velocity": "fd", "sensing.fd_cutoff": 20.0}
            ),
        ]
        trials = [Trial(s, "smc") for s in scenarios]
        assert len({batch_key(t) for t in trials[:3]}) == 3
        prepared = prepare(base)
        loops = [experiment_for(prepared, s).loop_conditions.sensing for s in scenarios]
        assert loops == [s.sensing for s in scenarios]
        outcomes = run_trials(trials, strict=True)
        taus = [o.run.result.tau for o in outcomes]
        for i in range(len(taus)):
            for j in range(i):
                assert not np.array_equal(taus[i], taus[j]), (i, j)
        assert [o.batch_size for o in outcomes] == [1, 1, 2, 2]
        alone = run_trials([trials[3]], strict=True)[0].run.result.tau
        np.testing.assert_array_equal(taus[3], alone)
        spec = SweepSpec(("smc",))
        ids = {
            spec.run_id("smc", values)
            for values in (
                (),
                (("sensing.velocity", "levant"),),
                (("sensing.velocity", "fd"),),
                (("sensing.velocity", "fd"), ("sensing.fd_cutoff", 20.0)),
            )
        }
        assert len(ids) == 4

    def test_json_key_only_when_estimated(self, experiment):
        """The --json document gets scenario.velocity only when v is estimated."""

        def document(scenario):
            return study_document(scenario, {}, disturbance_text=format_disturbance)

        assert "velocity" not in document(paper_scenario())["scenario"]
        levant = with_parameters(paper_scenario(), {"sensing.velocity": "levant"})
        assert document(levant)["scenario"]["velocity"] == {
            "source": "levant",
            "lipschitz": [2000.0],
            "order": 2,
        }
        fd = with_parameters(paper_scenario(), {"sensing.velocity": "fd"})
        assert document(fd)["scenario"]["velocity"] == {
            "source": "fd",
            "cutoff_hz": 50.0,
        }


ROOT = EXAMPLE.parent.parent


@pytest.mark.slow
class TestCommandLine:
    @pytest.mark.parametrize(
        "args, message",
        [
            (
                ["--velocity", "foo"],
                "error: --velocity foo: velocity must be one of exact, levant, fd, "
                "got 'foo'",
            ),
            (
                ["--velocity", "fd", "--set", "sensing.fd_cutoff=-5"],
                "error: --set sensing.fd_cutoff=-5: fd_cutoff must be a positive "
                "finite number [Hz], got -5.0",
            ),
        ],
    )
    def test_bad_values_exit_2(self, tmp_path, args, message):
        """A bad source or cutoff: one line, exit 2, nothing simulated."""
        out = tmp_path / "out.json"
        proc = cli(*args, "--json", str(out), cwd=tmp_path)
        assert proc.returncode == 2
        assert proc.stderr.splitlines() == [message]
        assert proc.stdout == "" and not out.exists()

    def test_velocity_option_end_to_end(self, tmp_path):
        """--velocity levant runs and says so in the JSON; exact keeps the document."""
        docs = {}
        for source in ("exact", "levant"):
            out = tmp_path / f"{source}.json"
            proc = cli(
                "--ctrl", "smc", "--duration", "0.5", "--velocity", source,
                "--json", str(out), cwd=tmp_path,
            )  # fmt: skip
            assert proc.returncode == 0, proc.stderr
            docs[source] = json.loads(out.read_text())
        plain = tmp_path / "plain.json"
        proc = cli(
            "--ctrl", "smc", "--duration", "0.5", "--json", str(plain), cwd=tmp_path
        )
        assert json.loads(plain.read_text()) == docs["exact"]
        assert docs["levant"]["scenario"]["velocity"]["source"] == "levant"
        smc = docs["levant"]["results"]["smc"]
        assert (
            smc["chattering_index"]
            != docs["exact"]["results"]["smc"]["chattering_index"]
        )

    def test_example_prints_the_table(self, tmp_path):
        """examples/velocity_sensing.py prints a row per (noise, law), 3 cells each."""
        proc = subprocess.run(
            [sys.executable, str(ROOT / "examples" / "velocity_sensing.py"),
             "--robot", "planar_2dof", "--duration", "0.5"],
            capture_output=True, text=True, cwd=tmp_path, timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        rows = [x for x in proc.stdout.splitlines() if x.startswith("| planar_2dof")]
        assert len(rows) == 4
        for row in rows:
            cells = row.strip("| ").split(" | ")[3:]
            assert len(cells) == 3 and all(" / " in c for c in cells), row
