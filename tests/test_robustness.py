import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from toolkit.controllers import (
    NFTSMC,
    PPSMC,
    SMC,
    NFTSMCGains,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from toolkit.disturbances import paper_disturbance, parse_disturbance
from toolkit.exceptions import InvalidGains, InvalidParameter
from toolkit.plant import Friction, FrictionPlant, mismatched_model
from toolkit.simulation import MeasurementNoise, simulate

from conftest import ConstantTorque, hold, run_example

ROOT = Path(__file__).resolve().parent.parent


class TestIngredients:
    def test_constant_disturbance_shifts_torque(self, model):
        """Holding a posture, a constant d shifts the settled torque by -d: the
        plant is in static balance, τ + d = G(q), with and without it."""
        q = np.array([1.0, -1.0])
        d = np.array([2.0, -1.0])
        ctrl = SMC(model, SMCGains(switching="sat", phi=0.05))
        plain = simulate(model, ctrl, hold(q, 2.0), q, np.zeros(2))
        pushed = simulate(
            model, ctrl, hold(q, 2.0), q, np.zeros(2), disturbance=lambda t: d
        )
        late = plain.t >= 1.5
        for res, extra in ((plain, 0.0), (pushed, d)):
            tau = res.tau[late].mean(axis=0)
            np.testing.assert_allclose(
                tau + extra, model.gravity(res.q[late].mean(axis=0)), atol=1e-3
            )
        shift = pushed.tau[late].mean(axis=0) - plain.tau[late].mean(axis=0)
        gravity_change = model.gravity(pushed.q[-1]) - model.gravity(plain.q[-1])
        np.testing.assert_allclose(shift, gravity_change - d, atol=1e-3)

    def test_paper_disturbance_values(self):
        """d1 = 2 sin(πt) + 1 and d2 = sin(πt) [N m]."""
        d = paper_disturbance()
        np.testing.assert_allclose(d(0.5), [3.0, 1.0])
        np.testing.assert_allclose(d(1.5), [-1.0, -1.0])
        np.testing.assert_allclose(parse_disturbance("paper", 2)(0.25), d(0.25))

    def test_disturbance_specs(self):
        """sin, step and sums parse; a bad spec names the form expected."""
        d = parse_disturbance("sin:2,1/0.5/1,0+step:1/0.5", 2)
        np.testing.assert_allclose(d(0.5), [3.0, 1.0])
        np.testing.assert_allclose(d(1.5), [-1.0 + 0.5, -1.0 + 0.5])
        assert parse_disturbance("none", 2) is None
        with pytest.raises(InvalidParameter) as info:
            parse_disturbance("sin:1,2,3/1", 2)
        assert str(info.value) == (
            "bad disturbance 'sin:1,2,3/1': use none, paper, sin:A/F[/OFFSET] or "
            "step:TIME/VALUE with 1 or 2 comma-separated values, joined by +"
        )

    def test_noise_reproducible(self, model):
        """The same seed gives the same run; another seed another one."""
        q = np.array([1.0, -1.0])
        ctrl = SMC(model, SMCGains())

        def go(seed):
            noise = MeasurementNoise(1e-3, 1e-2, seed)
            return simulate(model, ctrl, hold(q, 0.3), q, np.zeros(2), noise=noise).tau

        np.testing.assert_array_equal(go(3), go(3))
        assert np.abs(go(3) - go(4)).max() > 1e-3

    def test_saturation_never_exceeded(self, model, reference, scenario):
        """With a 50 N m limit, no applied torque exceeds it."""
        res = simulate(
            model,
            PPSMC(model, PPSMCGains()),
            reference.head(501),
            np.array(scenario.q0),
            np.zeros(2),
            torque_limit=50.0,
        )
        assert np.abs(res.tau).max() <= 50.0
        assert np.isclose(np.abs(res.tau).max(), 50.0)

    def test_friction_dissipates(self, model):
        """A passive arm with viscous friction loses energy monotonically."""
        plant = FrictionPlant(model, Friction(0.5, 0.0))
        q0 = np.array([0.3, -0.4])

        res = simulate(plant, ConstantTorque([0, 0]), hold(q0), q0, np.zeros(2))
        energy = [
            0.5 * v @ model.mass_matrix(q) @ v
            + pin.computePotentialEnergy(model.model, model.data, q)
            for q, v in zip(res.q, res.v)
        ]
        assert np.all(np.diff(energy) <= 1e-12)
        assert energy[0] - energy[-1] > 0.1

    def test_mismatch_changes_masses_and_payload(self, model):
        """+20 % masses and a 0.5 kg payload at the tip change gravity as the
        closed form says."""
        plant = mismatched_model(model, 1.2, 0.5, "end_effector")
        q = np.array([0.4, -0.8])
        extra = plant.gravity(q) - model.gravity(q)
        g, r1, r2 = 9.81, 0.3, 0.3
        m1, m2 = 1.0, 0.6  # 20 % of 5 kg and 3 kg
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        expected = np.array(
            [
                (m1 + m2 + 0.5) * g * r1 * c1 + (m2 + 0.5) * g * r2 * c12,
                (m2 + 0.5) * g * r2 * c12,
            ]
        )
        np.testing.assert_allclose(extra, expected, atol=1e-10)
        assert model.model.inertias[1].mass == 5.0  # the nominal model is untouched


class TestVariants:
    @pytest.mark.parametrize(
        ("make", "message"),
        [
            (
                lambda: NFTSMCGains(p=3, q=3),
                "NFTSMCGains needs 1 < p/q < 2, got p = 3, q = 3",
            ),
            (
                lambda: NFTSMCGains(p=4),
                "NFTSMCGains.p must be a positive odd integer, got 4",
            ),
            (
                lambda: NFTSMCGains(beta=0),
                "NFTSMCGains.beta must be positive and finite, got 0",
            ),
            (
                lambda: RobustPPSMCGains(eta=-1),
                "RobustPPSMCGains.eta must be positive and finite, got -1",
            ),
            (
                lambda: SMCGains(switching="foo"),
                "SMCGains.switching must be one of sign, sat, tanh, got 'foo'",
            ),
            (
                lambda: SMCGains(switching="sat", phi=0),
                "SMCGains.phi must be positive and finite, got 0",
            ),
        ],
    )
    def test_invalid_gains(self, make, message):
        """Each variant validates its gains with a message naming the field."""
        with pytest.raises(InvalidGains) as info:
            make()
        assert str(info.value) == message

    def test_nftsm_finite_at_zero(self, model):
        """The NFTSM law is finite at e = ė = 0 and for tiny ė (no guard)."""
        ctrl = NFTSMC(model, NFTSMCGains())
        for de in (np.zeros(2), np.array([1e-300, -1e-12])):
            a, s, _ = ctrl.acceleration(0.0, np.zeros(2), de, np.zeros(2))
            assert np.all(np.isfinite(a)) and np.all(np.abs(a) < 10)

    def test_robust_ppsmc_keeps_bound_under_paper_disturbance(
        self, model, reference, scenario
    ):
        """Under the paper disturbance the paper's PPSMC leaves its bound; the
        robust variant stays inside it over the same 2 s."""
        ref = reference.head(2001)
        q0, d = np.array(scenario.q0), paper_disturbance()
        paper = simulate(
            model, PPSMC(model, PPSMCGains()), ref, q0, np.zeros(2), disturbance=d
        )
        robust = simulate(
            model,
            RobustPPSMC(model, RobustPPSMCGains()),
            ref,
            q0,
            np.zeros(2),
            disturbance=d,
        )
        assert paper.diverged and "left its bound" in str(paper.divergence)
        assert not robust.diverged
        assert np.all(np.abs(robust.q - robust.q_d) < robust.bound)


class TestCommands:
    def test_cli_conditions(self, tmp_path):
        """The CLI options reach the run and the JSON."""
        out = tmp_path / "o.json"
        proc = run_example(
            "circle_tracking.py",
            "--ctrl",
            "ppsmc",
            "--duration",
            "2",
            "--disturbance",
            "paper",
            "--no-viewer",
            "--json",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(out.read_text())
        assert doc["scenario"]["conditions"]["disturbance"] == "paper"
        assert doc["results"]["ppsmc"]["diverged"] is True

    def test_cli_bad_mismatch(self):
        """A malformed --mismatch is a one-line error with status 2."""
        proc = run_example("circle_tracking.py", "--mismatch", "heavy", "--no-viewer")
        assert proc.returncode == 2
        assert proc.stderr.strip() == (
            "error: --mismatch heavy: expected 1 or 2 comma-separated numbers"
        )

    def test_study_smoke(self, tmp_path):
        """A short study writes its JSON and Markdown table."""
        proc = run_example(
            "robustness_study.py",
            "--duration",
            "1",
            "--ctrl",
            "smc",
            "rppsmc",
            "--conditions",
            "nominal",
            "disturbance",
            "--out",
            str(tmp_path),
        )
        assert proc.returncode == 0, proc.stderr
        doc = json.loads((tmp_path / "robustness.json").read_text())
        assert set(doc["results"]) == {"nominal", "disturbance"}
        assert doc["results"]["disturbance"]["rppsmc"]["diverged"] is False
        assert (tmp_path / "fig12_joint_errors_disturbed.png").exists()
        assert "| disturbance | rppsmc |" in (tmp_path / "robustness.md").read_text()


def test_paper_disturbance_scaled_for_other_arms():
    """On another arm the paper disturbance is scaled by M_ii ratios, so the
    acceleration it causes matches the 2-DoF case."""
    import dataclasses

    from toolkit.scenario import (
        desired_trajectory,
        initial_state,
        load_robot,
        paper_scenario,
        robot_scenario,
        run_conditions,
    )

    scenario = dataclasses.replace(
        robot_scenario("ur5"), duration=0.1, disturbance="paper"
    )
    model = load_robot(scenario)
    q0, _ = initial_state(model, scenario, desired_trajectory(model, scenario))
    d = run_conditions(model, scenario, q0).disturbance
    paper = paper_scenario()
    paper_model = load_robot(paper)
    m_paper = np.diag(paper_model.mass_matrix(np.array(paper.q0)))
    m_arm = np.diag(model.mass_matrix(q0))
    # At t = 0.5 s the 2-DoF disturbance is (3, 1) N m.
    expected = np.where(np.arange(6) == 0, 3.0 / m_paper[0], 1.0 / m_paper[1]) * m_arm
    np.testing.assert_allclose(d(0.5), expected, rtol=1e-12)
