"""Physical and mathematical properties each stated once, each a known bug's catch.

Every test names the property it checks in its docstring; each was checked
to fail on the bug it is written against (docs/testing.md lists them).
"""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from tests.support.doubles import ConstantTorque, hold
from tests.support.two_link import TwoLink
from toolkit.control import CONTROLLERS, NTSMC, ComputedTorque, NTSMCGains
from toolkit.control.sliding_surfaces import odd_power, switching_function
from toolkit.exceptions import InitialConditionError, InvalidGains, InvalidParameter
from toolkit.robot.mismatch import mismatched_model
from toolkit.robot.model import PinocchioModel, RobotModel
from toolkit.sim import MeasurementNoise, simulate
from toolkit.sim.conditions import Conditions, LoopConditions
from toolkit.sim.friction import Friction
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import make_controller, paper_scenario, prepare, run
from toolkit.task import Circle, Timing, track_circle


class TestSwitchingLaws:
    @pytest.mark.parametrize("phi", [0.05, 2.0])
    def test_sat_is_linear_inside_the_layer(self, phi):
        """Inside the layer sat(s/φ) = s/φ: at s = φ/2 it is 0.5; outside ±1."""
        sat = switching_function("sat", phi)
        np.testing.assert_allclose(sat(np.array([phi / 2, -phi / 4])), [0.5, -0.25])
        np.testing.assert_array_equal(sat(np.array([3 * phi, -3 * phi])), [1, -1])

    @pytest.mark.parametrize("phi", [0.05, 2.0])
    def test_tanh_layer_width(self, phi):
        """tanh(s/φ) at s = φ/2 is tanh(0.5)."""
        law = switching_function("tanh", phi)
        assert law(np.array([phi / 2]))[0] == pytest.approx(np.tanh(0.5), rel=1e-15)


class TestNTSMC:
    def test_surface_value(self, model):
        """s = e + β⁻¹ sig(ė)^(p/q) at given (e, ė), γ = 5/3 by default."""
        ctrl = NTSMC(model, NTSMCGains(beta=4.0))
        e, de = np.array([0.01, -0.02]), np.array([-0.3, 0.5])
        s = ctrl.acceleration(0.0, e, de, np.zeros(2)).s
        expected = e + np.sign(de) * np.abs(de) ** (5 / 3) / 4.0
        np.testing.assert_allclose(s, expected, rtol=1e-14)

    @pytest.mark.parametrize("p, q", [(3, 3), (7, 7)])
    def test_exponent_one_is_refused(self, p, q):
        """γ = p/q must be strictly above 1 (γ = 1 is not a terminal surface)."""
        with pytest.raises(InvalidGains, match="NTSMCGains"):
            NTSMCGains(p=p, q=q)

    def test_finite_time_on_the_surface(self):
        """On s = 0, ė = -sig(β e)^(1/γ) brings e to zero in finite time: it
        reaches e1 at t = γ/(γ-1) (e0^(1-1/γ) - e1^(1-1/γ)) / β^(1/γ), so the
        time to 1e-6 e0 is already 99.6 % of the total (RK4 here)."""
        beta, gamma, e0 = 10.0, 5 / 3, 0.2
        e1 = 1e-6 * e0
        power = 1 - 1 / gamma

        def reach(e):
            return gamma / (gamma - 1) * (e0**power - e**power) / beta ** (1 / gamma)

        def rate(e):
            return -np.sign(e) * abs(beta * e) ** (1 / gamma)

        e, t, h = e0, 0.0, 1e-5
        for _ in range(200_000):
            if e <= e1:
                break
            k1 = rate(e)
            k2 = rate(e + h / 2 * k1)
            k3 = rate(e + h / 2 * k2)
            k4 = rate(e + h * k3)
            e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
        assert e <= e1
        assert t == pytest.approx(reach(e1), rel=1e-3)
        assert reach(e1) / reach(0.0) > 0.99
        assert odd_power(np.array([-8.0]), 1 / 3)[0] == pytest.approx(-2.0)


