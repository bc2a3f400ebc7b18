import numpy as np
import pinocchio as pin
import pytest

from tests.support.doubles import ConstantTorque, hold
from toolkit.control import PPSMC, SMC, PPSMCGains, SMCGains
from toolkit.exceptions import BoundViolation, DimensionMismatch, InvalidParameter
from toolkit.sim.integrators import rk4_step, vector_space_rk4
from toolkit.sim.plants import PinocchioPlant
from toolkit.sim.simulation import simulate


def energy(model, q, v):
    kinetic = 0.5 * v @ model.mass_matrix(q) @ v
    return kinetic + pin.computePotentialEnergy(model.model, model.data, q)


class TestSimulate:
    def test_passive_arm_conserves_energy(self, model):
        """With zero torque, RK4 at 1 ms keeps the total energy to 1e-7 J."""
        q0, v0 = np.array([0.3, -0.4]), np.array([0.5, 1.0])
        res = simulate(model, ConstantTorque(model, [0, 0]), hold(q0, 2.0), q0, v0)
        e = np.array([energy(model, q, v) for q, v in zip(res.q, res.v)])
        assert np.abs(e - e[0]).max() < 1e-7
        assert np.abs(res.v).max() > 1.0  # it really swung

    def test_substeps_converge(self, model, reference, q0):
        """Splitting the hold period into RK4 substeps changes little."""
        ref = reference.head(1001)
        v0 = np.zeros(2)
        one = simulate(PinocchioPlant(model, 1), SMC(model, SMCGains()), ref, q0, v0)
        four = simulate(PinocchioPlant(model, 4), SMC(model, SMCGains()), ref, q0, v0)
        assert np.abs(one.q - four.q).max() < 1e-6

    def test_disturbance_adds_to_torque(self, model):
        """A disturbance d(t) acts exactly like extra applied torque."""
        q0, v0 = np.array([0.3, -0.4]), np.zeros(2)
        d = np.array([1.5, -0.5])
        disturbed = simulate(
            PinocchioPlant(model, disturbance=lambda t: d),
            ConstantTorque(model, [0, 0]),
            hold(q0),
            q0,
            v0,
        )
        pushed = simulate(model, ConstantTorque(model, d), hold(q0), q0, v0)
        np.testing.assert_allclose(disturbed.q, pushed.q, atol=1e-14)

    def test_zero_order_hold(self, model):
        """The logged torque is the torque held over each period."""
        q0 = np.array([0.3, -0.4])
        res = simulate(
            model, ConstantTorque(model, [2.0, 1.0]), hold(q0, 0.1), q0, np.zeros(2)
        )
        assert np.all(res.tau == [2.0, 1.0])
        assert len(res.t) == 101 and res.t[-1] == pytest.approx(0.1)

    def test_divergence_is_a_result(self, model):
        """A blow-up stops the run with time and joint, not NaN or a raise."""
        q0 = np.array([0.3, -0.4])
        res = simulate(
            model, ConstantTorque(model, [0.0, 1e9]), hold(q0), q0, np.zeros(2)
        )
        assert res.diverged
        assert res.divergence.joint == 1
        assert str(res.divergence).startswith("diverged at t = 0.0010 s, joint q2: ")
        assert np.all(np.isfinite(res.q)) and len(res.t) == 1

    def test_ppsmc_bound_exit_is_divergence(self, model, reference, q0):
        """A disturbance too strong for PPSMC ends the run when e leaves ±δψ."""
        ref = reference.head(1001)
        res = simulate(
            PinocchioPlant(model, disturbance=lambda t: np.array([0.0, -300.0])),
            PPSMC(model, PPSMCGains()),
            ref,
            q0,
            np.zeros(2),
        )
        assert res.diverged
        assert isinstance(res.divergence, BoundViolation)
        assert abs(res.divergence.value) >= res.divergence.bound > 0
        assert "PPSMC error" in str(res.divergence)
        assert "left its bound" in str(res.divergence)
        assert np.all(np.abs(res.q - res.q_d) < res.bound)

    def test_bad_substeps(self, model):
        """Substeps must be an integer from 1 to 10000."""
        for bad in (0, 2.5, 10**20):
            with pytest.raises(InvalidParameter) as info:
                PinocchioPlant(model, substeps=bad)
            assert str(info.value) == (
                f"substeps must be an integer from 1 to 10000, got {bad}"
            )

    def test_nonfinite_torque_ends_the_run(self, model):
        """A law whose torque overflows ends the run at that instant, with no
        non-finite torque logged (the batch says the same)."""
        from toolkit.control import SMC, SMCGains

        q0 = np.array([0.3, -0.4])
        huge = SMC(model, SMCGains(lam=1e308, k1=1e308, k2=1e308))
        with np.errstate(over="ignore", invalid="ignore"):
            res = simulate(model, huge, hold(q0 + 0.1, 0.01), q0, np.zeros(2))
        assert res.diverged and res.divergence.time == 0.0
        assert "control torque is not finite" in str(res.divergence)
        assert np.all(np.isfinite(res.tau))

    def test_initial_state_shape(self, model):
        """q0 and v0 are array-likes of shape (nq,) and (nv,)."""
        q0 = [0.3, -0.4]
        res = simulate(model, ConstantTorque(model, [0, 0]), hold(q0, 0.01), q0, (0, 0))
        assert len(res.t) == 11
        with pytest.raises(DimensionMismatch) as info:
            simulate(model, ConstantTorque(model, [0, 0]), hold(q0), q0, [0.0])
        assert str(info.value) == "v0 must have shape (2,), got (1,)"


