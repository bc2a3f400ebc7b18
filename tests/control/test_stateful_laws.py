"""Super-twisting, adaptive and integral SMC, the disturbance observer, law state."""

import dataclasses

import numpy as np
import pytest

from tests.support.doubles import hold
from tests.support.scopes import per_module
from toolkit.control import (
    ASMC,
    ISMC,
    SMC,
    STA,
    ASMCGains,
    ISMCGains,
    SMCGains,
    STAGains,
)
from toolkit.control.observer import observed_gains, with_observer
from toolkit.control.sta import GainConditionWarning, lyapunov_certified
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.conditions import Conditions, loop_conditions, plant_conditions
from toolkit.sim.disturbances import PaperDisturbance, Sinusoid, Step
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import paper_scenario, prepare
from toolkit.study.scenario import robot_scenario
from toolkit.task import Timing

PAPER = PaperDisturbance().for_joints(2)
STATEFUL = [STA, ASMC, ISMC, with_observer(SMC), with_observer(STA)]


@pytest.fixture(scope=per_module)
def experiment():
    return prepare(dataclasses.replace(paper_scenario(), timing=Timing(1.0)))


def run(ex, controller, reference=None, disturbance=None, q0=None, dt=None):
    plant = PinocchioPlant(ex.model, 1, disturbance)
    reference = ex.reference if reference is None else reference
    q0 = ex.q0 if q0 is None else q0
    return simulate(plant, controller, reference, q0, np.zeros(ex.model.nv))


def test_sta_torque_is_continuous(experiment):
    """Per-step torque increments are O(Ts) (halving Ts halves them), not O(k)."""
    ex = experiment
    q_d = ex.reference.q[0]
    steps = {}
    for dt in (1e-3, 5e-4):
        ref = hold(q_d, 1.0, dt)
        sta = run(ex, STA(ex.model), ref, q0=q_d + [0.05, -0.05])
        smc = run(ex, SMC(ex.model), ref, q0=q_d + [0.05, -0.05])
        late = sta.t > 0.5
        steps[dt] = np.abs(np.diff(sta.tau[late], axis=0)).max()
        jumps = np.abs(np.diff(smc.tau[late], axis=0)).max()
        assert steps[dt] < 0.02 * jumps  # SMC's sign(s) jumps by ~2 k2 M
    assert steps[5e-4] < 0.65 * steps[1e-3]


def test_sta_reaches_s_and_ds_zero_under_lipschitz_disturbance(experiment):
    """s and ṡ reach an O(Ts) band in finite time and stay (|dδ/dt| bounded)."""
    ex = experiment
    q_d = ex.reference.q[0]
    disturbance = Sinusoid(amplitude=[2.0, 1.0], frequency=[0.5, 0.5])
    res = run(ex, STA(ex.model), hold(q_d, 2.0), disturbance, q0=q_d + [0.1, -0.1])
    small = np.all(np.abs(res.s) < 1e-3, axis=1)
    reach = int(np.argmax(small))
    assert small[reach] and res.t[reach] < 1.0
    assert small[reach:].all()
    ds = np.diff(res.s[reach:], axis=0) / res.dt
    assert np.abs(ds).max() < 0.5  # an O(Ts) band; |δ| is about 5 rad/s^2
    assert np.abs(res.s[0]).max() > 0.5  # it did have to reach


def test_sta_gain_condition():
    """The Lyapunov check accepts the defaults, refuses k2 <= L, and warns."""
    g = STAGains()
    assert lyapunov_certified(g.k1, g.k2, g.lipschitz).all()
    assert not lyapunov_certified(15.0, 9.0, 10.0)
    assert not lyapunov_certified(0.5, 30.0, 10.0)
    assert lyapunov_certified([10.0, 0.5], 30.0, 10.0).tolist() == [True, False]
    assert STA.gain_warning(g) is None
    assert "lipschitz L = 40 rad" in STA.gain_warning(STAGains(lipschitz=40.0))


