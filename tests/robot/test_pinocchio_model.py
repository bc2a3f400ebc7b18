import os

import numpy as np
import pinocchio as pin
import pytest

from tests.support import closed_form as cf
from tests.support.doubles import random_states
from toolkit.exceptions import FrameNotFound, URDFLoadError
from toolkit.robot.model import PinocchioModel, RobotModel

EE = "end_effector"


class TestPinocchioModel:
    def test_is_a_robot_model(self, model):
        """The Pinocchio implementation satisfies the RobotModel protocol."""
        assert isinstance(model, RobotModel)
        assert (model.nq, model.nv) == (2, 2)
        assert model.joint_names == ["joint1", "joint2"]

    def test_mass_matrix_matches_lagrangian(self, model, rng):
        """crba equals the closed-form M(q) with d = m2 r2² (eq. 19 fixed)."""
        for q, _, _ in random_states(rng):
            mass = model.mass_matrix(q)
            np.testing.assert_allclose(mass, cf.mass_matrix(q), atol=1e-12)
            np.testing.assert_array_equal(mass, mass.T)
            assert np.all(np.linalg.eigvalsh(mass) > 0)

    def test_printed_mass_matrix_is_wrong(self, model):
        """Eq. (19) as printed (d = 0) is not the arm's inertia and is singular
        near q2 = 0."""
        q = np.array([0.4, -0.7])
        assert abs(model.mass_matrix(q)[1, 1] - cf.printed_mass_matrix(q)[1, 1]) > 0.2
        assert np.linalg.det(cf.printed_mass_matrix(np.array([0.0, 0.0]))) < 0

    def test_nonlinear_effects_match_lagrangian(self, model, rng):
        """nonLinearEffects equals C(q, v) v + G(q) from the Lagrangian."""
        for q, v, _ in random_states(rng):
            expected = cf.coriolis_matrix(q, v) @ v + cf.gravity(q)
            np.testing.assert_allclose(
                model.nonlinear_effects(q, v), expected, atol=1e-12
            )
            np.testing.assert_allclose(model.gravity(q), cf.gravity(q), atol=1e-12)

    def test_printed_coriolis_terms_are_wrong(self, model):
        """Eqs. (16)/(17) and row 2 of eq. (20) do not give C(q, v) v."""
        q, v = np.array([0.3, -0.9]), np.array([1.5, -0.5])
        exact = model.nonlinear_effects(q, v) - model.gravity(q)
        assert np.all(np.abs(cf.printed_coriolis_torques(q, v) - exact) > 0.05)
        printed = cf.printed_coriolis_matrix(q, v) @ v
        assert abs(printed[0] - exact[0]) < 1e-12  # row 1 of eq. (20) is right
        assert abs(printed[1] - exact[1]) > 0.1

    def test_christoffel_coriolis_is_passive(self, rng):
        """Ṁ - 2C is skew-symmetric for the corrected C (eq. 20 fixed)."""
        for q, v, _ in random_states(rng):
            n = cf.mass_matrix_dot(q, v) - 2 * cf.coriolis_matrix(q, v)
            np.testing.assert_allclose(n, -n.T, atol=1e-12)

    def test_forward_dynamics_matches_closed_form(self, model, rng):
        """aba equals M⁻¹ (tau - C v - G) of the closed-form model."""
        for q, v, tau in random_states(rng):
            expected = np.linalg.solve(
                cf.mass_matrix(q), tau - cf.coriolis_matrix(q, v) @ v - cf.gravity(q)
            )
            np.testing.assert_allclose(
                model.forward_dynamics(q, v, tau), expected, atol=1e-10
            )

    def test_inverse_dynamics_is_crba_plus_nle(self, model, rng):
        """rnea(q, v, a) equals M(q) a + C(q, v) v + G(q)."""
        for q, v, a in random_states(rng):
            np.testing.assert_allclose(
                model.inverse_dynamics(q, v, a),
                model.mass_matrix(q) @ a + model.nonlinear_effects(q, v),
                atol=1e-12,
            )

    def test_minverse_cross_check(self, model, rng):
        """inv(crba) equals Pinocchio's computeMinverse."""
        q = rng.uniform(-1, 1, 2)
        minv = pin.computeMinverse(model.model, model.data, q)
        minv = np.triu(minv) + np.triu(minv, 1).T
        np.testing.assert_allclose(
            np.linalg.inv(model.mass_matrix(q)), minv, atol=1e-10
        )

    def test_forward_kinematics_matches_eq3(self, model, rng):
        """The end effector is at eq. (3)'s (X, Y) = world (x, z), y = 0."""
        for q, _, _ in random_states(rng):
            p = model.frame_position(q, EE)
            np.testing.assert_allclose(p[[0, 2]], cf.fk(q), atol=1e-12)
            assert p[1] == pytest.approx(0.0, abs=1e-12)

    def test_paper_initial_position(self, model):
        """q(0) = (π/3, -π/3) puts the end effector at (0.45, 0.26) (§4.1)."""
        p = model.frame_position(np.array([np.pi / 3, -np.pi / 3]), EE)
        np.testing.assert_allclose(p[[0, 2]], [0.45, 0.3 * np.sin(np.pi / 3)])

    def test_jacobian_matches_finite_differences(self, model, rng):
        """The frame Jacobian is the derivative of the frame position."""
        for q, _, _ in random_states(rng, 5):
            jac = model.frame_jacobian(q, EE)
            eps = 1e-6
            fd = np.column_stack(
                [
                    (
                        model.frame_position(q + eps * e, EE)
                        - model.frame_position(q - eps * e, EE)
                    )
                    / (2 * eps)
                    for e in np.eye(2)
                ]
            )
            np.testing.assert_allclose(jac, fd, atol=1e-8)

    def test_jdot_v_matches_finite_differences(self, model, rng):
        """J̇ v is d/dt (J(q(t)) v) along q(t) = q + t v."""
        for q, v, _ in random_states(rng, 5):
            eps = 1e-6
            fd = (
                model.frame_jacobian(q + eps * v, EE) @ v
                - model.frame_jacobian(q - eps * v, EE) @ v
            ) / (2 * eps)
            np.testing.assert_allclose(model.frame_jdot_v(q, v, EE), fd, atol=1e-7)