def test_computed_torque_error_dynamics(model):
    """On the exact model computed torque gives ë + kd ė + kp e = 0: with the
    default kp = 100, kd = 20 and ė(0) = 0, e(t) = e0 (1 + 10 t) e^(-10 t)
    (up to the zero-order hold's O(Ts) lag: Ts = 0.1 ms here)."""
    q_d = np.array([0.4, -0.6])
    e0 = np.array([0.02, -0.01])
    ref = hold(q_d, 1.0, dt=1e-4)
    res = simulate(model, ComputedTorque(model), ref, q_d + e0, np.zeros(2))
    t = res.t[:, None]
    expected = e0 * (1 + 10 * t) * np.exp(-10 * t)
    np.testing.assert_allclose(res.q - q_d, expected, atol=1e-5)


def test_mismatched_plant_is_the_heavier_arm():
    """With mass_scale 1.5 the settled holding torque is the heavier plant's
    gravity, not the nominal model's: the plant really is the heavier arm."""
    scenario = paper_scenario()
    scenario = dataclasses.replace(
        scenario, timing=Timing(3.0), conditions=Conditions(mass_scale=1.5)
    )
    experiment = prepare(scenario)
    q = np.array([0.7, -0.5])
    still = hold(q, 3.0)
    tip = experiment.model.frame_position(q, "end_effector")
    still = dataclasses.replace(
        still, frame="end_effector", position=np.tile(tip, (len(still.t), 1))
    )
    held = dataclasses.replace(experiment, reference=still, q0=q, v0=np.zeros(2))
    result = run(held, make_controller(held, "ct")).result
    tau_end, q_end = result.tau[-1], result.q[-1]
    heavier = experiment.plant_conditions.model.gravity(q_end)
    np.testing.assert_allclose(tau_end, heavier, rtol=1e-4)
    np.testing.assert_allclose(heavier, 1.5 * experiment.model.gravity(q_end))
    assert not np.allclose(tau_end, experiment.model.gravity(q_end), rtol=0.1)


def test_noise_changes_only_what_the_controller_sees(model):
    """A controller that ignores the state gives a bit-identical plant
    trajectory with and without measurement noise."""
    q0 = np.array([0.3, -0.4])
    ref = hold(q0, 0.5)
    quiet = simulate(model, ConstantTorque(model, [1.0, 0.5]), ref, q0, np.zeros(2))
    noisy = simulate(
        model,
        ConstantTorque(model, [1.0, 0.5]),
        ref,
        q0,
        np.zeros(2),
        LoopConditions(noise=MeasurementNoise(1e-2, 1e-1, seed=4)),
    )
    assert np.array_equal(quiet.q, noisy.q) and np.array_equal(quiet.v, noisy.v)


def test_coulomb_friction_dissipates(model):
    """With Coulomb friction alone a passive arm's energy never increases
    (τ_f · q̇ ≤ 0), and it does lose energy."""
    q0 = np.array([0.3, -0.4])
    res = simulate(
        PinocchioPlant(model, 4, friction=Friction(0.0, 0.8)),
        ConstantTorque(model, [0.0, 0.0]),
        hold(q0, 1.0),
        q0,
        np.zeros(2),
    )
    energy = [
        0.5 * v @ model.mass_matrix(q) @ v
        + pin.computePotentialEnergy(model.model, model.data, q)
        for q, v in zip(res.q, res.v)
    ]
    assert np.all(np.diff(energy) <= 1e-9)
    assert energy[0] - energy[-1] > 0.05


def test_saturation_is_symmetric(model):
    """A command (-80, 80) N m under a 50 N m limit is applied and logged as
    (-50, 50): both sides are clipped."""
    q0 = np.array([0.3, -0.4])
    ref = hold(q0, 0.01)
    res = simulate(
        model,
        ConstantTorque(model, [-80.0, 80.0]),
        ref,
        q0,
        np.zeros(2),
        LoopConditions(torque_limit=50),
    )
    assert np.all(res.tau == [-50.0, 50.0])
    free = simulate(model, ConstantTorque(model, [-50.0, 50.0]), ref, q0, np.zeros(2))
    assert np.array_equal(res.q, free.q)


