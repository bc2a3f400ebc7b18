"""Cross-engine checks: the MuJoCo model has Pinocchio's dynamics, the loops agree.

MuJoCo is an optional extra; .ci/run installs it and sets SMC_REQUIRE_MUJOCO=1
so that a missing MuJoCo fails these tests instead of skipping them.
"""

import dataclasses
import json
import os
from xml.etree import ElementTree

import numpy as np
import pytest

if not os.environ.get("SMC_REQUIRE_MUJOCO"):
    pytest.importorskip("mujoco")
import mujoco

from tests.support.programs import flat_metrics, run_example
from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.mujoco import BOUND_INERTIA, MuJoCoPlant, dynamics_urdf, mujoco_model
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.sim.disturbances import Sinusoid
from toolkit.sim.plants import PinocchioPlant
from toolkit.sim.simulation import simulate
from toolkit.study.experiment import make_controller, prepare, run
from toolkit.study.metrics import evaluate
from toolkit.study.report import result_entry
from toolkit.study.scenario import paper_scenario, robot_scenario
from toolkit.task.timing import Timing

ROBOTS = ("planar_2dof", "ur5", "panda")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    model = load_robot(resolve_robot(request.param))
    return model, MuJoCoPlant(model)


def relative(actual, expected):
    return np.abs(actual - expected).max() / np.abs(expected).max()


def assert_same_metrics(actual, expected, rtol):
    a, b = flat_metrics(actual), flat_metrics(expected)
    assert a.keys() == b.keys()
    for key in b:
        assert a[key] == pytest.approx(b[key], rel=rtol, abs=1e-300), key


class TestModel:
    def test_dynamics_match_pinocchio(self, robot):
        """M, C q̇ + G and q̈ agree with Pinocchio to 1e-9 relative at random states."""
        model, plant = robot
        rng = np.random.default_rng(7)
        for _ in range(20):
            q = model.integrate(model.neutral(), rng.uniform(-2, 2, model.nv))
            v = rng.uniform(-2, 2, model.nv)
            tau = rng.uniform(-20, 20, model.nv)
            assert relative(plant.mass_matrix(q), model.mass_matrix(q)) < 1e-9
            assert (
                relative(plant.bias_forces(q, v), model.nonlinear_effects(q, v)) < 1e-9
            )
            acc = model.forward_dynamics(q, v, tau)
            assert relative(plant.forward_dynamics(q, v, tau), acc) < 1e-9

    def test_converted_model_has_no_extras(self, robot):
        """No geometry, no damping, armature, friction loss or limits, RK4."""
        model, plant = robot
        mj = plant.mj_model
        assert mj.ngeom == 0
        for name in ("dof_damping", "dof_armature", "dof_frictionloss"):
            assert not getattr(mj, name).any(), name
        assert not mj.jnt_limited.any()
        assert mj.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        assert mj.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        np.testing.assert_array_equal(mj.opt.gravity, model.gravity_vector)

    def test_tool_frame_is_kept_as_a_body(self):
        """fusestatic is off: the tool frame of the fixed joint is a body."""
        plant = MuJoCoPlant(load_robot(resolve_robot("planar_2dof")))
        assert plant.mj_model.body("end_effector").id > 0
        assert plant.mj_model.body("link1").inertia.min() == BOUND_INERTIA

    def test_locked_joints_become_fixed(self):
        """Panda's fingers are locked in Pinocchio, fixed in MuJoCo."""
        source = resolve_robot("panda")
        root = ElementTree.fromstring(dynamics_urdf(source.urdf, source.lock))
        types = {j.get("name"): j.get("type") for j in root.iter("joint")}
        assert {types[name] for name in source.lock} == {"fixed"}
        assert mujoco_model(load_robot(source)).nv == 7

    def test_continuous_joints_round_trip(self):
        """kinova's continuous joints: (cos, sin) in Pinocchio, θ in MuJoCo."""
        model = load_robot(resolve_robot("kinova"))
        plant = MuJoCoPlant(model)
        assert (model.nq, model.nv, plant.mj_model.nq) == (9, 6, 6)
        rng = np.random.default_rng(3)
        q = model.integrate(model.neutral(), rng.uniform(-3, 3, model.nv))
        v = rng.uniform(-1, 1, model.nv)
        plant.reset(q, v)
        q_back, v_back = plant.state()
        np.testing.assert_allclose(q_back, q, atol=1e-15)
        np.testing.assert_array_equal(v_back, v)

    def test_unknown_integrator_is_refused(self, model):
        with pytest.raises(InvalidParameter, match="integrator must be one of"):
            MuJoCoPlant(model, integrator="leapfrog")

    def test_one_run_only(self, model):
        """A batch of one steps like plain vectors; a batch of two is refused
        in one line."""
        plant = MuJoCoPlant(model)
        q0, v0, tau = np.array([0.3, -0.4]), np.array([0.5, 1.0]), np.array([1.0, 2.0])
        plant.reset(q0, v0)
        q1, v1 = plant.step(0.0, tau, 1e-3)
        plant.reset(q0[None], v0[None])
        q2, v2 = plant.step(0.0, tau[None], 1e-3)
        assert q2.shape == v2.shape == (1, 2)
        np.testing.assert_array_equal(q2[0], q1)
        np.testing.assert_array_equal(v2[0], v1)
        with pytest.raises(DimensionMismatch) as info:
            plant.reset(np.stack([q0, q0]), np.stack([v0, v0]))
        assert str(info.value) == (
            "MuJoCoPlant simulates one run, got a batch of 2; use the Pinocchio "
            "plant for batches"
        )


