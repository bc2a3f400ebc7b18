from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from tests.support import closed_form as cf
from toolkit.exceptions import InvalidParameter
from toolkit.robot.make_urdf import main
from toolkit.robot.planar_arm import paper_urdf, planar_arm_urdf, planar_arm_urdf_string

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "urdf" / "planar_2dof.urdf"
PACKAGED = ROOT / "toolkit" / "robot" / "urdf" / "planar_2dof.urdf"


class TestPlanarArm:
    @pytest.mark.parametrize(
        "committed", [COMMITTED, PACKAGED], ids=["urdf", "package"]
    )
    def test_committed_urdf_is_fresh(self, committed):
        """Both committed copies are byte-equal to what the generator writes today."""
        assert committed.read_bytes() == planar_arm_urdf_string().encode()

    def test_paper_urdf_is_the_packaged_file(self):
        """paper_urdf() is the copy shipped inside the package."""
        assert paper_urdf().resolve() == PACKAGED.resolve()

    def test_command_regenerates(self, tmp_path):
        """`python -m toolkit.robot.make_urdf PATH...` writes the committed file
        to every path given."""
        outs = [tmp_path / "arm.urdf", tmp_path / "copy" / "arm.urdf"]
        outs[1].parent.mkdir()
        main([str(p) for p in outs])
        for out in outs:
            assert out.read_bytes() == COMMITTED.read_bytes()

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