def test_zero_order_hold_timing(model):
    """The torque computed at t_k is the one applied over [t_k, t_k + Ts): a
    torque switched on at t_k moves the arm only after t_k."""

    class StepAt(ConstantTorque):
        def compute(self, t, q, v, q_d, v_d, a_d, terms=None):
            tau = self.tau if t >= 0.0095 else np.zeros(2)
            return super().compute(t, q, v, q_d, v_d, a_d)._replace(tau=tau)

    q0 = np.array([0.0, 0.0])
    g = model.gravity(q0)
    ref = hold(q0, 0.02)
    held = simulate(model, ConstantTorque(model, g), ref, q0, np.zeros(2))
    stepped = simulate(model, StepAt(model, g + [5.0, 0.0]), ref, q0, np.zeros(2))
    # Gravity alone moves the arm as in the held run until the step at t = 10 ms.
    free = simulate(model, ConstantTorque(model, [0.0, 0.0]), ref, q0, np.zeros(2))
    assert np.array_equal(stepped.q[:11], free.q[:11])
    assert not np.array_equal(stepped.q[11], free.q[11])
    assert np.all(stepped.tau[10:] == g + [5.0, 0.0]) and np.all(stepped.tau[:10] == 0)
    assert np.allclose(held.q, q0, atol=1e-12)  # gravity compensation holds


def test_manifold_integrator_conserves_energy():
    """RK4 on a model with a continuous joint (q on the circle, integrated
    with pin.integrate) conserves a passive arm's energy."""
    from toolkit.study import robot_scenario

    scenario = robot_scenario("kinova")
    experiment = prepare(dataclasses.replace(scenario, timing=Timing(0.5)))
    model = experiment.model
    assert not model.is_vector_space
    q0 = experiment.q0
    res = simulate(
        PinocchioPlant(model, 4),
        ConstantTorque(model, np.zeros(model.nv)),
        dataclasses.replace(experiment.reference),
        q0,
        np.full(model.nv, 0.3),
    )
    energy = [
        0.5 * v @ model.mass_matrix(q) @ v
        + pin.computePotentialEnergy(model.model, model.data, q)
        for q, v in zip(res.q, res.v)
    ]
    assert np.ptp(energy) < 1e-5 * max(1.0, abs(energy[0]))
    assert np.ptp(res.v) > 0.1  # it did move


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_law_reduces_to_feedforward_at_zero_error(model, rng, name):
    """With e = ė = 0 every controller's torque is M q̈_d + C q̇ + G."""
    ctrl = CONTROLLERS[name](model)
    for _ in range(5):
        q, v, a = (rng.uniform(-1, 1, 2) for _ in range(3))
        out = ctrl.compute(0.3, q, v, q.copy(), v.copy(), a)
        expected = model.mass_matrix(q) @ a + model.nonlinear_effects(q, v)
        np.testing.assert_allclose(out.tau, expected, atol=1e-12)


class TestProtocolIsComplete:
    def test_numpy_model_is_a_robot_model(self):
        """A model written only against the protocol satisfies it."""
        assert isinstance(TwoLink(), RobotModel)

    def test_ik_controllers_and_simulator_run_on_it(self, model):
        """IK, every controller and simulate run unchanged on the numpy model
        and give the Pinocchio model's numbers (closed forms = Pinocchio)."""
        scenario = paper_scenario()
        times = Timing(1.0).times
        numpy_model = TwoLink()
        q_init = np.array(scenario.start.q0)
        ref_np = track_circle(numpy_model, "end_effector", Circle(), times, q_init)
        ref_pin = track_circle(model, "end_effector", Circle(), times, q_init)
        np.testing.assert_allclose(ref_np.q, ref_pin.q, atol=1e-10)
        np.testing.assert_allclose(ref_np.a, ref_pin.a, atol=1e-8)
        for name, cls in CONTROLLERS.items():
            a = simulate(numpy_model, cls(numpy_model), ref_np, q_init, np.zeros(2))
            b = simulate(model, cls(model), ref_pin, q_init, np.zeros(2))
            assert a.diverged == b.diverged, name
            np.testing.assert_allclose(a.q[:200], b.q[:200], atol=1e-6, err_msg=name)

    def test_three_dof_arm_tracks(self, tmp_path):
        """The controllers are generic in n: on a 3-link planar arm every
        paper controller brings the tip within 0.1 mm of the circle in 2 s."""
        from toolkit.robot.planar_arm import planar_arm_urdf_string
        from toolkit.study import robot_scenario

        urdf = tmp_path / "arm3.urdf"
        urdf.write_text(
            planar_arm_urdf_string(lengths=(0.25, 0.2, 0.15), masses=(2, 1.5, 1))
        )
        scenario = robot_scenario(str(urdf))
        experiment = prepare(dataclasses.replace(scenario, timing=Timing(3.0)), 3)
        assert experiment.model.nv == 3
        for name in ("smc", "ftsmc", "ppsmc"):
            r = run(experiment, make_controller(experiment, name)).result
            late = r.t >= 2.0
            err = np.linalg.norm(r.ee_position - r.ee_desired, axis=1)[late]
            assert not r.diverged and err.max() < 1e-4, name