class TestLoadingErrors:
    def test_missing_file(self, tmp_path):
        """A missing URDF names the path."""
        path = tmp_path / "nope.urdf"
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value) == f"URDF file not found: {path}"

    def test_malformed_file(self, tmp_path):
        """A file that is not URDF gives a URDFLoadError naming the file."""
        path = tmp_path / "bad.urdf"
        path.write_text("<robot name='x'><link name='a'>")
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value).startswith(f"cannot parse URDF {path}:")

    def test_directory(self, tmp_path):
        """A directory is not a URDF file."""
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(tmp_path)
        assert str(info.value) == f"URDF path {tmp_path} is a directory, not a file"

    def test_fifo(self, tmp_path):
        """A FIFO is refused before anything tries to read from it."""
        path = tmp_path / "pipe.urdf"
        os.mkfifo(path)
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value) == f"URDF path {path} is not a regular file"

    def test_negative_mass(self, tmp_path, scenario):
        """A negative link mass is refused, naming the joint and the mass."""
        text = scenario.robot.urdf.read_text().replace(
            '<mass value="3.0"/>', '<mass value="-3.0"/>'
        )
        assert "-3.0" in text
        path = tmp_path / "negative.urdf"
        path.write_text(text)
        with pytest.raises(URDFLoadError) as info:
            PinocchioModel.from_urdf(path)
        assert str(info.value) == (
            "link of joint 'joint2' of negative.urdf has mass -3.0 kg; a mass "
            "must be finite and >= 0"
        )

    def test_unknown_frame_lists_frames(self, model):
        """An unknown frame lists every frame the model has."""
        with pytest.raises(FrameNotFound) as info:
            model.frame_position(np.zeros(2), "tool0")
        assert str(info.value) == (
            "unknown frame 'tool0'; available frames: universe, base_link, joint1, "
            "link1, joint2, link2, end_effector_joint, end_effector"
        )
