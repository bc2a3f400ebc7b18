"""ISMC under a torque limit: z does not wind up, the sliding mode holds throughout."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.support.programs import flat_metrics
from tests.support.scopes import per_module
from toolkit.control import TorqueLimit
from toolkit.control.ismc import ISMC, ISMCGains
from toolkit.control.observer import estimate, observed_gains, with_observer
from toolkit.realtime import InProcessArm, LoopOptions, run_loop
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.conditions import Conditions
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import entry_from_logs, paper_scenario, prepare, run
from toolkit.study.report import result_entry
from toolkit.task import Timing

#: The nominal tuning of docs/controllers.md (compare_laws.py under 50 N m).
TUNED = ISMCGains(lam=33.2, k1=38.2, k2=1.03)
#: compare_laws.py's budget [N m]: it binds over the first ~65 ms only.
LIMIT = 50.0


def limited(limit: float | None = LIMIT, duration: float = 3.0):
    """The paper scenario, ``duration`` long, under a torque limit (or none)."""
    conditions = Conditions() if limit is None else Conditions(torque_limit=(limit,))
    return dataclasses.replace(
        paper_scenario(), timing=Timing(duration=duration), conditions=conditions
    )


@pytest.fixture(scope=per_module)
def experiment():
    return prepare(limited())


@pytest.fixture(scope=per_module)
def tuned_run(experiment):
    return run(experiment, ISMC(experiment.model, TUNED)).result


def test_the_limit_binds_in_the_transient_only(tuned_run):
    """The scenario the next tests need: clipped early, free after 0.5 s."""
    clipped = np.any(np.abs(tuned_run.tau) >= LIMIT, axis=1)
    assert clipped[:10].all()
    assert not clipped[tuned_run.t > 0.5].any()


def test_ismc_slides_once_the_limit_releases(tuned_run):
    """After the transient s keeps changing sign on every joint and stays small
    (main: no sign change after 1 s, median |s| 6.3 and 12.6 rad/s)."""
    late = tuned_run.t >= 1.0
    s = tuned_run.s[late]
    flips = np.sum(np.diff(np.sign(s), axis=0) != 0, axis=0)
    assert np.all(flips > 100)
    assert np.all(np.median(np.abs(s), axis=0) < 20 * TUNED.k2 * tuned_run.dt)


def test_ismc_s_stays_near_zero_while_clipped(tuned_run):
    """Back-calculation: ṡ = -k₂ sw(s) on the model while the limit binds, so
    s stays as near 0 through the clip as without a limit (its sampling error,
    here 0.019 rad/s; main: 12.6 rad/s)."""
    free = prepare(limited(None, 0.3))
    unlimited = np.abs(run(free, ISMC(free.model, TUNED)).result.s).max()
    assert unlimited < 0.03
    assert np.abs(tuned_run.s).max() < 2 * unlimited


def test_no_clip_no_change():
    """A limit that never binds gives the run without one, bit for bit."""
    free = prepare(limited(None, 0.5))
    loose = prepare(limited(1e6, 0.5))
    a = run(free, ISMC(free.model, TUNED)).result
    b = run(loose, ISMC(loose.model, TUNED)).result
    np.testing.assert_array_equal(a.s, b.s)
    np.testing.assert_array_equal(a.state["z"], b.state["z"])


def test_the_observer_estimates_delta_not_the_limits_shortfall(experiment):
    """ISMC+DOB under the limit, no disturbance: δ̂ stays near 0 as without a
    limit (main: the shortfall read as a disturbance, |δ̂| up to 381 rad/s²)."""
    cls = with_observer(ISMC)
    gains = observed_gains(ISMC, TUNED)
    result = run(experiment, cls(experiment.model, gains)).result
    assert np.any(np.abs(result.tau) >= LIMIT)
    d_hat = estimate(result.state["dob_z"], result.v - result.v_d, gains.observer_gain)
    assert np.abs(d_hat).max() < 1.0
    late = result.t >= 0.5
    assert np.abs(result.s[late]).max() < 20 * TUNED.k2 * result.dt


def test_a_batch_equals_its_serial_runs_under_the_limit():
    """Rows clipped and unclipped in one batch: each the serial run, bit for bit."""
    short = prepare(limited(LIMIT, 0.3))
    gains = [TUNED, ISMCGains(lam=2.0, k1=1.0, k2=1.0)]  # the second never clips
    runs = [
        RunInputs(
            g,
            short.q0,
            short.v0,
            short.reference,
            loop_conditions=short.loop_conditions,
        )
        for g in gains
    ]
    results = simulate_batch(ISMC, short.model, runs)
    for g, got in zip(gains, results):
        serial = run(short, ISMC(short.model, g)).result
        for name in ("q", "tau", "s"):
            np.testing.assert_array_equal(getattr(got, name), getattr(serial, name))
        np.testing.assert_array_equal(got.state["z"], serial.state["z"])
    assert np.abs(results[0].tau).max() == LIMIT
    assert np.abs(results[1].tau).max() < LIMIT


def test_run_loop_tells_the_law_the_clipped_torque(experiment):
    """A user's loop (run_loop + TorqueLimit) gives toolkit.run's ISMC run."""
    short = prepare(limited(LIMIT, 1.0))
    expected = result_entry(run(short, ISMC(short.model, TUNED)))
    arm = InProcessArm(PinocchioPlant(short.model), short.q0, short.v0, 1e-3)
    options = LoopOptions(1000.0, len(short.reference.t) / 1000.0, paced=False)
    limit = TorqueLimit.from_model(short.model, LIMIT)
    result = run_loop(arm, ISMC(short.model, TUNED), short.reference, options, limit)
    entry = entry_from_logs(
        short.model, short.reference, **result.logs(), axes=short.scenario.axes
    )
    a, b = flat_metrics(entry), flat_metrics(expected)
    for key in b:
        assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-300), key
    assert result.report.clipped > 0
