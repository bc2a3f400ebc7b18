import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tests.support.doubles import ConstantTorque, hold
from tests.support.programs import run_example
from toolkit.cli.parsing import format_disturbance, parse_disturbance
from toolkit.control import (
    NTSMC,
    PPSMC,
    SMC,
    NTSMCGains,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from toolkit.exceptions import InvalidGains, InvalidParameter
from toolkit.robot.mismatch import mismatched_model
from toolkit.sim.conditions import (
    Conditions,
    LoopConditions,
    loop_conditions,
    plant_conditions,
)
from toolkit.sim.disturbances import PaperDisturbance, resolve_disturbance
from toolkit.sim.friction import Friction
from toolkit.sim.noise import MeasurementNoise
from toolkit.sim.plants import PinocchioPlant
from toolkit.sim.simulation import simulate

ROOT = Path(__file__).resolve().parents[2]


class TestIngredients:
    def test_constant_disturbance_shifts_torque(self, model):
        """Holding a posture, a constant d shifts the settled torque by -d: the
        plant is in static balance, τ + d = G(q), with and without it."""
        q = np.array([1.0, -1.0])
        d = np.array([2.0, -1.0])
        ctrl = SMC(model, SMCGains(switching="sat", phi=0.05))
        plain = simulate(model, ctrl, hold(q, 2.0), q, np.zeros(2))
        pushed = simulate(
            PinocchioPlant(model, disturbance=lambda t: d),
            ctrl,
            hold(q, 2.0),
            q,
            np.zeros(2),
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
        d = PaperDisturbance().for_joints(2)
        np.testing.assert_allclose(d(0.5), [3.0, 1.0])
        np.testing.assert_allclose(d(1.5), [-1.0, -1.0])
        spec = parse_disturbance("paper")
        assert format_disturbance(spec) == "paper"
        np.testing.assert_allclose(resolve_disturbance(spec, 2)(0.25), d(0.25))

    def test_disturbance_specs(self):
        """sin, step and sums parse (and print back); a bad spec names the form
        expected; a spec with the wrong number of joints is refused for the arm."""
        spec = parse_disturbance("sin:2,1/0.5/1,0+step:1/0.5")
        text = format_disturbance(spec)
        assert text == "sin:2,1/0.5/1,0/0+step:1/0.5"
        assert format_disturbance(parse_disturbance(text)) == text
        d = resolve_disturbance(spec, 2)
        np.testing.assert_allclose(d(0.5), [3.0, 1.0])
        np.testing.assert_allclose(d(1.5), [-1.0 + 0.5, -1.0 + 0.5])
        assert parse_disturbance("none") is None
        with pytest.raises(InvalidParameter) as info:
            parse_disturbance("sin:1")
        assert str(info.value) == (
            "bad disturbance term 'sin:1': use none, paper, "
            "sin:A/F[/OFFSET[/PHASE]] or step:TIME/VALUE (each field 1 or nv "
            "comma-separated finite numbers), joined by +"
        )
        with pytest.raises(InvalidParameter) as info:
            resolve_disturbance(parse_disturbance("sin:1,2,3/1"), 2)
        assert str(info.value) == (
            "disturbance amplitude has 3 values for a 2-joint arm; give 1 or 2"
        )

    def test_noise_reproducible(self, model):
        """The same seed gives the same run; another seed another one."""
        q = np.array([1.0, -1.0])
        ctrl = SMC(model, SMCGains())

        def go(seed):
            noise = MeasurementNoise(1e-3, 1e-2, seed)
            loop = LoopConditions(noise=noise)
            return simulate(model, ctrl, hold(q, 0.3), q, np.zeros(2), loop).tau

        np.testing.assert_array_equal(go(3), go(3))
        assert np.abs(go(3) - go(4)).max() > 1e-3

    def test_saturation_never_exceeded(self, model, reference, q0):
        """With a 50 N m limit, no applied torque exceeds it."""
        res = simulate(
            model,
            PPSMC(model, PPSMCGains()),
            reference.head(501),
            q0,
            np.zeros(2),
            LoopConditions(torque_limit=50.0),
        )
        assert np.abs(res.tau).max() <= 50.0
        assert np.isclose(np.abs(res.tau).max(), 50.0)

    def test_friction_dissipates(self, model):
        """A passive arm with viscous friction loses energy monotonically."""
        friction = Friction(0.5, 0.0)
        q0 = np.array([0.3, -0.4])
        res = simulate(
            PinocchioPlant(model, friction=friction),
            ConstantTorque(model, [0, 0]),
            hold(q0),
            q0,
            np.zeros(2),
        )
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

    def test_plant_conditions(self, model):
        """Conditions become the plant's (model, disturbance, friction) and
        the loop's (noise, limits); the nominal conditions change nothing."""
        nominal = plant_conditions(model, Conditions(), "end_effector")
        assert nominal.model is model and not nominal.mismatched
        assert nominal.disturbance is None and nominal.friction is None
        assert loop_conditions(model, Conditions()) == LoopConditions()
        cond = Conditions(
            disturbance=PaperDisturbance(),
            mass_scale=1.2,
            noise_q=1e-4,
            seed=3,
            torque_limit=(50.0, 40.0),
            friction_viscous=0.5,
        )
        pc = plant_conditions(model, cond, "end_effector")
        assert pc.model is not model and pc.mismatched
        assert pc.model.model.inertias[1].mass == pytest.approx(6.0)
        np.testing.assert_allclose(pc.disturbance(0.5), [3.0, 1.0])
        lc = loop_conditions(model, cond)
        assert lc.torque_limit.tolist() == [50.0, 40.0]
        assert lc.noise == MeasurementNoise(1e-4, 0.0, 3)
        np.testing.assert_allclose(pc.friction.torque(np.array([2.0, -1.0])), [1, -0.5])

    def test_friction_torque(self):
        """τ_f = b q̇ + f_c sign(q̇), opposing motion."""
        f = Friction(0.5, (1.0, 2.0))
        np.testing.assert_allclose(f.torque(np.array([2.0, -1.0])), [2.0, -2.5])
        with pytest.raises(InvalidParameter) as info:
            Friction(-1.0)
        assert str(info.value) == "Friction.viscous must be finite and >= 0, got [-1.0]"


class TestVariants:
    @pytest.mark.parametrize(
        ("make", "message"),
        [
            (
                lambda: NTSMCGains(p=3, q=3),
                "NTSMCGains needs 1 < p/q < 2, got p = 3, q = 3",
            ),
            (
                lambda: NTSMCGains(p=4),
                "NTSMCGains.p must be a positive odd integer, got 4",
            ),
            (
                lambda: NTSMCGains(beta=0),
                "NTSMCGains.beta must be positive and finite, got [0.0]",
            ),
            (
                lambda: RobustPPSMCGains(eta=-1),
                "RobustPPSMCGains.eta must be positive and finite, got [-1.0]",
            ),
            (
                lambda: SMCGains(switching="foo"),
                "SMCGains.switching must be one of sign, sat, tanh, got 'foo'",
            ),
            (
                lambda: SMCGains(switching="sat", phi=0),
                "SMCGains.phi must be positive and finite, got [0.0]",
            ),
        ],
    )
    def test_invalid_gains(self, make, message):
        """Each variant validates its gains with a message naming the field."""
        with pytest.raises(InvalidGains) as info:
            make()
        assert str(info.value) == message

    def test_nftsm_finite_at_zero(self, model):
        """The NTSMC law is finite at e = ė = 0 and for tiny ė (no guard)."""
        ctrl = NTSMC(model, NTSMCGains())
        for de in (np.zeros(2), np.array([1e-300, -1e-12])):
            a, s, _ = ctrl.acceleration(0.0, np.zeros(2), de, np.zeros(2))
            assert np.all(np.isfinite(a)) and np.all(np.abs(a) < 10)

    def test_robust_ppsmc_keeps_bound_under_paper_disturbance(
        self, model, reference, q0
    ):
        """Under the paper disturbance the paper's PPSMC leaves its bound; the
        robust variant stays inside it over the same 2 s."""
        ref = reference.head(2001)
        d = PaperDisturbance().for_joints(2)
        plant = PinocchioPlant(model, disturbance=d)
        paper = simulate(plant, PPSMC(model, PPSMCGains()), ref, q0, np.zeros(2))
        robust = simulate(
            PinocchioPlant(model, disturbance=d),
            RobustPPSMC(model, RobustPPSMCGains()),
            ref,
            q0,
            np.zeros(2),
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
            "error: --mismatch heavy: expected 1 or 2 comma-separated finite numbers"
        )

    @pytest.mark.slow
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


def test_study_runs_every_pair(tmp_path):
    """study() runs each controller under each condition once; the paper's
    PPSMC leaves its bound under the disturbance, the robust one does not."""
    from toolkit.figures.robustness import save_robustness_figures
    from toolkit.study.robustness import markdown_table, study, switching_table

    result = study(
        ["smc", "rppsmc"], ["nominal", "disturbance"], duration=1.0, switching=False
    )
    assert list(result.runs) == ["nominal", "disturbance"]
    assert all(list(by) == ["smc", "rppsmc"] for by in result.runs.values())
    assert result.scenario.timing.duration == 1.0
    assert result.switching == {}
    robust = result.runs["disturbance"]["rppsmc"]
    assert not robust.result.diverged
    assert np.all(np.abs(robust.result.q - robust.result.q_d) < robust.result.bound)
    table = markdown_table(result)
    assert "| disturbance | rppsmc |" in table and "| nominal | smc |" in table
    assert switching_table(result).count("\n") == 1  # header only
    paths = save_robustness_figures(result, tmp_path)
    assert (tmp_path / "fig12_joint_errors_disturbed.png") in paths
    assert all(p.exists() for p in paths)


def test_paper_disturbance_scaled_for_other_arms():
    """On another arm the paper disturbance is scaled by M_ii ratios, so the
    acceleration it causes matches the 2-DoF case."""
    import dataclasses

    from toolkit.robot.source import load_robot
    from toolkit.study.experiment import prepare
    from toolkit.study.scenario import paper_scenario, robot_scenario
    from toolkit.task.timing import Timing

    scenario = dataclasses.replace(
        robot_scenario("ur5"),
        timing=Timing(0.1),
        conditions=Conditions(disturbance=PaperDisturbance()),
    )
    experiment = prepare(scenario)
    model, q0 = experiment.model, experiment.q0
    d = experiment.plant_conditions.disturbance
    paper = paper_scenario()
    paper_model = load_robot(paper.robot)
    m_paper = np.diag(paper_model.mass_matrix(np.array(paper.start.q0)))
    m_arm = np.diag(model.mass_matrix(q0))
    # At t = 0.5 s the 2-DoF disturbance is (3, 1) N m.
    expected = np.where(np.arange(6) == 0, 3.0 / m_paper[0], 1.0 / m_paper[1]) * m_arm
    np.testing.assert_allclose(d(0.5), expected, rtol=1e-12)
