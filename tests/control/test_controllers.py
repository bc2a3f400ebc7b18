import numpy as np
import pytest

from tests.support.doubles import hold
from tests.support.pendulum import Pendulum
from toolkit.control import CONTROLLERS as REGISTRY
from toolkit.control import FTSMC, PPSMC, SMC, FTSMCGains, PPSMCGains, SMCGains
from toolkit.control.sliding_surfaces import fast_terminal_reaching_time
from toolkit.exceptions import (
    BoundViolation,
    DimensionMismatch,
    InitialConditionError,
    InvalidGains,
    InvalidParameter,
)
from toolkit.robot.model import RobotModel
from toolkit.sim.simulation import simulate

#: The contract suite runs over every controller of the registry.
CONTROLLERS = [(cls, cls.gains_type) for cls in REGISTRY.values()]
IDS = list(REGISTRY)


@pytest.fixture(params=CONTROLLERS, ids=IDS)
def controller(request, model):
    cls, gains = request.param
    return cls(model, gains())


class TestContract:
    def test_zero_error_gives_feedforward(self, controller, model, rng):
        """With e = ė = 0 the torque is exactly M(q) q̈_d + C(q, q̇) q̇ + G(q)."""
        for _ in range(10):
            q, v, a = (
                rng.uniform(-1, 1, 2),
                rng.uniform(-1, 1, 2),
                rng.uniform(-1, 1, 2),
            )
            out = controller.compute(0.3, q, v, q.copy(), v.copy(), a)
            expected = model.mass_matrix(q) @ a + model.nonlinear_effects(q, v)
            np.testing.assert_allclose(out.tau, expected, atol=1e-12)
            np.testing.assert_array_equal(out.s, np.zeros(2))

    def test_shapes_finite_deterministic_pure(self, controller, rng):
        """Output shapes are (nv,), finite, repeatable, and inputs untouched."""
        args = [0.05] + [rng.uniform(-0.05, 0.05, 2) for _ in range(5)]
        copies = [np.copy(a) for a in args[1:]]
        first = controller.compute(*args)
        second = controller.compute(*args)
        assert first.tau.shape == first.s.shape == (2,)
        assert np.all(np.isfinite(first.tau))
        np.testing.assert_array_equal(first.tau, second.tau)
        for a, c in zip(args[1:], copies):
            np.testing.assert_array_equal(a, c)

    def test_generic_in_dof(self, controller):
        """The same class drives a 1-DoF model that is not Pinocchio."""
        pendulum = Pendulum()
        assert isinstance(pendulum, RobotModel)
        cls = type(controller)
        ctrl = cls(pendulum, controller.gains)
        out = ctrl.compute(
            0.0,
            np.array([0.1]),
            np.zeros(1),
            np.array([0.12]),
            np.zeros(1),
            np.zeros(1),
        )
        assert out.tau.shape == (1,)

    def test_switching_is_a_parameter(self, model):
        """A different switching law changes only the switching term."""
        q, v = np.array([0.5, -0.5]), np.zeros(2)
        qd = q + 0.01
        zero = SMC(model, SMCGains(), switching=np.zeros_like)
        paper = SMC(model, SMCGains())
        diff = (
            paper.compute(0, q, v, qd, v, v).tau - zero.compute(0, q, v, qd, v, v).tau
        )
        # s < 0 on both joints, so sign(s) = -1 and the term is -M k2 sign(s).
        np.testing.assert_allclose(diff, model.mass_matrix(q) @ np.array([5.0, 5.0]))


