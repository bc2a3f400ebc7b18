"""The sampled boundary layer (issue #19 item 5): the zero-order-hold loop
inside |s| < φ is stable iff Ts (λ + k + g/φ) < 2, checked against the loop
matrix's poles, a sampled one-joint loop through the real control law at
φ* ± 0.002, and the experiment's warning."""

import dataclasses
import warnings

import numpy as np
import pytest

from tests.support.pendulum import Pendulum
from toolkit.control import (
    ASMC,
    CONTROLLERS,
    FTSMC,
    ISMC,
    NTSMC,
    PPSMC,
    SMC,
    ASMCGains,
    ComputedTorque,
    DiscreteTimeWarning,
    FTSMCGains,
    ISMCGains,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from toolkit.control.robust_ppsmc import layer_loop_gain
from toolkit.control.sampled_layer import LayerCondition, layer_matrix, round_up

TS = 1e-3  # the paper's control period [s]
#: φ* of RobustPPSMC's defaults: (k6 + η/(δψ∞)) / (2/Ts - c - k5).
PHI_STAR = (20.0 + 20.0 / (0.8 * 0.002)) / (2.0 / TS - 100.0 - 10.0)


def spectral_radius(dt, slope, gain):
    return float(np.abs(np.linalg.eigvals(layer_matrix(dt, slope, gain))).max())


def test_matrix_is_the_exact_zero_order_hold():
    """layer_matrix is expm of the double integrator with ë held at
    -Kλe - (λ + K)ė over one period (its exact discretisation)."""
    from scipy.linalg import expm

    dt, lam, k = 2e-3, 30.0, 400.0
    block = np.zeros((3, 3))
    block[0, 1] = 1.0
    block[1, 2] = 1.0
    phi = expm(block * dt)
    a, b = phi[:2, :2], phi[:2, 2]
    feedback = np.array([[-k * lam, -(lam + k)]])
    np.testing.assert_allclose(
        layer_matrix(dt, lam, k), a + b[:, None] @ feedback, rtol=1e-12
    )


@pytest.mark.parametrize("lam", [10.0, 100.0, 121.0, 500.0])
def test_jury_boundary(lam):
    """The poles reach the unit circle exactly where Ts (λ + K) = 2, at -1."""
    k_star = 2.0 / TS - lam
    assert spectral_radius(TS, lam, k_star * 0.999) < 1.0
    assert spectral_radius(TS, lam, k_star * 1.001) > 1.0
    poles = np.linalg.eigvals(layer_matrix(TS, lam, k_star))
    assert np.min(np.abs(poles + 1.0)) < 1e-9


def test_default_widths():
    """φ* for the defaults at 1 ms: SMC 0.00252, FTSMC 0.00267 (capped
    slope 121 1/s), PPSMC 0.010694 (at t₀), RobustPPSMC 6.624 (not the first-order
    6.608); none derived for NTSMC and computed torque."""
    need = {
        name: cls.layer_condition(cls.gains_type()) for name, cls in CONTROLLERS.items()
    }
    assert need["ntsmc"] is None and need["ct"] is None
    widths = {n: float(np.max(c.min_width(TS))) for n, c in need.items() if c}
    assert widths["smc"] == pytest.approx(5.0 / 1985.0, rel=1e-12)
    slope = 10.0 + 3.0 * (5 / 7) * 1e-6 ** (5 / 7 - 1)
    assert need["ftsmc"].slope == pytest.approx(slope) and slope == pytest.approx(
        121.0, abs=0.05
    )
    assert widths["ftsmc"] == pytest.approx(5.0 / (2000.0 - slope - 5.0))
    # PPSMC's worst instant is t0: reach k5 + 2μ(1 - ψ∞/ψ0) = 10 + 19.87.
    assert widths["ppsmc"] == pytest.approx(
        20.0 / (1890.0 - 20.0 * (1 - 0.002 / 0.3)), rel=1e-12
    )
    assert widths["ppsmc"] == pytest.approx(0.010694, abs=5e-7)
    assert widths["rppsmc"] == pytest.approx(PHI_STAR, rel=1e-12)
    assert PHI_STAR == pytest.approx(6.6243, abs=1e-4)
    first_order = 12520.0 / (2.0 / (TS * (1 + 100 * TS / 2)) - 10.0)
    assert first_order == pytest.approx(6.6077, abs=1e-4)
    assert round_up(PHI_STAR) == 6.63


def test_layer_loop_gain_values():
    """Ts (c + k5 + (k6 + η r∞)/φ): 1.362 at φ = 10, 2 at φ*, inf for sign."""
    g = RobustPPSMCGains()
    assert layer_loop_gain(g, TS) == pytest.approx(1.362, rel=1e-12)
    assert layer_loop_gain(dataclasses.replace(g, phi=PHI_STAR), TS) == pytest.approx(
        2.0, rel=1e-12
    )
    assert layer_loop_gain(dataclasses.replace(g, switching="sign"), TS) == np.inf


def one_joint_loop(cls, gains, phi, seconds, e0=1e-7, t=100.0):
    """|s| per sample of one joint under ``cls``'s own law, ë = a* held over
    each period (the plant a double integrator, i.e. an exact unit-inertia
    model), PPSMC's envelope frozen at its value at ``t`` (default late
    enough that it has closed, ψ = ψ∞; t = 0: its worst instant, t₀)."""
    gains = dataclasses.replace(gains, switching="sat", phi=phi)
    controller = cls(Pendulum(), gains)
    e, de, zero = np.array([e0]), np.zeros(1), np.zeros(1)
    terms = controller.envelope(t) if isinstance(controller, PPSMC) else None
    s = np.empty(round(seconds / TS))
    for k in range(len(s)):
        a, s_k, _ = controller.acceleration(t, e, de, zero, terms)
        e, de = e + TS * de + TS * TS / 2 * a, de + TS * a
        s[k] = abs(s_k[0])
    return s


@pytest.mark.parametrize(
    ("cls", "gains", "e0", "t"),
    [
        (RobustPPSMC, RobustPPSMCGains(), 1e-7, 100.0),
        (PPSMC, PPSMCGains(), 1e-8, 0.0),  # s(0) = c e0/(δψ0) ≈ 3e-4 φ*
        (SMC, SMCGains(), 1e-7, 100.0),
        (FTSMC, FTSMCGains(), 1e-8, 100.0),  # inside the guard |e| < ε = 1e-6
    ],
)
def test_sampled_loop_at_the_threshold(cls, gains, e0, t):
    """Over 20 s, 0.03 % below φ* (φ* - 0.002 for RobustPPSMC) the sampled
    loop through the real law grows from |s| ≈ 1e-3 φ* until |s| sits at the
    layer's edge (sign-like chattering); 0.03 % above, it decays (FTSMC: to
    a residual band under 5 % of φ from the terminal term inside the guard,
    which the frozen-slope condition leaves out; below, that term makes it
    reach the edge within the first second). PPSMC at its worst instant t₀
    (envelope frozen there), where φ* is 0.010694."""
    phi_star = float(np.max(cls.layer_condition(gains).min_width(TS)))
    margin = 0.002 if cls is RobustPPSMC else 0.002 * phi_star / PHI_STAR
    below = one_joint_loop(cls, gains, phi_star - margin, 20.0, e0, t)
    above = one_joint_loop(cls, gains, phi_star + margin, 20.0, e0, t)
    first, last = slice(0, 1000), slice(-1000, None)
    assert below[last].max() > 0.99 * (phi_star - margin)
    assert above[last].max() < 0.05 * phi_star
    if cls is not FTSMC:  # linear in the layer: slow growth, slow decay
        assert below[first].max() < 0.02 * phi_star
        assert above[last].max() < 0.1 * above[first].max()


@pytest.mark.parametrize(
    ("cls", "gains", "need"),
    [
        (RobustPPSMC, RobustPPSMCGains(), "6.63"),
        (SMC, SMCGains(switching="sat"), "0.00252"),
        (PPSMC, PPSMCGains(switching="tanh"), "0.0107"),
        (FTSMC, FTSMCGains(switching="sat"), "0.00267"),
    ],
)
def test_warning_each_side(cls, gains, need):
    """sampled_layer_warning fires just below φ* naming the φ needed (rounded
    up) and is silent just above it and for sign."""
    phi_star = float(np.max(cls.layer_condition(gains).min_width(TS)))
    thin = cls.sampled_layer_warning(
        dataclasses.replace(gains, phi=phi_star * 0.999), TS
    )
    assert thin is not None and f"use phi > {need} " in thin
    assert float(need) > phi_star
    thick = dataclasses.replace(gains, phi=phi_star * 1.001)
    assert cls.sampled_layer_warning(thick, TS) is None
    sign = dataclasses.replace(gains, switching="sign")
    assert cls.sampled_layer_warning(sign, TS) is None


def test_no_condition_no_warning():
    """NTSMC and computed torque derive no condition: never warned."""
    from toolkit.control import ComputedTorqueGains, NTSMCGains

    assert (
        NTSMC.sampled_layer_warning(NTSMCGains(switching="sat", phi=1e-9), TS) is None
    )
    assert ComputedTorque.sampled_layer_warning(ComputedTorqueGains(), TS) is None


def test_per_joint_condition():
    """Per-joint gains: the worst joint decides, and φ per joint is compared
    joint by joint."""
    g = RobustPPSMCGains(eta=[20.0, 30.0], phi=[10.0, 8.0], k5=[10.0, 5.0])
    dt, r_inf = 2e-3, 1 / (0.8 * 0.002)
    joint2 = dt * (100 + 5.0 + (20.0 + 30.0 * r_inf) / 8.0)
    assert layer_loop_gain(g, dt) == pytest.approx(joint2, rel=1e-12)
    need = RobustPPSMC.layer_condition(g).min_width(dt)
    np.testing.assert_allclose(
        need, [(20 + 20 * r_inf) / (1000 - 110), (20 + 30 * r_inf) / (1000 - 105)]
    )
    assert "use phi > 21.0 " in RobustPPSMC.sampled_layer_warning(g, dt)


def test_no_phi_is_enough():
    """A period so long that Ts (λ + k) >= 2 needs a shorter Ts, not a φ."""
    condition = LayerCondition(slope=1000.0, reach=1500.0, switch=1.0)
    assert condition.min_width(1e-3) == np.inf
    text = SMC.sampled_layer_warning(SMCGains(lam=1000, k1=1500, switching="sat"), 1e-3)
    assert text is not None and "shorten Ts" in text


def test_experiment_warns(scenario):
    """make_controller warns (DiscreteTimeWarning, naming 'use phi > 6.63')
    for φ = 6.62 and not for 6.63."""
    from toolkit.study import make_controller, prepare
    from toolkit.task import Timing

    for phi, warns in ((6.62, True), (6.63, False)):
        experiment = prepare(
            dataclasses.replace(
                scenario,
                gains={"rppsmc": RobustPPSMCGains(phi=phi)},
                timing=Timing(0.1),
            )
        )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            make_controller(experiment, "rppsmc")
        chatter = [w for w in caught if issubclass(w.category, DiscreteTimeWarning)]
        assert bool(chatter) is warns
        if warns:
            assert "rppsmc: " in str(chatter[0].message)
            assert "use phi > 6.63" in str(chatter[0].message)


def test_paper_arm_at_the_threshold(model, scenario):
    """On the paper arm over 10 s, RobustPPSMC at φ = 6.615 (below φ* = 6.624)
    is smooth at 2-4 s but chatters by 8-10 s (τ1 varies by > 1e4 N m, |s|
    at the layer's edge), which a 3 s run misses; at 6.635 it stays smooth."""
    from toolkit.study import prepare, run

    experiment = prepare(scenario)

    def variation(result, start, stop):
        window = (result.t >= start) & (result.t < stop)
        return np.abs(np.diff(result.tau[window, 0])).sum()

    thin = run(experiment, RobustPPSMC(model, RobustPPSMCGains(phi=6.615))).result
    thick = run(experiment, RobustPPSMC(model, RobustPPSMCGains(phi=6.635))).result
    assert variation(thin, 2.0, 4.0) < 20.0 < 1e4 < variation(thin, 8.0, 10.0)
    assert np.abs(thin.s[thin.t >= 9.0]).max() > 6.6
    assert variation(thick, 8.0, 10.0) < 20.0


def flip_pole(controller, t, e, de=None):
    """Most negative eigenvalue of the sampled one-joint map (e, ė) ->
    (e + Ts ė + Ts² a/2, ė + Ts a) through the real law, frozen at ``t``,
    linearised (central differences) at (e, ė); ė: on s = 0 unless given."""
    terms = controller.envelope(t)

    def law(x):
        out = controller.acceleration(t, x[:1], x[1:], np.zeros(1), terms)
        return out.a[0], out.s[0]

    if de is None:  # the ė on s = 0 at this e (s grows with ė)
        lo, hi = -10.0, 10.0
        for _ in range(200):
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if law(np.array([e, mid]))[1] > 0 else (mid, hi)
        de = (lo + hi) / 2
    x = np.array([e, de])

    def step(y):
        a = law(y)[0]
        return np.array([y[0] + TS * y[1] + TS * TS / 2 * a, y[1] + TS * a])

    h = np.array([1e-9, 1e-7]) * max(1.0, abs(e) / 1e-4)
    jac = np.column_stack(
        [
            (step(x + h[i] * d) - step(x - h[i] * d)) / (2 * h[i])
            for i, d in enumerate(np.eye(2))
        ]
    )
    return float(np.min(np.linalg.eigvals(jac).real))


def test_ppsmc_worst_instant_is_t0():
    """The flip pole of PPSMC's real sampled law, envelope frozen at t₀,
    crosses -1 at φ* = 0.010694 (± 1e-6 relative), not at the 0.010582 of
    the closed envelope; at ψ∞ φ = 0.0106 is stable, at t₀ it is not and
    it is warned about (main: silent, it checked ψ∞ only)."""
    gains = PPSMCGains(switching="sat")
    phi_star = float(PPSMC.layer_condition(gains).min_width(TS)[0])
    assert phi_star == pytest.approx(0.010694, abs=5e-7)

    def pole(phi, t):
        return flip_pole(PPSMC(Pendulum(), dataclasses.replace(gains, phi=phi)), t, 0.0)

    assert pole(phi_star * (1 - 1e-6), 0.0) < -1.0 < pole(phi_star * (1 + 1e-6), 0.0)
    assert pole(0.0106, 100.0) > -1.0 > pole(0.0106, 0.0)
    thin = PPSMC.sampled_layer_warning(dataclasses.replace(gains, phi=0.0106), TS)
    assert thin is not None and "use phi > 0.0107 " in thin
    assert (
        PPSMC.sampled_layer_warning(dataclasses.replace(gains, phi=0.0107), TS) is None
    )


def test_rppsmc_r_inf_is_the_largest_only_at_e_zero():
    """RobustPPSMC, default φ = 10, envelope closed: the flip pole is -0.33 at
    e = 0 (the check's r∞) but -1.32 about a point of s = 0 at |e| = 0.7 δψ∞,
    where r = r∞/(1 - 0.49): locally unstable there (docstring)."""
    controller = RobustPPSMC(Pendulum(), RobustPPSMCGains())
    edge = 0.8 * 0.002
    assert flip_pole(controller, 100.0, 0.0) == pytest.approx(-0.33, abs=0.01)
    assert flip_pole(controller, 100.0, 0.7 * edge) == pytest.approx(-1.32, abs=0.01)
    assert flip_pole(controller, 100.0, -0.7 * edge) == pytest.approx(-1.32, abs=0.01)


def test_rppsmc_checks_both_ends_of_the_envelope():
    """With a fast envelope (μ = 900) and a small η the t₀ end decides:
    φ* = (k6 + η/(δψ0))/(2/Ts - c - k5 - 2μ(1 - ψ∞/ψ0)), where the frozen-t₀
    flip pole crosses -1; below it the warning fires (main: ψ∞ only)."""
    gains = RobustPPSMCGains(mu=900.0, eta=0.1)
    at_t0 = (20.0 + 0.1 / (0.8 * 0.3)) / (2000 - 110 - 1800 * (1 - 0.002 / 0.3))
    at_inf = (20.0 + 0.1 / (0.8 * 0.002)) / 1890.0
    assert at_t0 > at_inf
    need = RobustPPSMC.layer_condition(gains).min_width(TS)
    assert float(need[0]) == pytest.approx(at_t0, rel=1e-12)

    def pole(phi, t):
        law = RobustPPSMC(Pendulum(), dataclasses.replace(gains, phi=phi))
        return flip_pole(law, t, 0.0, 0.0)

    assert pole(at_t0 * (1 - 1e-6), 0.0) < -1.0 < pole(at_t0 * (1 + 1e-6), 0.0)
    between = dataclasses.replace(gains, phi=(at_t0 + at_inf) / 2)
    assert pole(between.phi, 100.0) > -1.0
    assert RobustPPSMC.sampled_layer_warning(between, TS) is not None
    assert layer_loop_gain(between, TS) > 2.0


def test_ppsmc_between_the_two_bounds_chatters_on_the_paper_arm(model, scenario):
    """φ = 0.0106 (above the closed envelope's 0.010582, below φ* = 0.010694):
    after the reaching phase |s| sits at the layer's edge from 0.5 to 0.8 s,
    then settles; at 0.0108 it is inside by 0.5 s (docs/robustness.md)."""
    from toolkit.study import prepare, run
    from toolkit.task import Timing

    experiment = prepare(dataclasses.replace(scenario, timing=Timing(1.0)))

    def peak(phi, start, stop):
        gains = PPSMCGains(switching="sat", phi=phi)
        result = run(experiment, PPSMC(model, gains)).result
        window = (result.t >= start) & (result.t < stop)
        return np.abs(result.s[window]).max() / phi

    assert peak(0.0106, 0.5, 0.8) > 0.99
    assert peak(0.0108, 0.5, 0.8) < 0.2


def test_robustness_page_growth_rate():
    """docs/robustness.md's growth rate near φ*: the exact flip pole at
    φ = 6.615 is ρ - 1 = 2.80e-3, Ts g (1/φ - 1/φ*) to first order (no /2)."""
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "robustness.md").read_text()
    assert "about Ts g (1/φ − 1/φ*) per period" in text
    assert "ρ − 1 = 2.80e-3 at φ = 6.615" in text
    g = 20 + 20 / (0.8 * 0.002)
    rho = spectral_radius(TS, 100.0, 10 + g / 6.615)
    assert rho - 1 == pytest.approx(2.80e-3, abs=5e-6)
    first = TS * g * (1 / 6.615 - 1 / PHI_STAR)
    k = 10 + g / 6.615
    assert rho - 1 == pytest.approx(first / (1 - TS * TS * k * 100 / 4), rel=0.01)


