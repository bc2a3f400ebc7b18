"""The API validates at its boundary (issue #19) and has one clock (#22 item 1).

Controllers, plants and the start-posture search refuse bad input with the
toolkit's own exceptions, naming the argument; each test here fails on the
code before the checks (NaN torque, a BoundViolation for a wrong length, a
scalar torque broadcast, MuJoCo resetting the arm, a LinAlgError).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from toolkit.control import PPSMC, SMC
from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.sim import PinocchioPlant, simulate
from toolkit.sim.plants import Plant

CHECKOUT = Path(__file__).resolve().parents[2]
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None

Q_D = np.array([0.4, -0.6])
ZERO = np.zeros(2)


def plants(model):
    """The plants of one run that the toolkit ships (MuJoCo if installed)."""
    out = [PinocchioPlant(model)]
    if HAS_MUJOCO:
        from toolkit.mujoco import MuJoCoPlant

        out.append(MuJoCoPlant(model))
    return out


class TestControllerBoundary:
    @pytest.mark.parametrize("law", [SMC, PPSMC])
    @pytest.mark.parametrize("which", [1, 2])
    @pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
    def test_non_finite_state_is_refused_naming_it(self, model, law, which, value):
        """NaN/inf q or v: InvalidParameter naming the argument, not NaN torque."""
        args = [0.1, Q_D + 0.001, ZERO.copy(), Q_D, ZERO, ZERO]
        args[which] = args[which].copy()
        args[which][1] = value
        name = "q" if which == 1 else "v"
        with pytest.raises(InvalidParameter, match=rf"^{name} is not finite") as err:
            law(model).compute(*args)
        assert err.value.fix[0] == name

    @pytest.mark.parametrize("which", range(1, 6))
    @pytest.mark.parametrize("size", [0, 1, 3])
    def test_wrong_length_is_a_dimension_mismatch(self, model, which, size):
        """A wrong length is DimensionMismatch, not a BoundViolation."""
        args = [0.1, Q_D + 0.001, ZERO, Q_D, ZERO, ZERO]
        args[which] = np.zeros(size)
        name = ("q", "v", "q_d", "v_d", "a_d")[which - 1]
        with pytest.raises(DimensionMismatch, match=rf"^{name} has shape"):
            PPSMC(model).compute(*args)

    def test_lists_are_accepted_as_arrays(self, model):
        """Lists are converted: the same torque as arrays."""
        ctrl = PPSMC(model)
        arrays = ctrl.compute(0.2, Q_D + 0.001, ZERO, Q_D, ZERO, ZERO)
        lists = ctrl.compute(
            0.2, (Q_D + 0.001).tolist(), [0, 0], Q_D.tolist(), [0, 0], [0, 0]
        )
        np.testing.assert_array_equal(lists.tau, arrays.tau)

    def test_junk_is_refused_in_one_line(self, model):
        """Text instead of numbers is an InvalidParameter naming the argument."""
        with pytest.raises(InvalidParameter, match="^v must be an array of numbers"):
            SMC(model).compute(0.0, Q_D, ["a", "b"], Q_D, ZERO, ZERO)

    @pytest.mark.parametrize("t", [np.nan, np.inf, "0.1"])
    def test_time_must_be_a_finite_number(self, model, t):
        with pytest.raises(InvalidParameter, match="^t must be a finite time"):
            SMC(model).compute(t, Q_D, ZERO, Q_D, ZERO, ZERO)

    def test_batched_controller_skips_the_checks(self, model):
        """The simulator validated a batch's states: no per-step check."""
        batch = SMC.batched(model, [SMC.gains_type()] * 2)
        q = np.tile(Q_D, (2, 1))
        q[1, 0] = np.nan  # a run that went bad: NaN row, no exception
        out = batch.compute(
            0.0, q, np.zeros((2, 2)), q, np.zeros((2, 2)), np.zeros((2, 2))
        )
        assert np.isnan(out.tau[1]).all() and np.isfinite(out.tau[0]).all()