class TestIntegrators:
    def test_fused_rk4_equals_manifold_rk4(self, model, rng):
        """vector_space_rk4 is rk4_step with integrate(q, dq) = q + dq."""
        h = 1e-3
        fused = vector_space_rk4(model.forward_dynamics, 2, h)
        for _ in range(10):
            q, v, tau = (rng.uniform(-2, 2, 2) for _ in range(3))
            q1, v1 = fused(q, v, tau)
            q2, v2 = rk4_step(model.forward_dynamics, model.integrate, q, v, tau, h)
            np.testing.assert_allclose(q1, q2, rtol=0, atol=1e-14)
            np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-12)


def test_result_holds_cartesian_traces(model, reference, scenario, q0):
    """A run on an IK reference records the frame's actual and desired path."""
    res = simulate(
        model,
        SMC(model, SMCGains()),
        reference.head(101),
        q0,
        np.zeros(2),
    )
    np.testing.assert_allclose(
        res.ee_position[0][[0, 2]], [0.45, 0.3 * np.sin(np.pi / 3)]
    )
    np.testing.assert_allclose(
        res.ee_desired, scenario.path.position(res.t), atol=1e-15
    )
    assert res.ee_position.shape == res.ee_desired.shape == (101, 3)


class TestPlant:
    def test_one_run_takes_vectors_or_a_batch_of_one(self, model):
        """A plant of one run steps (nv,) vectors and (1, nv) rows alike, to
        the same numbers; it refuses a batch of two."""
        q0, v0, tau = np.array([0.3, -0.4]), np.array([0.5, 1.0]), np.array([1.0, 2.0])
        plant = PinocchioPlant(model)
        plant.reset(q0, v0)
        q1, v1 = plant.step(0.0, tau, 1e-3)
        plant.reset(q0[None], v0[None])
        q2, v2 = plant.step(0.0, tau[None], 1e-3)
        assert q1.shape == (2,) and q2.shape == (1, 2)
        np.testing.assert_array_equal(q2[0], q1)
        np.testing.assert_array_equal(v2[0], v1)
        with pytest.raises(DimensionMismatch) as info:
            plant.reset(np.stack([q0, q0]), np.stack([v0, v0]))
        assert str(info.value) == (
            "this plant of 1 run needs q (1, 2) and v (1, 2); got (2, 2) and (2, 2)"
        )

    def test_batch_rows_equal_serial_steps(self, model, rng):
        """PinocchioPlant.batch of two runs (one with friction, one with a
        heavier model and a disturbance) steps each row as its serial plant."""
        from toolkit.robot import mismatched_model
        from toolkit.sim import Friction, PlantConditions

        heavy = mismatched_model(model, 1.3)
        sides = [
            PlantConditions(model, friction=Friction(0.2, 0.1)),
            PlantConditions(heavy, lambda t: np.array([1.0, -2.0]), mismatched=True),
        ]
        batch = PinocchioPlant.batch(sides, substeps=3)
        assert batch.run_count == 2
        q, v, tau = (rng.uniform(-1, 1, (2, 2)) for _ in range(3))
        batch.reset(q, v)
        qb, vb = batch.step(0.1, tau, 1e-3)
        for r, side in enumerate(sides):
            alone = PinocchioPlant(side.model, 3, side.disturbance, side.friction)
            alone.reset(q[r], v[r])
            qa, va = alone.step(0.1, tau[r], 1e-3)
            np.testing.assert_array_equal(qb[r], qa)
            np.testing.assert_array_equal(vb[r], va)
        with pytest.raises(DimensionMismatch):
            batch.reset(q[0], v[0])

    def test_batch_of_a_model_without_pinocchio(self, rng):
        """Any RobotModel batches: a pure-numpy model's rows are stepped with
        its own forward dynamics, equal to its serial plant."""
        from tests.support.two_link import TwoLink
        from toolkit.sim import PlantConditions

        model = TwoLink()
        batch = PinocchioPlant.batch([PlantConditions(model)] * 3, substeps=2)
        q, v, tau = (rng.uniform(-1, 1, (3, 2)) for _ in range(3))
        batch.reset(q, v)
        qb, vb = batch.step(0.0, tau, 1e-3)
        for r in range(3):
            alone = PinocchioPlant(model, 2)
            alone.reset(q[r], v[r])
            qa, va = alone.step(0.0, tau[r], 1e-3)
            np.testing.assert_array_equal(qb[r], qa)
            np.testing.assert_array_equal(vb[r], va)


def test_loop_conditions_are_validated(model):
    """A torque limit is positive numbers, stored read-only, and must fit the
    arm when simulated (1 or nv values)."""
    from toolkit.sim import LoopConditions

    for bad in ([-1.0], [np.nan], [], "x"):
        with pytest.raises(InvalidParameter, match="torque_limit must be"):
            LoopConditions(torque_limit=bad)
    loop = LoopConditions(torque_limit=(50, 40))
    assert loop.torque_limit.tolist() == [50.0, 40.0]
    assert not loop.torque_limit.flags.writeable
    assert loop == LoopConditions(torque_limit=[50.0, 40.0])
    q0 = np.array([0.3, -0.4])
    with pytest.raises(DimensionMismatch, match="torque_limit has 3 values"):
        three = LoopConditions(torque_limit=(1, 2, 3))
        simulate(model, ConstantTorque(model, [0, 0]), hold(q0), q0, q0 * 0, three)


def test_plant_options_are_not_loop_options(model):
    """The old positional substeps (now the plant's) is refused in one line
    that names where it belongs."""
    q0 = np.array([0.3, -0.4])
    with pytest.raises(InvalidParameter, match=r"PinocchioPlant\(model, substeps"):
        simulate(model, ConstantTorque(model, [0, 0]), hold(q0), q0, q0 * 0, 4)
