"""The numbers of docs/robustness.md and docs/theory.md that the code can
produce: PPSMC's disturbance margin, RobustPPSMC's sampled boundary layer,
the paths of sensor noise, the model error under mismatch, the FTSMC guard
and the comparisons of the robustness study (on 3 s runs; the 10 s figures
come from ``python examples/robustness_study.py``)."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import quad

from tests.support.doubles import hold
from tests.support.scopes import per_module
from toolkit import (
    FTSMC,
    PPSMC,
    SMC,
    FTSMCGains,
    PPSMCGains,
    SMCGains,
    simulate,
)
from toolkit.control import NTSMC, NTSMCGains, RobustPPSMC, RobustPPSMCGains
from toolkit.control.robust_ppsmc import layer_loop_gain
from toolkit.sim.conditions import Conditions, loop_conditions, plant_conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.sim.plants import PinocchioPlant
from toolkit.study.experiment import Experiment, initial_state, run

TS = 1e-3  # the paper's control period [s]
NOISE_Q, NOISE_V = 1e-4, 1e-3  # the study's noise levels [rad], [rad/s]


def threshold_per_psi(g: PPSMCGains) -> tuple[float, float]:
    """max_z (k5 c z + k6) δ / cosh² z and its argmax: the largest |M⁻¹d|
    [rad/s²] a quasi-static balance can absorb, divided by ψ."""
    z = np.linspace(0.0, 3.0, 300001)
    f = (g.k5[0] * g.c[0] * z + g.k6[0]) * g.delta[0] / np.cosh(z) ** 2
    return float(f.max()), float(z[f.argmax()])


def envelope(g: PPSMCGains, t: float) -> float:
    """ψ(t) = (ψ0 − ψ∞) e^(−μt) + ψ∞ [rad]."""
    return float((g.psi0[0] - g.psi_inf[0]) * np.exp(-g.mu[0] * t) + g.psi_inf[0])


@pytest.fixture(scope=per_module)
def short(scenario):
    """The paper scenario cut to 3 s."""
    return dataclasses.replace(
        scenario, timing=dataclasses.replace(scenario.timing, duration=3.0)
    )


@pytest.fixture(scope=per_module)
def start(model, scenario, reference):
    return initial_state(model, scenario, reference)


def plant_under(model, scenario, **conditions):
    """plant_conditions() of the paper arm with the given conditions."""
    return plant_conditions(model, Conditions(**conditions), scenario.robot.frame)


def go(model, controller, scenario, reference, start, duration=None, **conditions):
    """run() of one controller on ``scenario`` (cut to ``duration``) with the
    given conditions."""
    if duration is not None:
        timing = dataclasses.replace(scenario.timing, duration=duration)
        scenario = dataclasses.replace(scenario, timing=timing)
    scenario = dataclasses.replace(scenario, conditions=Conditions(**conditions))
    q0, v0 = start
    experiment = Experiment(
        scenario,
        model,
        reference.head(scenario.timing.steps + 1),
        q0,
        v0,
        plant_conditions(model, scenario.conditions, scenario.robot.frame),
        loop_conditions(model, scenario.conditions),
    )
    return run(experiment, controller)


def late_error(result) -> np.ndarray:
    """Largest |Cartesian error| (X, Y) after 2 s [m]."""
    err = (result.ee_position - result.ee_desired)[:, [0, 2]]
    return np.abs(err[result.t >= 2.0]).max(axis=0)


def late_variation(result) -> np.ndarray:
    """Total variation of τ over t ≥ 2 s per joint [N m]."""
    return np.abs(np.diff(result.tau[result.t >= 2.0], axis=0)).sum(axis=0)


# Item 6: PPSMC's quasi-static disturbance margin.


def test_quasi_static_threshold():
    """At ψ∞ a balance needs |M⁻¹d| < 0.735 rad/s² (maximum at z ≈ 0.76), and
    k6 is worth k6/r ≤ k6 δ ψ∞ = 0.032 rad/s² with r ≥ 1/(δψ∞) = 625 1/rad."""
    g = PPSMCGains()
    per_psi, z_star = threshold_per_psi(g)
    assert per_psi * g.psi_inf[0] == pytest.approx(0.735, abs=5e-4)
    assert z_star == pytest.approx(0.76, abs=5e-3)
    assert g.k6[0] * g.delta[0] * g.psi_inf[0] == pytest.approx(0.032)
    assert 1.0 / (g.delta[0] * g.psi_inf[0]) == pytest.approx(625.0)


@pytest.mark.parametrize("joint", [0, 1])
def test_constant_disturbance_threshold(model, scenario, joint):
    """Holding q(0) under a constant d = M(q) a on one joint, the paper's PPSMC
    stays in its bound over 3 s for a = 0.72 rad/s² and leaves it for 0.76."""
    q = np.array(scenario.start.q0)
    outcome = {}
    for a in (0.72, 0.76):
        d = model.mass_matrix(q) @ np.where(np.arange(2) == joint, a, 0.0)
        res = simulate(
            PinocchioPlant(model, disturbance=lambda t, d=d: d),
            PPSMC(model, PPSMCGains()),
            hold(q, 3.0),
            q,
            np.zeros(2),
        )
        outcome[a] = res.diverged
    assert outcome == {0.72: False, 0.76: True}


def test_disturbance_five_to_seven_times_the_threshold(model, reference, scenario):
    """Along the reference the paper disturbance reaches sup|M⁻¹d| = 3.57 and
    4.93 rad/s², 4.9 and 6.7 times the threshold at ψ∞."""
    d = plant_under(model, scenario, disturbance=PaperDisturbance()).disturbance
    acc = np.array(
        [
            np.linalg.solve(model.mass_matrix(q), d(t))
            for t, q in zip(reference.t, reference.q)
        ]
    )
    sup = np.abs(acc).max(axis=0)
    np.testing.assert_allclose(sup, [3.57, 4.93], atol=0.01)
    g = PPSMCGains()
    ratio = sup / (threshold_per_psi(g)[0] * g.psi_inf[0])
    np.testing.assert_allclose(ratio, [4.9, 6.7], atol=0.05)


def test_exit_margin(model, reference, scenario, start):
    """The paper's PPSMC leaves its bound at 0.652 s, where ψ = 2.44e-3 rad, the
    threshold is 0.90 rad/s² and |M⁻¹d|₁ = 2.22 rad/s²: a factor of 2.5."""
    g = PPSMCGains()
    res = go(
        model,
        PPSMC(model, g),
        scenario,
        reference,
        start,
        duration=1.0,
        disturbance=PaperDisturbance(),
    ).result
    assert res.diverged and res.divergence.joint == 0
    t_exit = res.divergence.time
    assert t_exit == pytest.approx(0.652, abs=1e-9)
    psi = envelope(g, t_exit)
    assert psi == pytest.approx(2.44e-3, abs=5e-6)
    threshold = threshold_per_psi(g)[0] * psi
    assert threshold == pytest.approx(0.90, abs=5e-3)
    d = plant_under(model, scenario, disturbance=PaperDisturbance()).disturbance
    acc = np.linalg.solve(model.mass_matrix(res.q[-1]), d(t_exit))
    assert abs(acc[0]) == pytest.approx(2.22, abs=0.01)
    assert abs(acc[0]) / threshold == pytest.approx(2.5, abs=0.05)


# Item 3: RobustPPSMC's boundary layer in discrete time.


def layer_gains(phi: float, g: RobustPPSMCGains) -> tuple[float, float]:
    """(Ts η r∞/φ, Ts (c + k5 + (k6 + η r∞)/φ)) with r∞ = 1/(δψ∞): the
    first-order and the exact sampled (zero-order hold, Jury) loop gain
    inside |s| ≤ φ (tests/control/test_sampled_layer.py derives the second)."""
    r_inf = 1.0 / (g.delta[0] * g.psi_inf[0])
    first = TS * g.eta[0] * r_inf / phi
    sampled = TS * (g.c[0] + g.k5[0] + (g.k6[0] + g.eta[0] * r_inf) / phi)
    return first, sampled


def test_layer_loop_gain():
    """layer_loop_gain is the sampled loop gain of the worst joint: 1.362 for
    the defaults at Ts = 1 ms, 2 at φ = 6.624, infinite without a layer."""
    g = RobustPPSMCGains()
    assert layer_loop_gain(g, TS) == pytest.approx(1.362, rel=1e-12)
    assert layer_loop_gain(g, TS) == pytest.approx(layer_gains(10.0, g)[1])
    assert layer_loop_gain(dataclasses.replace(g, phi=6.624), TS) == pytest.approx(
        2.0, abs=2e-4
    )
    assert layer_loop_gain(dataclasses.replace(g, switching="sign"), TS) == np.inf
    # per joint: the larger of the two joints' gains, at another period
    mixed = dataclasses.replace(g, eta=[20.0, 30.0], phi=[10.0, 8.0], k5=[10.0, 5.0])
    dt, r_inf = 2e-3, 1 / (0.8 * 0.002)
    joint2 = dt * (100 + 5.0 + (20.0 + 30.0 * r_inf) / 8.0)
    assert layer_loop_gain(mixed, dt) == pytest.approx(joint2, rel=1e-12)


def test_layer_gain_bound(model, reference, short, start):
    """Inside the layer the loop gain is about r η/φ: Ts r η/φ = 2 at φ = 6.25,
    the sampled loop gain reaches 2 at φ = 6.624, and a 3 s run chatters at
    φ = 6 and 6.5 but not at 7 (nor at the default 10)."""
    g = RobustPPSMCGains()
    assert layer_gains(6.25, g)[0] == pytest.approx(2.0)
    assert layer_gains(6.624, g)[1] == pytest.approx(2.0, abs=2e-4)
    assert layer_gains(6.5, g)[0] < 2.0 < layer_gains(6.5, g)[1]
    variation = {
        phi: late_variation(
            go(
                model,
                RobustPPSMC(model, RobustPPSMCGains(phi=phi)),
                short,
                reference,
                start,
            ).result
        )
        for phi in (6.0, 6.5, 7.0, 10.0)
    }
    for phi in (6.0, 6.5):
        assert variation[phi][0] > 1e4  # N m over the last second: sign-like
    for phi in (7.0, 10.0):
        assert variation[phi][0] < 10.0


def test_robust_ppsmc_settles_in_layer(model, reference, short, start):
    """Under the paper disturbance RobustPPSMC holds the layer, not s = 0:
    after 2 s s follows φ M⁻¹d/η (up to 1.18) within 0.01."""
    g = RobustPPSMCGains()
    d = plant_under(model, short, disturbance=PaperDisturbance()).disturbance
    res = go(
        model,
        RobustPPSMC(model, g),
        short,
        reference,
        start,
        disturbance=PaperDisturbance(),
    ).result
    late = res.t >= 2.0
    predicted = np.array(
        [
            g.phi[0] / g.eta[0] * np.linalg.solve(model.mass_matrix(q), d(t))
            for t, q in zip(res.t[late], res.q[late])
        ]
    )
    assert np.abs(res.s[late]).max() == pytest.approx(1.18, abs=0.01)
    assert np.abs(res.s[late] - predicted).max() < 0.01
    assert np.abs(res.s[late]).max() < g.phi[0]


# Item 5: how measurement noise reaches s and the robust PPSMC acceleration.


def test_noise_paths(model, reference, short, start):
    """Along a settled RobustPPSMC run, position noise (1e-4 rad) moves s by
    ≈ c r σ_q = 6.25 and the commanded acceleration by ≈ 11.4 rad/s² (std),
    velocity noise (1e-3 rad/s) by ≈ r σ_v = 0.62 and ≈ 1.4 rad/s²; the paper's
    PPSMC, dividing by r, moves its acceleration by under 0.2 rad/s² either way."""
    ctrl = RobustPPSMC(model, RobustPPSMCGains())
    res = go(model, ctrl, short, reference, start).result
    rows = np.flatnonzero(res.t >= 2.0)
    rng = np.random.default_rng(0)
    noise_q = rng.normal(0.0, NOISE_Q, (len(rows), 2))
    noise_v = rng.normal(0.0, NOISE_V, (len(rows), 2))

    def spread(dq, dv):
        da, ds = [], []
        for j, k in enumerate(rows):
            e, de = res.q[k] - res.q_d[k], res.v[k] - res.v_d[k]
            a0, s0, _ = ctrl.acceleration(res.t[k], e, de, np.zeros(2))
            a1, s1, _ = ctrl.acceleration(res.t[k], e + dq[j], de + dv[j], np.zeros(2))
            da.append(a1 - a0)
            ds.append(s1 - s0)
        return np.std(da, axis=0), np.std(ds, axis=0)

    acc_q, s_q = spread(noise_q, 0 * noise_v)
    acc_v, s_v = spread(0 * noise_q, noise_v)
    np.testing.assert_allclose(s_q, 100 * 625 * NOISE_Q, rtol=0.05)
    np.testing.assert_allclose(s_v, 625 * NOISE_V, rtol=0.05)
    np.testing.assert_allclose(acc_q, 11.4, rtol=0.05)
    np.testing.assert_allclose(acc_v, 1.4, rtol=0.1)
    # The paper's PPSMC divides its switching terms by r: both paths are small.
    ctrl = PPSMC(model, PPSMCGains())
    for dq, dv in ((noise_q, 0 * noise_v), (0 * noise_q, noise_v)):
        acc, _ = spread(dq, dv)
        assert np.all(acc < 0.2)


# Item 8: the comparisons of the study, on 3 s runs.


def test_boundary_layer_smc_against_ppsmc(model, reference, short, start):
    """SMC with sat(s/0.05) chatters over ten times less than PPSMC; its error
    after 2 s is below SMC with sign and above PPSMC's."""
    sat = go(
        model, SMC(model, SMCGains(switching="sat", phi=0.05)), short, reference, start
    )
    sign = go(model, SMC(model, SMCGains()), short, reference, start)
    ppsmc = go(model, PPSMC(model, PPSMCGains()), short, reference, start)
    chat = {
        k: r.metrics.chattering_index["q1"]
        for k, r in (("sat", sat), ("sign", sign), ("ppsmc", ppsmc))
    }
    assert chat["sat"] < chat["ppsmc"] / 10 < chat["sign"]
    err = {
        k: late_error(r.result)
        for k, r in (("sat", sat), ("sign", sign), ("ppsmc", ppsmc))
    }
    assert np.all(err["ppsmc"] < err["sat"]) and np.all(err["sat"] < err["sign"])