def test_pinocchio_model_is_a_robot_model(model):
    """The shipped model satisfies the protocol it is used through."""
    assert isinstance(model, PinocchioModel) and isinstance(model, RobotModel)


class TestPlantVariations:
    @pytest.mark.parametrize("arm", ["paper", "ur5"])
    def test_mass_scale_scales_the_whole_mass_matrix(self, model, rng, arm):
        """Scaling every link's mass and rotational inertia by c scales M(q)
        and g(q) by c; the defaults leave the model as it is (the UR5 has
        rotational inertia, the paper arm's links are point masses)."""
        if arm == "ur5":
            from toolkit.robot.source import load_robot
            from toolkit.study import robot_scenario

            model = load_robot(robot_scenario("ur5").robot)
        heavy = mismatched_model(model, mass_scale=0.6)
        same = mismatched_model(model)
        for q in rng.uniform(-np.pi, np.pi, (5, model.nq)):
            m = model.mass_matrix(q)
            np.testing.assert_allclose(heavy.mass_matrix(q), 0.6 * m, rtol=1e-12)
            np.testing.assert_allclose(
                heavy.gravity(q), 0.6 * model.gravity(q), rtol=1e-10, atol=1e-10
            )
            np.testing.assert_allclose(same.mass_matrix(q), m, rtol=1e-15)

    @pytest.mark.parametrize(
        "kwargs",
        [
            {"mass_scale": 0.0},
            {"mass_scale": np.inf},
            {"payload": -0.1},
            {"payload": np.inf, "frame": "end_effector"},
        ],
    )
    def test_mismatch_must_be_physical(self, model, kwargs):
        """A mass scale must be positive and finite, a payload finite, >= 0."""
        with pytest.raises(InvalidParameter):
            mismatched_model(model, **kwargs)

    @pytest.mark.parametrize("field", ["viscous", "coulomb"])
    def test_friction_is_non_negative_and_read_only(self, field):
        """Friction coefficients are >= 0 and cannot be changed afterwards."""
        with pytest.raises(InvalidParameter):
            Friction(**{field: [0.5, -0.1]})
        friction = Friction(**{field: [0.5, 0.2]})
        with pytest.raises(ValueError):
            getattr(friction, field)[0] = 0.0


def test_start_without_argument_restarts_the_clock_at_zero(model):
    """start() makes compute(t) the law at t, like a fresh controller."""
    from toolkit.control import PPSMC

    fresh, restarted = PPSMC(model), PPSMC(model)
    restarted.start(2.0)
    restarted.start()
    q_d, zero = np.array([0.4, -0.6]), np.zeros(2)
    args = (0.3, q_d + [0.005, -0.002], zero, q_d, zero, zero)
    np.testing.assert_array_equal(restarted.compute(*args)[0], fresh.compute(*args)[0])


class TestGainFields:
    LAWS = ("smc", "ftsmc", "ppsmc", "ntsmc", "rppsmc")

    @pytest.mark.parametrize("name", LAWS)
    def test_switching_and_layer_are_checked_by_name(self, name):
        """An unknown switching law or a layer width <= 0 is refused, naming
        the gains class and the field."""
        gains = CONTROLLERS[name].gains_type
        with pytest.raises(InvalidGains, match=rf"{gains.__name__}\.switching"):
            gains(switching="sgn")
        with pytest.raises(InvalidGains, match=rf"{gains.__name__}\.phi"):
            gains(phi=0.0)

    @pytest.mark.parametrize("name", LAWS)
    def test_switching_and_layer_are_keyword_only(self, name):
        """switching and phi are keyword-only fields; φ defaults to 0.05 (10
        with sat for the robust PPSMC)."""
        gains = CONTROLLERS[name].gains_type
        kw_only = {f.name: f.kw_only for f in dataclasses.fields(gains)}
        assert kw_only["switching"] is True and kw_only["phi"] is True
        default = gains()
        expected = (10.0, "sat") if name == "rppsmc" else (0.05, "sign")
        assert (float(default.phi[0]), default.switching) == expected