@pytest.fixture(scope="module")
def paper_experiment():
    """The paper scenario, prepared once for the closed-loop comparisons."""
    return prepare(paper_scenario())


class TestClosedLoop:
    @pytest.fixture
    def experiment(self, paper_experiment):
        return paper_experiment

    @pytest.mark.parametrize("name", ["smc", "ftsmc", "ppsmc"])
    def test_planar_metrics_match_the_pinocchio_plant(self, experiment, name):
        """Paper scenario, 10 s: the same metrics to 1e-8 relative."""
        controller = make_controller(experiment, name)
        expected = run(experiment, controller)
        result = simulate(
            MuJoCoPlant(experiment.model),
            controller,
            experiment.reference,
            experiment.q0,
            experiment.v0,
        )
        np.testing.assert_allclose(result.q, expected.result.q, rtol=0, atol=1e-11)
        on_mujoco = run(experiment, controller, plant="mujoco").result
        np.testing.assert_array_equal(on_mujoco.q, result.q)  # the same plant
        metrics = evaluate(result, experiment.model, experiment.scenario.axes)
        assert_same_metrics(
            result_entry(type(expected)(result, metrics)),
            result_entry(expected),
            1e-8,
        )

    def test_substeps_and_disturbance_match(self, experiment):
        """4 substeps and a disturbance held per substep, as PinocchioPlant does."""
        disturbance = Sinusoid(amplitude=(2.0, 1.0), frequency=3.0)
        controller = make_controller(experiment, "smc")
        reference = experiment.reference.head(2001)
        args = (controller, reference, experiment.q0, experiment.v0)
        pinocchio = simulate(PinocchioPlant(experiment.model, 4, disturbance), *args)
        mj = simulate(MuJoCoPlant(experiment.model, 4, disturbance=disturbance), *args)
        np.testing.assert_allclose(mj.q, pinocchio.q, rtol=0, atol=1e-11)

    @pytest.mark.slow
    def test_ur5_metrics_match_the_pinocchio_plant(self):
        """UR5, 3 s, the three controllers: the same metrics to 1e-8 relative."""
        scenario = dataclasses.replace(robot_scenario("ur5"), timing=Timing(3.0))
        experiment = prepare(scenario)
        for name in ("smc", "ftsmc", "ppsmc"):
            controller = make_controller(experiment, name)
            expected = run(experiment, controller)
            result = simulate(
                MuJoCoPlant(experiment.model),
                controller,
                experiment.reference,
                experiment.q0,
                experiment.v0,
            )
            metrics = evaluate(result, experiment.model, scenario.axes)
            assert_same_metrics(
                result_entry(type(expected)(result, metrics)),
                result_entry(expected),
                1e-8,
            )


class TestPlantOption:
    @pytest.mark.slow
    def test_plant_option_matches_the_default_plant(self, tmp_path):
        """circle_tracking.py --ctrl all --plant mujoco gives the default
        plant's JSON to 1e-9 relative, and says which plant it ran."""
        mj, pin = tmp_path / "mj.json", tmp_path / "pin.json"
        for path, extra in ((mj, ("--plant", "mujoco")), (pin, ())):
            done = run_example(
                "circle_tracking.py",
                "--ctrl",
                "all",
                "--no-viewer",
                "--json",
                path,
                *extra,
            )
            assert done.returncode == 0, done.stderr
        a, b = json.loads(mj.read_text()), json.loads(pin.read_text())
        assert a["scenario"].pop("plant") == "mujoco" and "plant" not in b["scenario"]
        assert a["scenario"] == b["scenario"]
        assert a["results"].keys() == b["results"].keys() == {"smc", "ftsmc", "ppsmc"}
        for name in b["results"]:
            assert_same_metrics(a["results"][name], b["results"][name], 1e-9)

    @pytest.mark.parametrize(
        "option", [("--mismatch", "1.2"), ("--set", "scenario.friction_viscous=0.1")]
    )
    def test_what_mujoco_cannot_hold_is_refused_first(self, option, tmp_path):
        """A mismatch or friction on the MuJoCo plant: one line, exit 2, no
        output written (refused before simulating)."""
        out = tmp_path / "out.json"
        done = run_example(
            "circle_tracking.py",
            "--plant",
            "mujoco",
            "--no-viewer",
            "--json",
            out,
            *option,
        )
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr == (
            "error: the mujoco plant is built from the URDF and cannot hold a mass "
            "mismatch or friction; drop them or use the pinocchio plant\n"
        )
        assert not out.exists()

    def test_missing_mujoco_is_refused(self, monkeypatch):
        """Without MuJoCo, prepare(..., plant="mujoco") says how to install it."""
        import importlib.util

        from toolkit.study import experiment as module

        find = importlib.util.find_spec
        monkeypatch.setattr(
            module.importlib.util,
            "find_spec",
            lambda name, *a: None if name == "mujoco" else find(name, *a),
        )
        with pytest.raises(InvalidParameter, match=r'pip install -e "\.\[mujoco\]"'):
            prepare(paper_scenario(), plant="mujoco")

    def test_unknown_plant_is_refused(self):
        with pytest.raises(InvalidParameter) as info:
            prepare(paper_scenario(), plant="bullet")
        assert str(info.value) == "plant must be one of pinocchio, mujoco, got 'bullet'"

    def test_mujoco_example_runs(self):
        """examples/mujoco_plant.py prints the same X RMSE on both plants."""
        done = run_example("mujoco_plant.py", "--ctrl", "smc")
        assert done.returncode == 0, done.stderr
        rmse = [line.split("X RMSE ")[1] for line in done.stdout.splitlines()]
        assert len(rmse) == 2 and rmse[0] == rmse[1]