def test_robust_ppsmc_peak_torque(model, reference, scenario, start):
    """RobustPPSMC's peak torque is 406.5 N m against PPSMC's 389.4 (+4.4 %),
    both at t = 0."""
    peaks = []
    for ctrl in (PPSMC(model, PPSMCGains()), RobustPPSMC(model, RobustPPSMCGains())):
        res = go(model, ctrl, scenario, reference, start, duration=0.1).result
        assert np.argmax(np.abs(res.tau[:, 0])) == 0
        peaks.append(np.abs(res.tau[:, 0]).max())
    np.testing.assert_allclose(peaks, [389.4, 406.5], atol=0.05)
    assert peaks[1] / peaks[0] - 1 == pytest.approx(0.044, abs=5e-4)


def test_model_error_against_k2(model, reference, scenario):
    """Under the study's mismatch the model's feed-forward misses by up to 5.3
    and 3.2 N m, i.e. 1.6 and 10.1 rad/s² of plant acceleration along the
    reference: k2 = k4 = 5 rad/s² is below the second, not the first."""
    plant = plant_under(model, scenario, mass_scale=1.2, payload=0.5).model
    torque, accel = [], []
    for q, v, a in zip(reference.q, reference.v, reference.a):
        tau = model.inverse_dynamics(q, v, a)
        torque.append(plant.inverse_dynamics(q, v, a) - tau)
        accel.append(plant.forward_dynamics(q, v, tau) - a)
    np.testing.assert_allclose(np.abs(torque).max(axis=0), [5.32, 3.24], atol=0.01)
    np.testing.assert_allclose(np.abs(accel).max(axis=0), [1.63, 10.12], atol=0.01)
    assert SMCGains().k2[0] == FTSMCGains().k4[0] == 5.0