class TestGainRules:
    @pytest.mark.parametrize(
        "make",
        [
            lambda: CONTROLLERS["ftsmc"].gains_type(a=5, b=5),  # a/b must be < 1
            lambda: NTSMCGains(p=7, q=3),  # p/q must be < 2
            lambda: CONTROLLERS["ppsmc"].gains_type(psi0=0.002, psi_inf=0.002),
            lambda: CONTROLLERS["ppsmc"].gains_type(
                psi0=[0.5, 0.002], psi_inf=[0.01, 0.002]
            ),
            lambda: CONTROLLERS["ppsmc"].gains_type(psi0=0.001, psi_inf=[0.002, 1e-4]),
        ],
        ids=["ftsmc a=b", "ntsmc p/q>2", "psi0=psi_inf", "per joint", "scalar psi0"],
    )
    def test_cross_field_rules(self, make):
        """Exponent ratios stay inside their open intervals and ψ0 > ψ∞ on
        every joint, scalars broadcast."""
        with pytest.raises(InvalidGains):
            make()

    def test_envelope_sizes_are_checked_against_the_robot(self, model):
        """ψ0 and ψ∞ of different lengths are accepted as gains and refused
        when bound to a robot, naming the field."""
        from toolkit.control import PPSMC
        from toolkit.exceptions import DimensionMismatch

        gains = CONTROLLERS["ppsmc"].gains_type(
            psi0=[0.5, 0.4, 0.3], psi_inf=[0.01, 0.02]
        )
        with pytest.raises(DimensionMismatch, match="PPSMCGains.psi0"):
            PPSMC(model, gains)

    def test_error_at_the_bound_is_refused(self, model):
        """PPSMC refuses a start whose error equals its bound δψ(0)."""
        from toolkit.control import PPSMC

        ctrl = PPSMC(model)
        limit = float(ctrl.gains.delta[0] * ctrl.gains.psi0[0])  # δ ψ0
        with pytest.raises(InitialConditionError):
            ctrl.check_initial_state(np.array([limit, 0.0]), np.zeros(2))
        ctrl.check_initial_state(np.array([0.99 * limit, 0.0]), np.zeros(2))

    def test_batch_runs_may_differ_in_a_fraction_gain(self, model):
        """Per-joint gains, fractions included, may differ between the runs
        of a batch; exponents may not."""
        ppsmc = CONTROLLERS["ppsmc"].gains_type
        assert ppsmc(delta=0.7).first_shared_difference(ppsmc(delta=0.9)) is None
        ftsmc = CONTROLLERS["ftsmc"].gains_type
        assert ftsmc(a=3).first_shared_difference(ftsmc(a=5)) == "a"


def test_computed_torque_reports_its_surface(model):
    """Computed torque reports s = ė + (kp/kd) e, its error dynamics' surface."""
    from toolkit.control import ComputedTorqueGains

    ctrl = ComputedTorque(model, ComputedTorqueGains(kp=[100.0, 64.0], kd=[20.0, 8.0]))
    e, de = np.array([0.01, -0.02]), np.array([0.3, 0.1])
    s = ctrl.acceleration(0.0, e, de, np.zeros(2)).s
    np.testing.assert_allclose(s, de + np.array([5.0, 8.0]) * e, rtol=1e-15)


def test_ntsmc_acceleration_closed_form(model):
    """NTSMC commands q̈* = q̈_d - (β/γ) sig(ė)^(2-γ) - k s - η sign(s)."""
    g = NTSMCGains(beta=4.0, k=30.0, eta=2.0)
    e, de = np.array([0.01, -0.02]), np.array([-0.3, 0.5])
    a_d = np.array([0.2, -0.1])
    out = NTSMC(model, g).acceleration(0.0, e, de, a_d)
    gamma = 5 / 3
    expected = (
        a_d
        - 4.0 / gamma * odd_power(de, 2 - gamma)
        - 30.0 * out.s
        - 2.0 * np.sign(out.s)
    )
    np.testing.assert_allclose(out.a, expected, rtol=1e-14)


def test_switching_function_defaults():
    """switching_function() is sign(s); sat and tanh default to φ = 0.05."""
    s = np.array([-0.3, 0.01, 0.0])
    np.testing.assert_array_equal(switching_function()(s), np.sign(s))
    np.testing.assert_allclose(switching_function("sat")(s), [-1.0, 0.2, 0.0])
    np.testing.assert_allclose(switching_function("tanh")(s), np.tanh(s / 0.05))
