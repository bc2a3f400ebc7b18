"""A batch of runs gives, run by run, exactly what the serial simulate gives."""

import dataclasses

import numpy as np
import pytest

from tests.support.doubles import hold
from tests.support.scopes import per_module
from toolkit.control import CONTROLLERS, PPSMC, SMC, FTSMCGains, PPSMCGains, SMCGains
from toolkit.exceptions import BoundViolation, DimensionMismatch, InvalidParameter
from toolkit.robot.batch import BatchDynamics
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.conditions import (
    Conditions,
    PlantConditions,
    loop_conditions,
    plant_conditions,
)
from toolkit.sim.disturbances import PaperDisturbance, Sinusoid, Step
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import evaluate, paper_scenario, prepare
from toolkit.task import Timing

FIELDS = ("t", "q", "v", "q_d", "v_d", "tau", "s", "ee_position", "ee_desired")


@pytest.fixture(scope=per_module)
def experiment():
    return prepare(dataclasses.replace(paper_scenario(), timing=Timing(1.0)))


def serial(experiment, cls, run, substeps=1, progress=None):
    """The run alone: its plant conditions on a serial PinocchioPlant."""
    c = run.plant_conditions or PlantConditions(experiment.model)
    return simulate(
        PinocchioPlant(c.model, substeps, c.disturbance, c.friction),
        cls(experiment.model, run.gains),
        run.reference,
        run.q0,
        run.v0,
        run.loop_conditions,
        progress,
    )


def assert_same(batch, alone, model, axes):
    for name in FIELDS:
        a, b = getattr(alone, name), getattr(batch, name)
        if a is None:
            assert b is None, name
            continue
        np.testing.assert_array_equal(b, a)  # bit for bit
    assert (batch.bound is None) == (alone.bound is None)
    assert (batch.controller, batch.dt, batch.duration) == (
        alone.controller,
        alone.dt,
        alone.duration,
    )
    assert str(batch.divergence) == str(alone.divergence)
    if not alone.diverged and alone.ee_desired is not None:
        m1, m2 = evaluate(alone, model, axes), evaluate(batch, model, axes)
        for key in ("rmse", "max_error", "peak_torque", "chattering_index"):
            for label, value in getattr(m1, key).items():
                assert getattr(m2, key)[label] == pytest.approx(value, rel=1e-12)
        assert m1.settling_time_s == m2.settling_time_s


def conditions(model, **kwargs):
    """RunInputs' plant_conditions and loop_conditions keywords for these Conditions."""
    c = Conditions(**kwargs)
    return {
        "plant_conditions": plant_conditions(model, c, "end_effector"),
        "loop_conditions": loop_conditions(model, c),
    }


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_controller_matches_serial(experiment, name):
    """Mixed gains, starts and conditions: each run equals its serial run."""
    cls, ex = CONTROLLERS[name], experiment
    base = cls.gains_type()
    scaled = dataclasses.replace(
        base,
        **{
            f: np.asarray(getattr(base, f)) * [1.2, 0.9]
            for f in ("k1", "k2", "k4", "k6", "kp", "eta", "k")
            if hasattr(base, f)
        },
    )
    model = ex.model
    runs = [
        RunInputs(base, ex.q0, ex.v0, ex.reference),
        RunInputs(scaled, ex.q0 + [0.01, -0.01], ex.v0, ex.reference),
        RunInputs(
            base,
            ex.q0,
            ex.v0,
            ex.reference,
            **conditions(model, disturbance=PaperDisturbance(), noise_q=1e-4, seed=3),
        ),
        RunInputs(
            scaled,
            ex.q0,
            ex.v0 + 0.1,
            ex.reference,
            **conditions(model, mass_scale=1.2, payload=0.5, friction_coulomb=0.2),
        ),
    ]
    results = simulate_batch(cls, model, runs)
    for run, result in zip(runs, results):
        assert_same(result, serial(ex, cls, run), model, ex.scenario.axes)


def test_diverging_and_converging_runs(experiment):
    """A run that leaves its bound is frozen with the serial reason; others go on."""
    ex, model = experiment, experiment.model
    runs = [
        RunInputs(PPSMCGains(), ex.q0, ex.v0, ex.reference),
        RunInputs(
            PPSMCGains(),
            ex.q0,
            ex.v0,
            ex.reference,
            **conditions(model, torque_limit=(50.0,)),
        ),
        RunInputs(PPSMCGains(k5=12.0), ex.q0, ex.v0, ex.reference),
        RunInputs(
            PPSMCGains(),
            ex.q0,
            ex.v0,
            ex.reference,
            **conditions(model, disturbance=Step(0.3, [400.0, 0.0])),
        ),
    ]
    results = simulate_batch(PPSMC, model, runs)
    assert not results[0].diverged and not results[2].diverged
    assert isinstance(results[1].divergence, BoundViolation)
    assert results[1].divergence.time == pytest.approx(0.022)
    assert results[3].diverged
    for run, result in zip(runs, results):
        assert_same(result, serial(ex, PPSMC, run), model, ex.scenario.axes)