def test_sta_warns_for_weak_gains(model):
    with pytest.warns(GainConditionWarning, match="Moreno & Osorio"):
        STA(model, STAGains(k2=5.0))


def test_asmc_gain_bounded_and_stops_growing_in_layer(experiment):
    ex = experiment
    gains = ASMCGains(k_min=0.5, k_max=8.0, eps=0.02, rate=500.0)
    for disturbance in (None, PAPER):
        res = run(ex, ASMC(ex.model, gains), disturbance=disturbance)
        k = res.state["gain"]
        assert k.min() >= 0.5 and k.max() <= 8.0
        assert k.max() > 0.5 + 1e-6  # it adapted
        inside = np.abs(res.s[:-1]) < 0.02
        assert inside.any()
        assert np.all(np.diff(k, axis=0)[inside] <= 0.0)


def test_asmc_gains_validate():
    with pytest.raises(Exception, match="k_min < k_max"):
        ASMCGains(k_min=5.0, k_max=1.0)


def test_ismc_starts_on_the_surface(experiment):
    """s(0) = 0 and s stays in an O(Ts) band: no reaching phase (unlike SMC)."""
    ex = experiment
    ismc = run(ex, ISMC(ex.model))
    smc = run(ex, SMC(ex.model))
    np.testing.assert_array_equal(ismc.s[0], 0.0)
    assert np.abs(ismc.s).max() < 20 * ISMCGains().k2 * ismc.dt
    assert np.abs(smc.s[0]).max() > 0.5


def test_ismc_no_reaching_under_disturbance(experiment):
    ex = experiment
    res = run(ex, ISMC(ex.model, ISMCGains(k2=20.0)), disturbance=PAPER)
    assert np.abs(res.s).max() < 20 * 20.0 * res.dt


def test_observer_estimate_converges_with_its_time_constant(experiment):
    """A constant torque d: δ̂ → M⁻¹d with time constant 1/L."""
    ex = experiment
    q_d = ex.reference.q[0]
    gain = 20.0
    d = np.array([3.0, -1.0])
    cls = with_observer(SMC)
    ctrl = cls(ex.model, observed_gains(SMC, SMCGains(k2=0.01), gain))
    res = run(ex, ctrl, hold(q_d, 0.5), Step(0.0, d), q0=q_d)
    delta = np.array([np.linalg.solve(ex.model.mass_matrix(q), d) for q in res.q])
    d_hat = res.state["dob_z"] + gain * (res.v - res.v_d)
    gap = np.linalg.norm(d_hat - delta, axis=1) / np.linalg.norm(delta, axis=1)
    tau = round(1.0 / gain / res.dt)
    assert gap[tau] == pytest.approx(np.exp(-1.0), abs=0.05)
    assert gap[5 * tau] < 0.02


def test_observer_leaves_tracking_unchanged_without_disturbance(experiment):
    ex = experiment
    for cls in (SMC, STA):
        alone = run(ex, cls(ex.model))
        observed = run(ex, with_observer(cls)(ex.model))
        # Only the zero-order hold's own O(Ts) mismatch is seen (and fed back).
        assert np.abs(observed.q - alone.q).max() < 1e-3
        rmse = [np.sqrt(np.mean((r.q - r.q_d)[100:] ** 2)) for r in (alone, observed)]
        assert rmse[1] == pytest.approx(rmse[0], rel=0.02)


def test_observer_covers_what_the_switching_gain_does_not(experiment):
    """SMC with k2 below the disturbance: the observer restores the tracking."""
    ex = experiment
    d, weak = PAPER, SMCGains(k2=0.2)
    alone = run(ex, SMC(ex.model, weak), disturbance=d)
    observed = run(
        ex, with_observer(SMC)(ex.model, observed_gains(SMC, weak)), disturbance=d
    )
    late = alone.t > 0.8
    err = np.abs(alone.q - alone.q_d)[late].max()
    assert np.abs(observed.q - observed.q_d)[late].max() < 0.2 * err