class TestGains:
    def test_paper_defaults(self):
        """Defaults are Table 2 of the paper."""
        assert SMCGains().lam.tolist() == [10.0]
        g = FTSMCGains()
        assert (g.a, g.b, g.alpha[0], g.beta[0], g.k3[0], g.k4[0]) == (
            5,
            7,
            10,
            3,
            5,
            5,
        )
        p = PPSMCGains()
        assert (p.psi0[0], p.psi_inf[0], p.delta[0], p.mu[0]) == (0.3, 0.002, 0.8, 10)
        assert (p.c[0], p.k5[0], p.k6[0]) == (100, 10, 20)

    @pytest.mark.parametrize(
        ("make", "message"),
        [
            (
                lambda: SMCGains(k1=-1.0),
                "SMCGains.k1 must be positive and finite, got [-1.0]",
            ),
            (
                lambda: SMCGains(lam=(10, 0)),
                "SMCGains.lam must be positive and finite, got [10.0, 0.0]",
            ),
            (
                lambda: FTSMCGains(a=4),
                "FTSMCGains.a must be a positive odd integer, got 4",
            ),
            (
                lambda: FTSMCGains(b=2.5),
                "FTSMCGains.b must be a positive odd integer, got 2.5",
            ),
            (lambda: FTSMCGains(a=7, b=5), "FTSMCGains needs a < b, got a = 7, b = 5"),
            (
                lambda: FTSMCGains(guard=0.0),
                "FTSMCGains.guard must be positive and finite, got 0.0",
            ),
            (
                lambda: PPSMCGains(delta=1.0),
                "PPSMCGains.delta must be in (0, 1), got [1.0]",
            ),
            (
                lambda: PPSMCGains(psi0=0.001),
                "PPSMCGains needs psi0 > psi_inf, got "
                "psi0 = [0.001], psi_inf = [0.002]",
            ),
            (
                lambda: PPSMCGains(mu=float("nan")),
                "PPSMCGains.mu must be positive and finite, got [nan]",
            ),
        ],
    )
    def test_invalid(self, make, message):
        """Invalid gains are refused at construction, naming field and value."""
        with pytest.raises(InvalidGains) as info:
            make()
        assert str(info.value) == message

    def test_frozen(self):
        """Gains cannot be changed after construction, arrays included."""
        gains = SMCGains()
        with pytest.raises(AttributeError):
            gains.k1 = 3.0
        with pytest.raises(ValueError):
            gains.k1[0] = 3.0

    def test_dimension_mismatch(self, model):
        """Per-joint gains must have 1 or nv values."""
        with pytest.raises(DimensionMismatch) as info:
            SMC(model, SMCGains(k2=(1, 2, 3)))
        assert str(info.value) == (
            "SMCGains.k2 has 3 values but the robot has nv = 2 joints; "
            "give 1 or 2 values"
        )


class TestPPSMCInitialBound:
    def test_outside_bound(self, model):
        """An initial error outside ±δψ0 names the joint and a ψ0 that works."""
        ctrl = PPSMC(model, PPSMCGains(psi0=0.2))
        with pytest.raises(InitialConditionError) as info:
            ctrl.check_initial_state(np.array([-0.182, 0.124]), np.zeros(2))
        assert str(info.value) == (
            "PPSMC initial error of joint q1 is -0.1820 rad, outside the bound "
            "±delta*psi0 = ±0.1600 rad; use psi0 above 0.2275 (e.g. "
            "ppsmc.psi0=0.284)"
        )

    def test_inside_bound(self, model):
        """The paper's initial error is inside the paper's bound (0.24 rad), by
        a margin: the check passes, and fails once ψ0 shrinks below |e|/δ."""
        e0 = np.array([-0.182, 0.124])
        ctrl = PPSMC(model, PPSMCGains())
        assert ctrl.check_initial_state(e0, np.zeros(2)) is None
        assert np.all(np.abs(e0) < 0.8 * 0.3)
        with pytest.raises(InitialConditionError):
            PPSMC(model, PPSMCGains(psi0=0.182 / 0.8 - 1e-6)).check_initial_state(
                e0, np.zeros(2)
            )