def test_runs_may_differ_in_envelope(experiment):
    """PPSMC runs with different envelopes (per-step terms) still match."""
    ex = experiment
    runs = [
        RunInputs(PPSMCGains(psi0=p, mu=m), ex.q0, ex.v0, ex.reference)
        for p, m in ((0.3, 10.0), (0.5, 5.0), (0.25, 20.0))
    ]
    for run, result in zip(runs, simulate_batch(PPSMC, ex.model, runs)):
        assert_same(result, serial(ex, PPSMC, run), ex.model, ex.scenario.axes)


def test_shared_fields_must_agree(experiment):
    """Gains that differ in a field that cannot vary per run are refused."""
    ex = experiment
    from toolkit.control import FTSMC

    runs = [
        RunInputs(FTSMCGains(a=5), ex.q0, ex.v0, ex.reference),
        RunInputs(FTSMCGains(a=3), ex.q0, ex.v0, ex.reference),
    ]
    with pytest.raises(InvalidParameter, match="share FTSMCGains.a"):
        simulate_batch(FTSMC, ex.model, runs)
    with pytest.raises(InvalidParameter, match="at least one run"):
        simulate_batch(SMC, ex.model, [])


def test_batched_dynamics_equal_serial(experiment, rng):
    """rneaInParallel/abaInParallel rows equal rnea/aba bit for bit."""
    model = experiment.model
    dynamics = BatchDynamics(model)
    q, v, a = (rng.normal(size=(8, 2)) for _ in range(3))
    tau = dynamics.inverse_dynamics(q, v, a)
    acc = dynamics.forward_dynamics(q, v, tau)
    for i in range(8):
        assert np.array_equal(tau[i], model.inverse_dynamics(q[i], v[i], a[i]))
        assert np.array_equal(acc[i], model.forward_dynamics(q[i], v[i], tau[i]))


def test_batch_of_smc_law_equals_serial_law(experiment, rng):
    """The batched law is the serial law row by row (same class, same math)."""
    model = experiment.model
    gains = [SMCGains(), SMCGains(k2=[3.0, 7.0])]
    batch = SMC.batched(model, gains)
    e, de, a_d = (rng.normal(size=(2, 2)) for _ in range(3))
    out = batch.acceleration(0.1, e, de, a_d)
    for i, g in enumerate(gains):
        alone = SMC(model, g).acceleration(0.1, e[i], de[i], a_d[i])
        assert np.array_equal(out.a[i], alone.a) and np.array_equal(out.s[i], alone.s)


def short(reference, count=200, t0=0.0):
    """The first ``count`` samples of ``reference``, its clock shifted by t0."""
    head = reference.head(count)
    return dataclasses.replace(head, t=head.t + t0)


def test_one_run_on_a_late_grid_matches_serial(experiment):
    """A batch of one run whose grid starts at t = 0.5 s is that serial run."""
    ex = experiment
    run = RunInputs(SMCGains(), ex.q0, ex.v0, short(ex.reference, t0=0.5))
    (result,) = simulate_batch(SMC, ex.model, [run])
    assert_same(result, serial(ex, SMC, run), ex.model, ex.scenario.axes)


def test_runs_with_their_own_references_match_serial(experiment):
    """Runs tracking different references each equal their serial run."""
    ex = experiment
    ref = short(ex.reference)
    other = dataclasses.replace(ref, q=ref.q + [0.01, -0.02])
    runs = [
        RunInputs(SMCGains(), ex.q0, ex.v0, ref),
        RunInputs(SMCGains(), ex.q0, ex.v0, other),
    ]
    for run, result in zip(runs, simulate_batch(SMC, ex.model, runs)):
        assert_same(result, serial(ex, SMC, run), ex.model, ex.scenario.axes)


@pytest.mark.parametrize(
    "disturbances",
    [
        [Sinusoid([2.0, 1.0], 3.0), Sinusoid(1.0, [2.0, 5.0], phase=0.5)],
        [Step(0.05, [5.0, -3.0]), PaperDisturbance()],
    ],
    ids=["sinusoids", "others"],
)
def test_every_run_conditioned_matches_serial(experiment, disturbances):
    """When every run has a disturbance, a torque limit and viscous and
    Coulomb friction, each run still equals its serial run."""
    ex, model = experiment, experiment.model
    runs = [
        RunInputs(
            SMCGains(),
            ex.q0,
            ex.v0,
            short(ex.reference),
            **conditions(
                model,
                disturbance=d,
                torque_limit=(limit,),
                friction_viscous=viscous,
                friction_coulomb=0.1,
            ),
        )
        for d, limit, viscous in zip(disturbances, (30.0, 40.0), (0.5, 1.5))
    ]
    for run, result in zip(runs, simulate_batch(SMC, model, runs)):
        assert_same(result, serial(ex, SMC, run), model, ex.scenario.axes)


