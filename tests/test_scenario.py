import numpy as np
import pytest

from toolkit.scenario import make_controller, run

TOLERANCE_AFTER_2S = 1e-4  # [m] end-effector error bound verified after 2 s


@pytest.fixture(scope="module", params=["smc", "ftsmc", "ppsmc"])
def paper_run(request, model, scenario, reference):
    return run(model, make_controller(request.param, model), scenario, reference)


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


def test_ppsmc_stays_in_bound(model, scenario, reference):
    """PPSMC keeps |e_i(t)| < δψ(t) at every control instant of the paper run."""
    ppsmc = run(model, make_controller("ppsmc", model), scenario, reference)
    res = ppsmc.result
    assert np.all(np.abs(res.q - res.q_d) < res.bound)
    assert ppsmc.metrics.bound_violations == 0
    np.testing.assert_allclose(res.bound[0], 0.8 * 0.3)
