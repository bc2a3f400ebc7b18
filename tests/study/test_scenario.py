from dataclasses import replace

import numpy as np
import pytest

from toolkit.cli.parsing import format_disturbance
from toolkit.control import SMC, PPSMCGains, SMCGains
from toolkit.exceptions import InitialConditionError
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.study.experiment import make_controller, prepare, run
from toolkit.study.report import format_table, study_document
from toolkit.task.timing import Timing

TOLERANCE_AFTER_2S = 1e-4  # [m] end-effector error bound verified after 2 s


@pytest.fixture(scope="module")
def experiment(scenario):
    return prepare(scenario, runs=3)


@pytest.fixture(scope="module", params=["smc", "ftsmc", "ppsmc"])
def paper_run(request, experiment):
    return run(experiment, make_controller(experiment, request.param))


class TestPaperScenario:
    def test_converges_onto_circle(self, paper_run):
        """Every controller puts the end effector within 0.1 mm after 2 s."""
        late = paper_run.result.t >= 2.0
        err = np.linalg.norm(
            paper_run.result.ee_position - paper_run.result.ee_desired, axis=1
        )
        assert not paper_run.result.diverged
        assert err[late].max() < TOLERANCE_AFTER_2S
        assert paper_run.metrics.settling_time_s < 1.0

    def test_starts_from_paper_point(self, paper_run):
        """The run starts at (0.45, 0.26) with the 5 cm / 4 cm initial error."""
        m = paper_run.metrics
        assert m.max_error["x"] == pytest.approx(0.05, abs=1e-9)
        assert m.max_error["y"] >= 0.3 - 0.3 * np.sin(np.pi / 3) - 1e-9


def test_ppsmc_stays_in_bound(experiment):
    """PPSMC keeps |e_i(t)| < δψ(t) at every control instant of the paper run."""
    ppsmc = run(experiment, make_controller(experiment, "ppsmc"))
    res = ppsmc.result
    assert np.all(np.abs(res.q - res.q_d) < res.bound)
    assert ppsmc.metrics.bound_violations == 0
    np.testing.assert_allclose(res.bound[0], 0.8 * 0.3)


class TestScenarioValue:
    def test_paper_scenario(self, scenario):
        """The paper's §4.1 values: planar arm, q0 = (π/3, -π/3) at rest, 10 s
        at 1 ms, Table 2 gains."""
        assert scenario.robot.name == "planar_2dof"
        assert scenario.robot.frame == "end_effector"
        assert scenario.start.q0 == pytest.approx((np.pi / 3, -np.pi / 3))
        assert scenario.start.v0 == (0.0, 0.0)
        assert scenario.timing == Timing(10.0, 1e-3, 1)
        assert scenario.gains_for("ppsmc") == PPSMCGains()
        assert scenario.is_paper

    def test_changes_make_it_another_scenario(self, scenario):
        """Timing, conditions or non-default gains leave the paper scenario;
        the default gains spelled out do not."""
        assert not replace(scenario, timing=Timing(2.0)).is_paper
        assert not replace(
            scenario, timing=replace(scenario.timing, duration=2)
        ).is_paper
        assert not replace(
            scenario, conditions=Conditions(disturbance=PaperDisturbance())
        ).is_paper
        custom = replace(scenario, gains={"ppsmc": PPSMCGains(psi0=0.4)})
        assert not custom.is_paper
        assert custom.gains_for("ppsmc").psi0.tolist() == [0.4]
        assert custom.gains_for("smc") == SMCGains()
        assert replace(scenario, gains={"ppsmc": PPSMCGains()}).is_paper

    def test_initial_state_is_checked(self, scenario):
        """make_controller refuses a PPSMC whose bound excludes the start."""
        tight = replace(
            scenario, timing=Timing(0.1), gains={"ppsmc": PPSMCGains(psi0=0.2)}
        )
        experiment = prepare(tight)
        with pytest.raises(InitialConditionError) as info:
            make_controller(experiment, "ppsmc")
        assert "use psi0 above 0.2275 (e.g. ppsmc.psi0=0.284)" in str(info.value)
        assert isinstance(make_controller(experiment, "smc"), SMC)

    def test_report_of_another_scenario(self, scenario):
        """The table shows the paper's Table 3 only for the paper's scenario;
        the JSON document reports the scenario and the gains actually used."""
        short = replace(scenario, timing=Timing(0.2))
        experiment = prepare(short)
        runs = {"smc": run(experiment, make_controller(experiment, "smc"))}
        table = format_table(runs, list(short.axes), 2, paper=short.is_paper)
        assert "(the paper's Table 3 is not shown" in table
        assert "paper = Table 3" in format_table(runs, list(short.axes), 2)
        doc = study_document(
            short,
            runs,
            experiment.q0,
            experiment.v0,
            disturbance_text=format_disturbance,
        )
        assert doc["scenario"]["duration_s"] == 0.2
        assert doc["scenario"]["conditions"]["disturbance"] == "none"
        assert doc["gains"]["smc"]["k2"] == [5.0]
        assert doc["results"]["smc"]["diverged"] is False