def ismc_matrix(dt, lam, k1, g):
    """The ZOH loop of (e, ė, z) inside ISMC's layer, g = k₂/φ:
    ë = -λė - k₁σ - g(σ + z), ż = k₁σ, σ = ė + λe (z by forward Euler)."""
    u = np.array([-(k1 + g) * lam, -(lam + k1 + g), -g])
    m = np.zeros((3, 3))
    m[0] = np.array([1.0, dt, 0.0]) + dt * dt / 2 * u
    m[1] = np.array([0.0, 1.0, 0.0]) + dt * u
    m[2] = np.array([dt * k1 * lam, dt * k1, 1.0])
    return m


@pytest.mark.parametrize(
    ("lam", "k1", "k2"),
    [(10.0, 5.0, 5.0), (33.2, 38.2, 1.03), (100.0, 500.0, 50.0), (500.0, 800.0, 10.0)],
)
def test_ismc_condition_is_the_third_order_loops(lam, k1, k2):
    """ISMC's φ* = k₂(1 - Ts k₁/2)/(2/Ts - λ - k₁) is where the 3x3 loop's
    spectral radius crosses 1, at -1 (SMC's formula, without the integral,
    would be off by up to 40 % for large k₁)."""
    gains = ISMCGains(lam=lam, k1=k1, k2=k2, switching="sat")
    phi_star = float(ISMC.layer_condition(gains).min_width(TS)[0])
    assert phi_star == pytest.approx(
        k2 * (1 - TS * k1 / 2) / (2 / TS - lam - k1), rel=1e-12
    )
    for phi, stable in ((phi_star * 1.0001, True), (phi_star * 0.9999, False)):
        poles = np.linalg.eigvals(ismc_matrix(TS, lam, k1, k2 / phi))
        assert bool(np.abs(poles).max() < 1.0) is stable
    poles = np.linalg.eigvals(ismc_matrix(TS, lam, k1, k2 / phi_star))
    assert np.min(np.abs(poles + 1.0)) < 1e-6