def test_ftsmc_against_ntsmc_under_disturbance(model, reference, short, start):
    """Under the paper disturbance FTSMC has the lower RMSE and the nonsingular
    terminal SMC the lower error after 2 s."""
    ft = go(
        model,
        FTSMC(model, FTSMCGains()),
        short,
        reference,
        start,
        disturbance=PaperDisturbance(),
    )
    nt = go(
        model,
        NTSMC(model, NTSMCGains()),
        short,
        reference,
        start,
        disturbance=PaperDisturbance(),
    )
    for axis in ("x", "y"):
        assert ft.metrics.rmse[axis] < nt.metrics.rmse[axis]
    assert np.all(late_error(nt.result) < late_error(ft.result))


# Item 10: the FTSMC guard.


def test_guard_jump_per_crossing(model):
    """Across one zero crossing of e the guard ε = 1e-6 leaves
    2β(1 − a/b)ε^(a/b) = 8.9e-5 of s outside the reaching law, under 2 % of
    the sign band k4 Ts = 5e-3; it would reach the band at ε = 2.8e-4 rad."""
    g = FTSMCGains()
    guarded = FTSMC(model, g)
    exact = FTSMC(model, dataclasses.replace(g, guard=1e-300))
    de = np.ones(2)

    def missing(e):  # ṡ - (reaching law) per unit ė, as a function of e
        x = np.full(2, e)
        a_g = guarded.acceleration(0.0, x, de, np.zeros(2))[0][0]
        a_x = exact.acceleration(0.0, x, de, np.zeros(2))[0][0]
        return a_g - a_x

    eps = g.guard
    jump = quad(missing, -eps, eps, points=[0.0], limit=200)[0]
    p = g.exponent
    assert jump == pytest.approx(2 * g.beta[0] * (1 - p) * eps**p, rel=1e-3)
    assert jump == pytest.approx(8.9e-5, abs=1e-6)
    assert jump < 0.02 * g.k4[0] * TS
    # The defect reaches k4 Ts at ε = (k4 Ts / (2β(1 − a/b)))^(b/a) = 2.8e-4 rad.
    limit = (g.k4[0] * TS / (2 * g.beta[0] * (1 - p))) ** (1 / p)
    assert limit == pytest.approx(2.8e-4, abs=5e-6)


