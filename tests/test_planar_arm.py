import numpy as np
import pytest
import yourdfpy

from toolkit.exceptions import InvalidParameter
from toolkit.make_urdf import main
from toolkit.planar_arm import planar_arm_urdf, planar_arm_urdf_string
from toolkit.scenario import URDF_DIR

import closed_form as cf

COMMITTED = URDF_DIR / "planar_2dof.urdf"


class TestPlanarArm:
    def test_committed_urdf_is_fresh(self):
        """urdf/planar_2dof.urdf is exactly what the generator writes today."""
        assert COMMITTED.read_text() == planar_arm_urdf_string()

    def test_command_regenerates(self, tmp_path):
        """`python -m toolkit.make_urdf PATH` writes the committed file."""
        out = tmp_path / "arm.urdf"
        main([str(out)])
        assert out.read_text() == COMMITTED.read_text()

    def test_yourdfpy_fk_matches_eq3(self, rng):
        """yourdfpy's own FK of the committed file gives eq. (3) in x-z."""
        robot = yourdfpy.URDF.load(str(COMMITTED), load_meshes=False)
        for _ in range(10):
            q = rng.uniform(-3, 3, 2)
            robot.update_cfg(q)
            p = robot.get_transform("end_effector", "base_link")[:3, 3]
            np.testing.assert_allclose(p[[0, 2]], cf.fk(q), atol=1e-12)
            assert abs(p[1]) < 1e-12

    def test_point_masses(self):
        """Each link carries its Table 1 mass at its tip, with no inertia."""
        robot = planar_arm_urdf().robot
        inertials = [link.inertial for link in robot.links if link.inertial]
        assert [i.mass for i in inertials] == [5.0, 3.0]
        for inertial in inertials:
            np.testing.assert_allclose(inertial.origin[:3, 3], [0.3, 0, 0])
            assert not inertial.inertia.any()

    def test_three_link_arm(self):
        """The generator builds any number of links."""
        robot = planar_arm_urdf([0.2, 0.3, 0.1], [1, 2, 3], name="arm3").robot
        assert [j.type for j in robot.joints] == ["revolute"] * 3 + ["fixed"]

    @pytest.mark.parametrize(
        ("lengths", "masses", "message"),
        [
            (
                [0.3],
                [1.0, 2.0],
                "planar_arm_urdf needs one mass per link, got 1 lengths and 2 masses",
            ),
            (
                [0.3, -0.1],
                [1.0, 2.0],
                "planar_arm_urdf lengths must be positive and finite, got [0.3, -0.1]",
            ),
            (
                [0.3, 0.3],
                [1.0, 0.0],
                "planar_arm_urdf masses must be positive and finite, got [1.0, 0.0]",
            ),
        ],
    )
    def test_invalid_parameters(self, lengths, masses, message):
        """Bad lengths or masses are refused with a message naming them."""
        with pytest.raises(InvalidParameter) as info:
            planar_arm_urdf(lengths, masses)
        assert str(info.value) == message