def test_observer_gain_too_high_for_ts(model):
    ctrl = with_observer(SMC)(model, observed_gains(SMC, observer_gain=2000.0))
    with pytest.raises(Exception, match="use L < 1000"):
        ctrl.check_sampling(1e-3)


def test_state_is_reset_by_start_and_advanced_once(model):
    """compute reads the state and leaves it; advance moves it once; start drops it."""
    ctrl = STA(model)
    q, v = np.array([0.3, -0.2]), np.zeros(2)
    zero = np.zeros(2)
    first = ctrl.compute(0.0, q, v, zero, zero, zero)
    again = ctrl.compute(0.0, q, v, zero, zero, zero)
    np.testing.assert_array_equal(first.tau, again.tau)
    np.testing.assert_array_equal(ctrl.state.w, 0.0)
    ctrl.advance(1e-3)
    np.testing.assert_allclose(ctrl.state.w, -1e-3 * 30.0 * np.sign(first.s))
    ctrl.advance(1e-3)  # no compute since: no second step
    np.testing.assert_allclose(ctrl.state.w, -1e-3 * 30.0 * np.sign(first.s))
    ctrl.start(0.0)
    assert ctrl.state is None
    assert ctrl.state_fields() == ("w",)
    assert SMC(model).state_fields() == ()


def test_logged_state_and_reuse(experiment):
    """The result logs the state by field; a reused controller repeats its run."""
    ex = experiment
    ctrl = STA(ex.model)
    a, b = run(ex, ctrl), run(ex, ctrl)
    assert set(a.state) == {"w"} and a.state["w"].shape == a.s.shape
    np.testing.assert_array_equal(a.state["w"], b.state["w"])
    np.testing.assert_array_equal(a.tau, b.tau)
    assert run(ex, SMC(ex.model)).state is None


@pytest.mark.parametrize("cls", STATEFUL, ids=lambda c: c.name)
def test_batched_equals_serial(experiment, cls):
    ex, model = experiment, experiment.model
    base = cls.gains_type()
    scaled = dataclasses.replace(
        base,
        **{
            f: np.asarray(getattr(base, f)) * [1.2, 0.9]
            for f in ("k1", "k2", "observer_gain", "rate")
            if hasattr(base, f)
        },
    )
    c = Conditions(disturbance=PaperDisturbance(), mass_scale=1.2, noise_q=1e-4)
    disturbed = {
        "plant_conditions": plant_conditions(model, c, "end_effector"),
        "loop_conditions": loop_conditions(model, c),
    }
    runs = [
        RunInputs(base, ex.q0, ex.v0, ex.reference),
        RunInputs(scaled, ex.q0 + [0.01, -0.01], ex.v0, ex.reference, **disturbed),
    ]
    results = simulate_batch(cls, model, runs)
    for r, res in zip(runs, results):
        p = r.plant_conditions
        plant = (
            PinocchioPlant(model)
            if p is None
            else PinocchioPlant(p.model, 1, p.disturbance, p.friction)
        )
        alone = simulate(
            plant, cls(model, r.gains), r.reference, r.q0, r.v0, r.loop_conditions
        )
        for name in ("q", "v", "tau", "s"):
            np.testing.assert_array_equal(getattr(res, name), getattr(alone, name))
        assert set(res.state) == set(alone.state) == set(cls.state_type._fields)
        for name, x in alone.state.items():
            np.testing.assert_array_equal(res.state[name], x)


@pytest.mark.parametrize("robot", ["planar_2dof", "ur5", "panda"])
@pytest.mark.parametrize(
    "cls", [STA, ASMC, ISMC, with_observer(SMC)], ids=lambda c: c.name
)
def test_each_law_converges_on_each_arm(robot, cls):
    scenario = dataclasses.replace(robot_scenario(robot), timing=Timing(1.0))
    ex = prepare(scenario)
    res = simulate(PinocchioPlant(ex.model), cls(ex.model), ex.reference, ex.q0, ex.v0)
    assert not res.diverged
    err = np.abs(res.q - res.q_d).max(axis=1)
    assert err[-100:].max() < 0.1 * max(err[0], 1e-2)