def test_guard_choice(model, reference, short, start):
    """ε = 1e-6 caps the slope at 111 1/s (Ts times it 0.11); ε = 1e-12 gives
    Ts times 5.7, while ε = 1e-4 and 1e-3 leave the error after 2 s within
    3 % of ε = 1e-6's; with 1e-6 |s| stays inside k4 Ts after 2 s."""
    g = FTSMCGains()
    p = g.exponent

    def cap(eps):
        return g.beta[0] * p * eps ** (p - 1)

    assert cap(1e-6) == pytest.approx(111.0, abs=0.5)
    assert TS * cap(1e-12) == pytest.approx(5.7, abs=0.05)
    runs = {
        eps: go(
            model,
            FTSMC(model, dataclasses.replace(g, guard=eps)),
            short,
            reference,
            start,
        ).result
        for eps in (1e-12, 1e-6, 1e-4, 1e-3)
    }
    band = {eps: np.abs(r.s[r.t >= 2.0]).max(axis=0) for eps, r in runs.items()}
    assert np.all(band[1e-6] < g.k4[0] * TS)
    for eps in (1e-4, 1e-3):
        np.testing.assert_allclose(
            late_error(runs[eps]), late_error(runs[1e-6]), rtol=0.03
        )


def test_layer_loop_gain_warns():
    """RobustPPSMC's sampled loop gain Ts (c + k5 + (k6 + η r∞)/φ) is 1.362
    at the default φ = 10 and crosses 2 at φ = 6.624: a thinner layer warns
    (DiscreteTimeWarning, naming phi > 6.63) when the controller is made, a
    thicker one does not."""
    import warnings

    from toolkit.control.robust_ppsmc import DiscreteTimeWarning, layer_loop_gain
    from toolkit.study import make_controller, paper_scenario, prepare
    from toolkit.task import Timing

    assert layer_loop_gain(RobustPPSMCGains(), 1e-3) == pytest.approx(1.362)
    assert layer_loop_gain(RobustPPSMCGains(phi=6.625), 1e-3) < 2.0
    assert layer_loop_gain(RobustPPSMCGains(phi=6.62), 1e-3) > 2.0
    assert layer_loop_gain(RobustPPSMCGains(switching="sign"), 1e-3) == np.inf
    for phi, warns in ((6.0, True), (10.0, False)):
        scenario = dataclasses.replace(
            paper_scenario(), gains={"rppsmc": RobustPPSMCGains(phi=phi)}
        )
        experiment = prepare(dataclasses.replace(scenario, timing=Timing(0.1)))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            make_controller(experiment, "rppsmc")
        found = [w for w in caught if issubclass(w.category, DiscreteTimeWarning)]
        assert bool(found) == warns, phi
        if warns:
            assert "use phi > 6.63 " in str(found[0].message)