class TestClock:
    """One clock: start(t0) is the law's origin; bound, precompute, errors and
    compute's argument are all the loop's time."""

    def test_compute_before_start_is_refused(self, model):
        """Was 9e4 N m at t = -0.1; now the toolkit's error naming t0."""
        ctrl = PPSMC(model)
        with pytest.raises(
            InvalidParameter,
            match=r"t = -0\.1 s is before the controller's start t0 = 0 s",
        ):
            ctrl.compute(-0.1, Q_D + 0.001, ZERO, Q_D, ZERO, ZERO)

    def test_compute_before_a_later_start_is_refused(self, model):
        """Was 2e22 N m after start(5) at t = 0."""
        ctrl = PPSMC(model)
        ctrl.start(5.0)
        with pytest.raises(
            InvalidParameter, match="before the controller's start t0 = 5 s"
        ) as err:
            ctrl.compute(0.0, Q_D + 0.001, ZERO, Q_D, ZERO, ZERO)
        assert err.value.fix == ("t0", "0")
        ctrl.compute(5.0, Q_D + 0.001, ZERO, Q_D, ZERO, ZERO)  # at t0: fine

    def test_bound_reads_the_loops_time(self, model):
        """bound(t) after start(t0) is a fresh law's bound at t - t0."""
        fresh, started = PPSMC(model), PPSMC(model)
        started.start(2.0)
        np.testing.assert_allclose(started.bound(2.5), fresh.bound(0.5), rtol=1e-12)
        np.testing.assert_allclose(started.bound(2.0), 0.8 * 0.3 * np.ones(2))
        with pytest.raises(InvalidParameter, match="before the controller's start"):
            started.bound(1.0)

    def test_precompute_before_start_is_refused(self, model):
        started = PPSMC(model)
        started.start(1.0)
        with pytest.raises(InvalidParameter, match=r"t = 0\.5 s is before"):
            started.precompute(np.array([0.5, 1.0, 1.5]))

    def test_simulate_starts_the_clock_at_the_reference(self, model, reference, q0):
        """A controller restarted elsewhere gives the fresh controller's run."""
        ref = reference.head(200)
        fresh = simulate(model, PPSMC(model), ref, q0, np.zeros(2))
        moved = PPSMC(model)
        moved.start(5.0)
        again = simulate(model, moved, ref, q0, np.zeros(2))
        assert again.divergence is None and moved.t0 == float(ref.t[0])
        np.testing.assert_array_equal(again.tau, fresh.tau)

    def test_simulate_of_a_shifted_reference_starts_there(self, model, reference, q0):
        """A reference that starts at 3 s: the law starts at ψ0 at 3 s."""
        ref = reference.head(200)
        shifted = dataclasses.replace(ref, t=ref.t + 3.0)
        fresh = simulate(model, PPSMC(model), ref, q0, np.zeros(2))
        late = simulate(model, PPSMC(model), shifted, q0, np.zeros(2))
        np.testing.assert_allclose(late.tau, fresh.tau, rtol=1e-9, atol=1e-9)


class TestPlantBoundary:
    def test_scalar_torque_is_refused(self, model):
        for plant in plants(model):
            plant.reset(Q_D, ZERO)
            with pytest.raises(DimensionMismatch, match=r"^tau has shape \(\)"):
                plant.step(0.0, np.float64(1.0), 1e-3)

    @pytest.mark.parametrize("value", [np.nan, np.inf])
    def test_non_finite_torque_is_refused(self, model, value, capfd):
        """MuJoCo used to reset the arm to zero and warn on stdout."""
        for plant in plants(model):
            plant.reset(Q_D, ZERO)
            with pytest.raises(InvalidParameter, match="^tau is not finite"):
                plant.step(0.0, np.array([0.0, value]), 1e-3)
            q, _ = plant.step(0.0, ZERO, 1e-3)  # the state was kept
            assert abs(q[0] - Q_D[0]) < 1e-3
        assert capfd.readouterr().out == ""

    @pytest.mark.parametrize("dt", [0.0, -1e-3, np.nan, np.inf])
    def test_bad_period_is_refused(self, model, dt):
        for plant in plants(model):
            plant.reset(Q_D, ZERO)
            with pytest.raises(InvalidParameter, match="dt must be a finite time > 0"):
                plant.step(0.0, ZERO, dt)

    @pytest.mark.parametrize(
        "q, v",
        [(np.zeros(3), ZERO), (Q_D, np.zeros(1)), (np.zeros((2, 2)), np.zeros((2, 2)))],
    )
    def test_reset_of_the_wrong_length_is_refused(self, model, q, v):
        for plant in plants(model):
            with pytest.raises(DimensionMismatch):
                plant.reset(q, v)

    def test_reset_with_nan_is_refused(self, model):
        for plant in plants(model):
            with pytest.raises(InvalidParameter, match="q is not finite"):
                plant.reset(np.array([np.nan, 0.0]), ZERO)

    def test_lists_are_taken(self, model):
        for plant in plants(model):
            plant.reset(Q_D.tolist(), [0.0, 0.0])
            q, v = plant.step(0.0, [0.0, 0.0], 1e-3)
            assert q.shape == (2,) and v.shape == (2,)

    def test_step_is_the_checks_then_step_unchecked(self, model):
        """step and step_unchecked of every plant give the same state for a good
        torque."""
        tau = np.array([0.3, -0.2])
        for plant in plants(model):
            assert isinstance(plant, Plant)
            plant.reset(Q_D, ZERO)
            stepped = plant.step(0.0, tau, 1e-3)
            plant.reset(Q_D, ZERO)
            unchecked = plant.step_unchecked(0.0, tau, 1e-3)
            for a, b in zip(stepped, unchecked):
                np.testing.assert_array_equal(a, b)