class TestClosedLoop:
    def test_smc_reaching_law(self, model):
        """On the exact model, |s| decays as ṡ = -k1 s - k2 sign(s) until the
        sampling band, and V = ½ sᵀs never increases before it."""
        q0 = np.array([0.9, -0.8])
        ref = hold(np.array([1.2, -1.1]))
        res = simulate(model, SMC(model, SMCGains()), ref, q0, np.zeros(2))
        s = res.s
        lyap = 0.5 * np.sum(s * s, axis=1)
        band = 5.0 * 1e-3 * 2  # k2 Ts on each side of zero
        reaching = np.flatnonzero(np.abs(s).max(axis=1) > band)
        assert reaching.size > 100
        assert np.all(np.diff(lyap[: reaching[-1]]) <= 1e-12)
        # Discrete reaching law: s_{k+1} ≈ s_k - Ts (k1 s_k + k2 sign s_k).
        k = reaching[10]
        predicted = s[k] - 1e-3 * (5.0 * s[k] + 5.0 * np.sign(s[k]))
        np.testing.assert_allclose(s[k + 1], predicted, atol=2e-4)
        assert np.abs(s[-1]).max() < band

    def test_ftsmc_reaches_in_finite_time(self, model):
        """Once near s = 0, |e| falls below 1e-4 within the corrected eq. (37)
        time t_s (plus 50 ms of sampling slack), and stays at 1e-5 after."""
        q0 = np.array([0.9, -0.8])
        ref = hold(np.array([1.2, -1.1]), duration=3.0)
        res = simulate(model, FTSMC(model, FTSMCGains()), ref, q0, np.zeros(2))
        e = np.abs(res.q - res.q_d)
        reached = np.flatnonzero(np.abs(res.s).max(axis=1) > 0.02)[-1] + 1
        t_s = fast_terminal_reaching_time(e[reached], 10.0, 3.0, 5 / 7).max()
        deadline = res.t[reached] + t_s + 0.05
        assert np.all(e[res.t >= deadline] < 1e-4)
        assert np.abs(e[-1]).max() < 1e-5