def test_run_too_fast_is_frozen_with_the_serial_reason(experiment):
    """A run driven above the speed limit stops with the serial run's time,
    joint and reason; the other run goes on."""
    ex, model = experiment, experiment.model
    runs = [
        RunInputs(SMCGains(), ex.q0, ex.v0, short(ex.reference)),
        RunInputs(
            SMCGains(),
            ex.q0,
            ex.v0,
            short(ex.reference),
            **conditions(model, disturbance=Step(0.02, [0.0, 3e5])),
        ),
    ]
    results = simulate_batch(SMC, model, runs)
    assert not results[0].diverged
    assert "joint speed -1.82e+05 rad/s" in str(results[1].divergence)  # < 1e6
    for run, result in zip(runs, results):
        assert_same(result, serial(ex, SMC, run), model, ex.scenario.axes)


def test_grid_and_substeps_are_checked(experiment):
    """Two samples are enough; one is refused, and so are substeps that are
    not a positive integer and references of the wrong shape."""
    ex = experiment
    two = RunInputs(SMCGains(), ex.q0, ex.v0, short(ex.reference, 2))
    assert len(simulate_batch(SMC, ex.model, [two])[0].t) == 2
    alone = simulate(ex.model, SMC(ex.model), two.reference, ex.q0, ex.v0)
    assert len(alone.t) == 2
    one = RunInputs(SMCGains(), ex.q0, ex.v0, short(ex.reference, 1))
    with pytest.raises(InvalidParameter, match="at least two samples"):
        simulate_batch(SMC, ex.model, [one])
    for substeps in (0, 1.5, True):
        message = "substeps must be an integer from 1 to 10000"
        with pytest.raises(InvalidParameter, match=message):
            simulate_batch(SMC, ex.model, [two], substeps=substeps)
    ref = short(ex.reference, 2)
    bad = dataclasses.replace(ref, v=np.zeros((2, 3)))
    runs = [two, RunInputs(SMCGains(), ex.q0, ex.v0, bad)]
    with pytest.raises(DimensionMismatch, match=r"run 1: reference.v must have"):
        simulate_batch(SMC, ex.model, runs)


def test_logs_of_the_whole_batch_are_limited(experiment, monkeypatch):
    """The memory check counts every run: two runs whose logs fit one by
    one but not together are refused before running."""
    import toolkit.sim.simulation as simulation

    ex = experiment
    run = RunInputs(SMCGains(), ex.q0, ex.v0, short(ex.reference))
    one = simulation.log_bytes(200, ex.model.nq, ex.model.nv)
    monkeypatch.setattr(simulation, "memory_limit", lambda: int(1.5 * one))
    simulate_batch(SMC, ex.model, [run])
    with pytest.raises(InvalidParameter):
        simulate_batch(SMC, ex.model, [run, run])


def test_substeps_noise_and_progress_match_serial(experiment):
    """With two RK4 substeps, a sinusoidal disturbance, noise on q and q̇ in
    every run and a progress callback, each run equals its serial run and the
    progress calls are the serial ones."""
    ex, model = experiment, experiment.model
    reference = hold(ex.q0, duration=4.5)
    runs = [
        RunInputs(
            SMCGains(),
            ex.q0,
            ex.v0,
            reference,
            **conditions(
                model,
                disturbance=Sinusoid([3.0, 1.0], 40.0),
                noise_q=1e-4,
                noise_v=1e-2,
                seed=seed,
            ),
        )
        for seed in (1, 2)
    ]

    def recorder(calls):
        return lambda steps, k: calls.append((steps, k))

    calls = []
    batch = simulate_batch(SMC, model, runs, substeps=2, progress=recorder(calls))
    for run, result in zip(runs, batch):
        alone_calls = []
        alone = serial(ex, SMC, run, substeps=2, progress=recorder(alone_calls))
        assert_same(result, alone, model, ex.scenario.axes)
        assert calls == alone_calls == [(2000, 2000), (2000, 4000), (500, 4500)]


def test_tight_torque_limit_and_no_frame_positions(experiment):
    """A limit that clips torques of both signs gives the serial numbers; with
    frame_positions=False no frame position is logged."""
    ex, model = experiment, experiment.model
    runs = [
        RunInputs(
            SMCGains(),
            ex.q0,
            ex.v0 + dv,
            short(ex.reference),
            **conditions(model, torque_limit=(2.0,)),
        )
        for dv in (8.0, -8.0)
    ]
    results = simulate_batch(SMC, model, runs)
    assert results[0].tau.min() == -2.0 and results[1].tau.max() == 2.0
    for run, result in zip(runs, results):
        assert_same(result, serial(ex, SMC, run), model, ex.scenario.axes)
    bare = simulate_batch(SMC, model, runs, frame_positions=False)
    assert bare[0].ee_position is None and bare[0].ee_desired is None
    np.testing.assert_array_equal(bare[0].q, results[0].q)