def test_a_users_loop_with_advance_equals_simulate(experiment):
    """docs/own_loop.md's stateful loop: compute, advance, step = simulate."""
    ex = experiment
    controller = STA(ex.model)
    expected = run(ex, controller)
    plant = PinocchioPlant(ex.model)
    ref, dt = ex.reference, expected.dt
    q, v = ex.q0, np.zeros(ex.model.nv)
    plant.reset(q, v)
    controller.start(0.0)
    taus, ws = [], []
    for k in range(len(ref.t)):
        t = ref.t[k]
        tau, _, _ = controller.compute(t, q, v, ref.q[k], ref.v[k], ref.a[k])
        taus.append(tau)
        ws.append(controller.state.w)
        controller.advance(dt)
        q, v = plant.step(t, tau, dt)
    np.testing.assert_array_equal(np.array(taus), expected.tau)
    np.testing.assert_array_equal(np.array(ws), expected.state["w"])


def test_state_in_json_and_figure(tmp_path):
    """A stateful law's run gets a JSON state summary and law_state.png."""
    from toolkit.cli.parsing import format_disturbance
    from toolkit.figures.tracking import save_figures
    from toolkit.study.engine import Trial, run_trials
    from toolkit.study.report import study_document

    scenario = dataclasses.replace(paper_scenario(), timing=Timing(0.3))
    names = ("smc", "sta", "ismc+dob")
    runs = {
        n: o.run for n, o in zip(names, run_trials([Trial(scenario, n) for n in names]))
    }
    doc = study_document(scenario, runs, disturbance_text=format_disturbance)
    assert "state" not in doc["results"]["smc"]
    w = doc["results"]["sta"]["state"]["w"]
    assert set(w) == {"initial", "final", "min", "max"} and w["initial"]["q1"] == 0.0
    assert set(doc["results"]["ismc+dob"]["state"]) == {"z", "dob_z"}
    assert doc["gains"]["ismc+dob"]["observer_gain"] == [20.0]
    paths = save_figures(runs, scenario, tmp_path)
    assert "law_state.png" in {p.name for p in paths}


def test_cli_observer_option(tmp_path, capsys):
    """--observer dob runs <law>+dob; a too-high observer.gain exits 2 first."""
    import json

    from toolkit.cli.circle_tracking import main

    out = tmp_path / "r.json"
    args = ["--ctrl", "sta", "--no-viewer", "--duration", "0.2", "--json", str(out)]
    assert main([*args, "--observer", "dob", "--set", "observer.gain=30"]) == 0
    doc = json.loads(out.read_text())
    assert list(doc["results"]) == ["sta+dob"]
    assert doc["gains"]["sta+dob"]["observer_gain"] == [30.0]
    assert set(doc["results"]["sta+dob"]["state"]) == {"w", "dob_z"}
    assert main([*args, "--observer", "dob", "--set", "observer.gain=2000"]) == 2
    assert "use observer.gain < 1000" in capsys.readouterr().err


def test_set_state_takes_the_state_and_drops_the_held_inputs(experiment):
    """set_state: the law has that state; an advance without a new compute
    leaves it as it was (the held inputs belonged to the old state)."""
    ex = experiment
    law = ISMC(ex.model)
    q, v = ex.reference.q[0] + 0.01, ex.reference.v[0]
    law.compute(0.0, q, v, ex.reference.q[0], ex.reference.v[0], ex.reference.a[0])
    given = law.state._replace(z=np.full(ex.model.nv, 0.25))
    law.set_state(given)
    law.advance(1e-3)
    np.testing.assert_array_equal(law.state.z, given.z)
    law.compute(1e-3, q, v, ex.reference.q[1], ex.reference.v[1], ex.reference.a[1])
    law.advance(1e-3)
    assert not np.array_equal(law.state.z, given.z)  # a compute, then it moves
