import numpy as np
from scipy.integrate import solve_ivp

from toolkit.control.sliding_surfaces import (
    fast_terminal_reaching_time,
    fast_terminal_surface,
    odd_power,
    odd_power_slope,
)

P = 5 / 7


class TestSlidingSurfaces:
    def test_odd_power_is_real_odd_root(self):
        """sig(e)^(a/b) is real and odd: (-8)^(1/3) = -2."""
        assert odd_power(np.array([-8.0]), 1 / 3)[0] == -2.0
        e = np.linspace(-2, 2, 41)
        np.testing.assert_allclose(odd_power(e, P), -odd_power(-e, P))
        assert np.all(np.isfinite(odd_power(e, P)))

    def test_slope_is_derivative_away_from_zero(self):
        """odd_power_slope is d/de of odd_power where |e| > guard."""
        e = np.array([-0.7, -1e-3, 2e-3, 0.4])
        h = 1e-8
        fd = (odd_power(e + h, P) - odd_power(e - h, P)) / (2 * h)
        np.testing.assert_allclose(odd_power_slope(e, P, 1e-6), fd, rtol=1e-5)

    def test_slope_is_capped_by_guard(self):
        """At e = 0 the slope is p ε^(p-1), finite, instead of infinite."""
        slope = odd_power_slope(np.array([0.0, 1e-9]), P, 1e-6)
        np.testing.assert_allclose(slope, P * 1e-6 ** (P - 1))

    def test_surface_value(self):
        """s = ė + α e + β sig(e)^(a/b) (eq. 36)."""
        s = fast_terminal_surface(np.array([-0.5]), np.array([0.2]), 10.0, 3.0, P)
        assert s[0] == 0.2 - 5.0 - 3.0 * 0.5**P

    def test_reaching_time_from_the_origin_is_zero(self):
        """From e0 = 0 the reaching time is 0, for any α, β > 0."""
        for alpha, beta in ((10.0, 3.0), (0.5, 0.2)):
            assert fast_terminal_reaching_time(0.0, alpha, beta, P) == 0.0

    def test_reaching_time(self):
        """On s = 0, e reaches 0 at the corrected eq. (37) time."""
        alpha, beta, e0 = 10.0, 3.0, 0.18
        expected = fast_terminal_reaching_time(e0, alpha, beta, P)

        def rhs(t, e):
            return -alpha * e - beta * odd_power(e, P)

        def hit(t, e):
            return e[0] - 1e-12

        hit.terminal = True
        sol = solve_ivp(rhs, (0, 5), [e0], events=hit, rtol=1e-12, atol=1e-14)
        # time from e0 down to 1e-12 = t_s(e0) - t_s(1e-12)
        tail = fast_terminal_reaching_time(1e-12, alpha, beta, P)
        assert abs(sol.t_events[0][0] - (expected - tail)) < 1e-6
        printed = 7 / (alpha * 2) * np.log((alpha * e0 ** ((5 - 7) / 7) + beta) / beta)
        assert abs(printed - expected) > 0.1