def stateful_one_joint_loop(cls, gains, seconds, e0):
    """|s| per period of a stateful law on the pendulum (exact model), its
    own state advanced, ë = a* held over each period."""
    law = cls(Pendulum(), gains)
    q, v, zero = np.array([e0]), np.zeros(1), np.zeros(1)
    s = np.empty(round(seconds / TS))
    for k in range(len(s)):
        out = law.compute_unchecked(k * TS, q, v, zero, zero, zero)
        a = law._held.a
        law.advance(TS)
        q, v = q + TS * v + TS * TS / 2 * a, v + TS * a
        s[k] = abs(out.s[0])
    return s


@pytest.mark.parametrize(
    ("cls", "gains"),
    [
        (ISMC, ISMCGains(lam=100.0, k1=500.0, k2=50.0, switching="sat")),
        (ASMC, ASMCGains(switching="sat", k_min=9.9999, k_max=10.0, rate=1e-9)),
    ],
    ids=["ismc", "asmc"],
)
def test_stateful_laws_sampled_loop_at_the_threshold(cls, gains):
    """Through the real law (its state advanced each period): 0.1 % below φ*
    |s| grows to the layer's edge; 0.1 % above it decays (ASMC with its gain
    held near K_max, the worst case)."""
    phi_star = float(cls.layer_condition(gains).min_width(TS)[0])
    below = stateful_one_joint_loop(
        cls, dataclasses.replace(gains, phi=phi_star * 0.999), 10.0, 1e-9
    )
    above = stateful_one_joint_loop(
        cls, dataclasses.replace(gains, phi=phi_star * 1.001), 10.0, 1e-9
    )
    assert below[-1000:].max() > 0.9 * phi_star * 0.999
    assert above[-1000:].max() < 1e-3 * phi_star


@pytest.mark.parametrize(
    ("name", "gains", "need"),
    [
        ("asmc", ASMCGains(switching="sat", phi=0.004), "0.00504"),
        ("ismc", ISMCGains(switching="tanh", phi=0.002), "0.00252"),
    ],
)
def test_asmc_and_ismc_thin_layers_are_warned(scenario, name, gains, need):
    """make_controller warns for an ASMC/ISMC layer too thin for Ts, naming
    the φ needed (main: no condition, silent), and not for a thick one."""
    from toolkit.study import make_controller, prepare
    from toolkit.task import Timing

    for phi, warns in ((gains.phi, True), (0.06, False)):
        layered = dataclasses.replace(gains, phi=phi)
        experiment = prepare(
            dataclasses.replace(scenario, gains={name: layered}, timing=Timing(0.05))
        )
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            make_controller(experiment, name)
        chatter = [w for w in caught if issubclass(w.category, DiscreteTimeWarning)]
        assert bool(chatter) is warns
        if warns:
            assert f"use phi > {need} " in str(chatter[0].message)
