import numpy as np
import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.task.paths.circle import Circle
from toolkit.task.timing import Timing


class TestCircle:
    def test_paper_circle(self):
        """The default is eq. (66) in the x-z plane: X = 0.3 + 0.1 cos ωt."""
        circle = Circle()
        t = np.linspace(0, 10, 7)
        p = circle.position(t)
        w = 2 * np.pi * 0.1
        np.testing.assert_allclose(p[:, 0], 0.3 + 0.1 * np.cos(w * t))
        np.testing.assert_allclose(p[:, 2], 0.3 + 0.1 * np.sin(w * t))
        np.testing.assert_allclose(p[:, 1], 0.0)

    def test_derivatives_match_finite_differences(self):
        """Velocity and acceleration are the time derivatives of position."""
        circle = Circle(center=(0.1, 0.2, 0.3), radius=0.2, frequency=0.7, phase=0.4)
        eps = 1e-5
        for t in (0.0, 0.37, 2.1):
            fd_v = (circle.position(t + eps) - circle.position(t - eps)) / (2 * eps)
            fd_a = (circle.velocity(t + eps) - circle.velocity(t - eps)) / (2 * eps)
            np.testing.assert_allclose(circle.velocity(t), fd_v, atol=1e-9)
            np.testing.assert_allclose(circle.acceleration(t), fd_a, atol=1e-8)

    @pytest.mark.parametrize(
        ("kwargs", "message"),
        [
            ({"radius": 0.0}, "Circle.radius must be positive, got 0.0"),
            ({"frequency": -1.0}, "Circle.frequency must be positive, got -1.0"),
            (
                {"center": (0.3, 0.3)},
                "Circle.center must be 3 finite numbers, got [0.3, 0.3]",
            ),
            (
                {"axis_u": (1.0, 1.0, 0.0)},
                "Circle.axis_u and axis_w must be unit vectors",
            ),
            (
                {"axis_w": (1.0, 0.0, 0.0)},
                "Circle.axis_u and axis_w must be orthogonal",
            ),
        ],
    )
    def test_invalid(self, kwargs, message):
        """Invalid circles are refused at construction."""
        with pytest.raises(InvalidParameter) as info:
            Circle(**kwargs)
        assert str(info.value) == message

    def test_frozen_arrays(self):
        """The circle's vectors cannot be changed in place."""
        with pytest.raises(ValueError):
            Circle().center[0] = 1.0


class TestTiming:
    def test_paper_grid(self):
        """The default grid is 10 s at 1 ms: 10001 instants t_k = k Ts."""
        timing = Timing()
        assert timing.steps == 10000
        assert timing.times.shape == (10001,)
        assert timing.times[-1] == pytest.approx(10.0)
        assert Timing(2.0, 0.01).steps == 200

    @pytest.mark.parametrize(
        ("args", "message"),
        [
            ((-1.0,), "duration must be positive and finite, got -1.0"),
            ((1.0, 0.0), "dt must be positive and finite, got 0.0"),
            ((float("inf"),), "duration must be positive and finite, got inf"),
            ((1.0, 1e-3, 0), "substeps must be an integer from 1 to 10000, got 0"),
            (
                (1.0, 0.3),
                "duration 1.0 s is not a whole number of control periods dt = 0.3 s",
            ),
        ],
    )
    def test_invalid(self, args, message):
        """Invalid grids are refused at construction, naming the value."""
        with pytest.raises(InvalidParameter) as info:
            Timing(*args)
        assert str(info.value) == message