class TestFusedLaws:
    """The hot-path forms equal the laws composed from the pure functions."""

    def test_ftsmc_matches_composition(self, model, rng):
        """FTSMC's fused law equals eq. (44) built from sliding_surfaces."""
        from toolkit.control.sliding_surfaces import (
            fast_terminal_surface,
            odd_power_slope,
        )

        gains = FTSMCGains(alpha=(10, 7), beta=(3, 2), k3=5, k4=(5, 4))
        ctrl = FTSMC(model, gains)
        alpha, beta = np.array([10, 7.0]), np.array([3, 2.0])
        for e in [rng.uniform(-0.2, 0.2, 2), np.array([0.0, 1e-8])]:
            de, a_d = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
            s = fast_terminal_surface(e, de, alpha, beta, 5 / 7)
            slope = beta * odd_power_slope(e, 5 / 7, 1e-6)
            a = a_d - alpha * de - slope * de - 5 * s - np.array([5, 4]) * np.sign(s)
            got_a, got_s, _ = ctrl.acceleration(0.0, e, de, a_d)
            np.testing.assert_allclose(got_s, s, rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(got_a, a, rtol=1e-12, atol=1e-12)

    def test_ppsmc_matches_composition(self, model, rng):
        """PPSMC's fused law equals eqs. (61)-(62) built from
        prescribed_performance, with and without the precomputed terms."""
        import toolkit.control.prescribed_performance as pp

        g = PPSMCGains(psi0=(0.3, 0.4), mu=(10, 5), c=(100, 50))
        psi0, psi_inf, mu = np.array([0.3, 0.4]), 0.002, np.array([10.0, 5.0])
        c, k5, k6, delta = np.array([100.0, 50.0]), 10.0, 20.0, 0.8
        times = np.linspace(0, 1, 11)
        ctrl = PPSMC(model, g)
        terms = ctrl.precompute(times)
        assert len(terms) == len(times)
        for k, t in enumerate(times):
            env = pp.performance_envelope(t, psi0, psi_inf, mu)
            e = rng.uniform(-0.7, 0.7, 2) * delta * env.psi
            de, a_d = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
            z = pp.transform_error(e, env.psi, delta)
            r = pp.transform_gain(e, env.psi, delta)
            th1 = pp.theta1(e, de, env.psi, env.dpsi)
            th2 = pp.theta2(e, de, env.psi, env.dpsi, env.ddpsi)
            dr = pp.transform_gain_rate(e, de, env.psi, env.dpsi, delta)
            s = r * th1 + c * z
            a = a_d - th2 + (-dr * th1 - c * r * th1 - k5 * s - k6 * np.sign(s)) / r
            for entry in (terms[k], None, ctrl.envelope(float(t))):
                got_a, got_s, bound = ctrl.acceleration(float(t), e, de, a_d, entry)
                np.testing.assert_allclose(got_s, s, rtol=1e-10)
                np.testing.assert_allclose(got_a, a, rtol=1e-9, atol=1e-9)
                np.testing.assert_allclose(bound, delta * env.psi, rtol=1e-14)
            np.testing.assert_allclose(
                ctrl.bound(float(t)), delta * env.psi, rtol=1e-14
            )


class TestRegistry:
    def test_every_controller_has_a_name_and_gains(self, model):
        """CONTROLLERS maps each name to its class; None gains are the defaults."""
        from toolkit.control import (
            ALIASES,
            CONTROLLERS,
            PAPER_CONTROLLERS,
            controller_class,
        )

        assert list(CONTROLLERS) == [
            *("smc", "ftsmc", "ppsmc", "ntsmc", "rppsmc", "ct"),
            *("sta", "asmc", "ismc"),
        ]
        assert PAPER_CONTROLLERS == ("smc", "ftsmc", "ppsmc")
        for name, cls in CONTROLLERS.items():
            assert cls.name == name
            ctrl = cls(model)
            assert ctrl.gains == cls.gains_type()
        assert controller_class("nftsmc") is CONTROLLERS[ALIASES["nftsmc"]]

    def test_unknown_name(self):
        """An unknown name lists the known ones."""
        from toolkit.control import controller_class
        from toolkit.exceptions import InvalidParameter

        with pytest.raises(InvalidParameter) as info:
            controller_class("pid")
        assert str(info.value) == (
            "unknown controller 'pid'; known: smc, ftsmc, ppsmc, ntsmc, rppsmc, ct, "
            "sta, asmc, ismc"
        )

    def test_wrong_gains_type(self, model):
        """A controller refuses another law's gains."""
        with pytest.raises(InvalidGains) as info:
            SMC(model, PPSMCGains())
        assert str(info.value) == "SMC takes SMCGains, got PPSMCGains"


def test_ppsmc_compute_raises_bound_violation(model):
    """Outside ±δψ(t) PPSMC.compute raises BoundViolation with where and how much."""
    from toolkit.exceptions import BoundViolation

    ctrl = PPSMC(model)
    q_d, zero = np.array([0.5, -0.5]), np.zeros(2)
    with pytest.raises(BoundViolation) as info:
        ctrl.compute(0.0, q_d + [0.0, 0.25], zero, q_d, zero, zero)
    err = info.value
    assert (err.time, err.joint) == (0.0, 1)
    assert err.value == pytest.approx(0.25)
    assert err.bound == pytest.approx(0.8 * 0.3)


class TestStart:
    def test_start_shifts_the_clock(self, model, rng):
        """After start(t0), compute(t0 + τ) is what a fresh controller gives at τ."""
        fresh, started = PPSMC(model), PPSMC(model)
        started.start(5.0)
        e, de, a_d = (rng.normal(0, 1e-4, 2) for _ in range(3))
        q_d = np.array([1.0, -1.0])
        for tau in (0.0, 0.1, 0.7):
            out = fresh.compute(tau, q_d + e, de, q_d, np.zeros(2), a_d)
            shifted = started.compute(5.0 + tau, q_d + e, de, q_d, np.zeros(2), a_d)
            # (5 + τ) - 5 differs from τ by rounding: compare to 1e-12.
            np.testing.assert_allclose(shifted.tau, out.tau, rtol=1e-12)
            np.testing.assert_allclose(shifted.bound, out.bound, rtol=1e-12)
        table = started.precompute(np.array([5.0, 5.1]))
        np.testing.assert_allclose(table[1].bound, fresh.bound(0.1), rtol=1e-12)
        assert not np.allclose(table[1].bound, fresh.bound(5.1))
        with pytest.raises(BoundViolation) as caught:
            started.compute(6.0, q_d + 0.1, np.zeros(2), q_d, np.zeros(2), a_d)
        assert caught.value.time == 6.0  # the loop's time

    def test_start_time_must_be_finite(self, model):
        """A non-finite start time is refused."""
        with pytest.raises(InvalidParameter, match="start time"):
            SMC(model).start(float("nan"))


class TestDescription:
    """Every law describes itself; figures and viewer read only that."""

    def test_colours_are_the_plots_of_before(self):
        """The built-in laws keep matplotlib's tab colours, and the viewer's
        RGB is the same colour (within 0.005 of its former table)."""
        from matplotlib.colors import to_hex

        from toolkit.figures.style import COLORS
        from toolkit.viewer import COLORS as RGB

        before = {
            "smc": "tab:blue",
            "ftsmc": "tab:green",
            "ppsmc": "tab:red",
            "ntsmc": "tab:purple",
            "nftsmc": "tab:purple",
            "rppsmc": "tab:orange",
            "ct": "tab:gray",
            "sta": "tab:cyan",
            "asmc": "tab:brown",
            "ismc": "tab:pink",
        }
        assert dict(COLORS) == {n: to_hex(c) for n, c in before.items()}
        viewer_before = {
            "smc": (0.12, 0.47, 0.71),
            "ftsmc": (0.17, 0.63, 0.17),
            "ppsmc": (0.84, 0.15, 0.16),
        }
        for name, rgb in viewer_before.items():
            np.testing.assert_allclose(RGB[name], rgb, atol=0.005)

    def test_labels_and_surfaces(self):
        """Display names and surface texts are those the figures showed."""
        from toolkit.figures.style import display_name

        labels = {n: cls.description().label for n, cls in REGISTRY.items()}
        assert labels == {n: n.upper() for n in REGISTRY}
        assert display_name("nftsmc sat") == "NTSMC sat"
        assert REGISTRY["ppsmc"].description().surface_text == (
            "s = ż + cz of the transformed error, 1/s"
        )
        assert REGISTRY["ppsmc"].info.drawn_last
        assert not REGISTRY["rppsmc"].info.drawn_last

    @pytest.mark.parametrize("name", ["smc", "ftsmc", "ntsmc", "ct"])
    def test_sliding_curve_is_where_s_vanishes(self, name):
        """Along the law's sliding_curve, the s its own law computes is 0."""
        cls = REGISTRY[name]
        controller = cls(Pendulum())
        e = np.linspace(-0.3, 0.3, 13)
        curve = cls.sliding_curve(controller.gains, 0, 1, e)
        for ei, dei in zip(e, curve):
            s = controller.acceleration(
                0.0, np.array([ei]), np.array([dei]), np.zeros(1)
            ).s
            assert abs(s[0]) < 1e-12

    def test_prescribed_laws(self):
        """PPSMC and RobustPPSMC have bounds δψ(t) and give δ; no fixed curve."""
        for name in ("ppsmc", "rppsmc"):
            cls = REGISTRY[name]
            assert cls.description().prescribed
            np.testing.assert_array_equal(
                cls.bound_fraction(cls.gains_type(), 2), [0.8, 0.8]
            )
            assert cls.sliding_curve(cls.gains_type(), 0, 2, np.zeros(3)) is None
        assert REGISTRY["smc"].bound_fraction(SMCGains(), 2) is None

    def test_boundary_layer(self):
        """boundary_layer names the law and φ, None for sign."""
        layer = SMC.boundary_layer(SMCGains(switching="tanh", phi=[0.1, 0.2]))
        assert layer.switching == "tanh"
        np.testing.assert_array_equal(layer.phi, [0.1, 0.2])
        assert SMC.boundary_layer(SMCGains()) is None


def test_gain_presets():
    """Per-robot gain defaults are control data; each call gives a copy."""
    from toolkit.control.presets import GAIN_PRESETS, gain_presets

    presets = gain_presets("xarm7")
    np.testing.assert_array_equal(presets["ppsmc"].psi0, [0.4])
    presets.clear()
    assert "ppsmc" in gain_presets("xarm7") and gain_presets("ur10") == {}
    assert set(gain_presets("ur5")) == set(gain_presets("panda")) == {"ppsmc"}
    with pytest.raises(TypeError):
        GAIN_PRESETS["xarm7"]["smc"] = SMCGains()  # type: ignore[index]
