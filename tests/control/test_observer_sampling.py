"""The observer's sampling condition: required L Ts < 2, enforced L Ts < 1 on
every loop (simulate, simulate_batch, toolkit.run, run_loop) before a step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.support.pendulum import LENGTH, MASS, Pendulum
from tests.support.scopes import per_module
from toolkit.control import SMC, SMCGains
from toolkit.control.observer import estimate, observed_gains, with_observer
from toolkit.exceptions import InvalidParameter
from toolkit.realtime import InProcessArm, LoopOptions, run_loop
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import paper_scenario, prepare, run
from toolkit.task import Timing

TS = 1e-3
REFUSED = "L Ts = 1.5 >= 1.*use L < 1000"


@pytest.fixture(scope=per_module)
def experiment():
    return prepare(dataclasses.replace(paper_scenario(), timing=Timing(0.05)))


def observed(model, gain):
    """SMC+DOB with observer gain ``gain`` [1/s], built by hand (no Scenario)."""
    return with_observer(SMC)(model, observed_gains(SMC, observer_gain=gain))


def test_simulate_refuses_l_ts_of_one_or_more(experiment):
    """toolkit.simulate on a hand-built controller (main: ran it)."""
    ex = experiment
    with pytest.raises(InvalidParameter, match=REFUSED):
        simulate(
            PinocchioPlant(ex.model),
            observed(ex.model, 1500.0),
            ex.reference,
            ex.q0,
            ex.v0,
        )


def test_run_refuses_a_hand_built_controller(experiment):
    """toolkit.run(experiment, controller) with L Ts = 1.5 (main: ran it)."""
    with pytest.raises(InvalidParameter, match=REFUSED):
        run(experiment, observed(experiment.model, 1500.0))


def test_simulate_batch_refuses_one_bad_run(experiment):
    """One run of the batch with L Ts >= 1 stops the batch before a step."""
    ex = experiment
    gains = [observed_gains(SMC, observer_gain=g) for g in (20.0, 1500.0)]
    runs = [RunInputs(g, ex.q0, ex.v0, ex.reference) for g in gains]
    with pytest.raises(InvalidParameter, match=REFUSED):
        simulate_batch(with_observer(SMC), ex.model, runs)


def test_run_loop_refuses_before_any_io(experiment):
    """run_loop checks before it reads the arm (main: ran 50 cycles)."""
    ex = experiment

    class Untouched(InProcessArm):
        def read(self):
            raise AssertionError("the arm was read")

    arm = Untouched(PinocchioPlant(ex.model), ex.q0, ex.v0, TS)
    options = LoopOptions(1000.0, 0.05, paced=False)
    with pytest.raises(InvalidParameter, match=REFUSED):
        run_loop(arm, observed(ex.model, 1500.0), ex.reference, options)


def test_just_below_one_runs(experiment):
    """L Ts = 0.999 runs on every path; a law without an observer never refuses."""
    ex = experiment
    assert run(ex, observed(ex.model, 999.0)).result.divergence is None
    SMC(ex.model).check_sampling(1.0)


def sampled_estimate_error(l_ts: float, seconds: float = 2.0) -> np.ndarray:
    """δ̂ - δ per period of SMC+DOB on one joint under a constant δ = 3 rad/s²,
    the loop run by hand (no check): ë = a* + δ held over each period."""
    gains = observed_gains(SMC, SMCGains(switching="sat", phi=0.05), l_ts / TS)
    law = with_observer(SMC)(Pendulum(), gains)
    q, v, zero, delta = np.array([0.1]), np.zeros(1), np.zeros(1), 3.0
    out = np.empty(round(seconds / TS))
    with np.errstate(all="ignore"):
        for k in range(len(out)):
            tau = law.compute_unchecked(k * TS, q, v, zero, zero, zero).tau
            a = (tau - Pendulum().gravity(q)) / (MASS * LENGTH**2) + delta
            out[k] = estimate(law.state.dob_z, v, law._observer_gain)[0] - delta
            law.advance(TS)
            q, v = q + TS * v + TS * TS / 2 * a, v + TS * a
    return out


def test_what_is_required_and_what_is_enforced():
    """Pole 1 - L Ts: L Ts = 0.5 converges without alternating; 1.5 and 1.9
    converge alternating every period (stable, refused by the toolkit); 2.1
    diverges."""
    for l_ts in (0.5, 1.5, 1.9):
        err = sampled_estimate_error(l_ts)
        assert np.abs(err[-500:]).max() < 1e-9, l_ts
        first = err[1:20]
        flips = np.sum(np.diff(np.sign(first)) != 0)
        assert flips == (18 if l_ts > 1 else 0), l_ts
    assert not np.abs(sampled_estimate_error(2.1)[-1]) < 1e6