class TestLoopTorqueShape:
    """The loop calls the plant's step_unchecked: it checks the law's torque."""

    class ScalarLaw(SMC):
        def compute_unchecked(self, t, q, v, q_d, v_d, a_d, terms=None):
            out = super().compute_unchecked(t, q, v, q_d, v_d, a_d, terms)
            return out._replace(tau=out.tau[:1])

    def test_a_law_of_the_wrong_torque_shape_is_refused(self, model, reference, q0):
        with pytest.raises(DimensionMismatch, match=r"ScalarLaw returned a torque"):
            simulate(model, self.ScalarLaw(model), reference.head(20), q0, ZERO)


def link(name: str) -> str:
    return (
        f'<link name="{name}"><inertial><mass value="1"/><origin xyz="0.25 0 0"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
        "</inertial></link>"
    )


def revolute(name: str, parent: str, child: str, x: float, mimic: bool) -> str:
    tag = '<mimic joint="j1" multiplier="1"/>' if mimic else ""
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="0 0 1"/>'
        f'<limit lower="-3" upper="3" effort="50" velocity="5"/>{tag}</joint>'
    )


def small_urdf(path: Path, mimic: bool) -> Path:
    """An arm of one moving joint, or of two whose second mimics the first."""
    parts = [
        link("base"),
        link("l1"),
        link("tip"),
        revolute("j1", "base", "l1", 0.0, False),
    ]
    last = "l1"
    if mimic:
        parts += [link("l2"), revolute("j2", "l1", "l2", 0.5, True)]
        last = "l2"
    parts.append(
        f'<joint name="f" type="fixed"><parent link="{last}"/><child link="tip"/>'
        '<origin xyz="0.5 0 0"/></joint>'
    )
    path.write_text(f'<robot name="{path.stem}">' + "".join(parts) + "</robot>")
    return path


class TestOneJointArms:
    @pytest.mark.parametrize("mimic", [False, True])
    def test_start_posture_search_works(self, tmp_path, mimic):
        """The (6, 1) Jacobian of one joint came back as a vector: LinAlgError."""
        from toolkit.robot.model import PinocchioModel
        from toolkit.robot.posture import start_posture
        from toolkit.robot.source import mimic_joints

        urdf = small_urdf(tmp_path / "arm.urdf", mimic)
        model = PinocchioModel.from_urdf(urdf, (), mimic_joints(urdf))
        assert model.nv == 1
        assert model.frame_jacobian(model.neutral(), "tip").shape == (3, 1)
        q = start_posture(model, "tip", [None])
        assert q.shape == (1,)

    @pytest.mark.parametrize("mimic", [False, True])
    def test_circle_tracking_says_one_line(self, tmp_path, mimic):
        urdf = small_urdf(tmp_path / "arm.urdf", mimic)
        done = subprocess.run(
            [
                sys.executable,
                str(CHECKOUT / "examples/circle_tracking.py"),
                "--robot",
                str(urdf),
                "--no-viewer",
                "--duration",
                "0.1",
            ],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=300,
            env={**os.environ, "PYTHONPATH": str(CHECKOUT)},
        )
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "1 moving joint" in lines[0], done.stderr
