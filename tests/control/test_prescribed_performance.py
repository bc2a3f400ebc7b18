import numpy as np

import toolkit.control.prescribed_performance as pp

PSI0, PSI_INF, MU, DELTA = 0.5, 0.2, 1.5, 0.8
H = 1e-5


def error(t):
    """A smooth error path inside ±δψ(t) (|e| <= 0.15 < 0.16)."""
    return 0.1 * np.sin(3 * t) + 0.05, 0.3 * np.cos(3 * t), -0.9 * np.sin(3 * t)


def envelope(t):
    return pp.performance_envelope(t, PSI0, PSI_INF, MU)


def z_of_t(t):
    return pp.transform_error(error(t)[0], envelope(t).psi, DELTA)


def r_of_t(t):
    return pp.transform_gain(error(t)[0], envelope(t).psi, DELTA)


def printed_theta2(e, de, psi, dpsi, ddpsi):
    """Eq. (52) as printed."""
    return -e * dpsi / psi - e * ddpsi / psi**2 + e * dpsi**2 / psi**3


def printed_r_dot(e, de, psi, dpsi, ddpsi, delta):
    """Eq. (52) as printed."""
    v = e / psi
    return -dpsi / (2 * psi**2) * (1 / (v + delta) - 1 / (v - delta)) - (
        e * dpsi - e * ddpsi
    ) / (2 * psi**3) * (1 / (v + delta) ** 2 - 1 / (v - delta) ** 2)


TIMES = np.linspace(0.0, 3.0, 13)


class TestPrescribedPerformance:
    def test_envelope_derivatives(self):
        """ψ̇ and ψ̈ are the time derivatives of ψ (eq. 47)."""
        for t in TIMES:
            env = envelope(t)
            fd1 = (envelope(t + H).psi - envelope(t - H).psi) / (2 * H)
            fd2 = (envelope(t + H).dpsi - envelope(t - H).dpsi) / (2 * H)
            assert abs(env.dpsi - fd1) < 1e-8
            assert abs(env.ddpsi - fd2) < 1e-7
        assert envelope(0.0).psi == PSI0

    def test_transform_is_eq51(self):
        """artanh(ν/δ) equals ½ ln((ν + δ)/(δ - ν)) of eq. (51)."""
        nu = np.linspace(-0.79, 0.79, 41)
        z = pp.transform_error(nu, 1.0, DELTA)
        np.testing.assert_allclose(z, 0.5 * np.log((nu + DELTA) / (DELTA - nu)))

    def test_transform_odd_and_increasing(self):
        """z(e) is odd and strictly increasing inside the bound."""
        e = np.linspace(-0.399, 0.399, 201)
        z = pp.transform_error(e, 0.5, DELTA)
        np.testing.assert_allclose(z, -z[::-1], atol=1e-12)
        assert np.all(np.diff(z) > 0)

    def test_gain_is_partial_derivative_and_paper_form(self):
        """r = ∂z/∂e at fixed ψ, equal to the paper's r (eq. 52)."""
        e, psi = np.linspace(-0.3, 0.3, 7), 0.45
        fd = (
            pp.transform_error(e + H, psi, DELTA)
            - pp.transform_error(e - H, psi, DELTA)
        ) / (2 * H)
        r = pp.transform_gain(e, psi, DELTA)
        np.testing.assert_allclose(r, fd, rtol=1e-7)
        v = e / psi
        np.testing.assert_allclose(
            r, (1 / (2 * psi)) * (1 / (v + DELTA) - 1 / (v - DELTA)), rtol=1e-12
        )

    def test_first_derivative(self):
        """ż = r ϑ1 along e(t), ψ(t) (eq. 52, first line)."""
        for t in TIMES:
            e, de, _ = error(t)
            env = envelope(t)
            fd = (z_of_t(t + H) - z_of_t(t - H)) / (2 * H)
            exact = pp.transform_gain(e, env.psi, DELTA) * pp.theta1(
                e, de, env.psi, env.dpsi
            )
            assert abs(exact - fd) < 1e-7

    def test_gain_rate(self):
        """The corrected ṙ is the time derivative of r; the printed one is not."""
        worst_printed = 0.0
        for t in TIMES:
            e, de, _ = error(t)
            env = envelope(t)
            fd = (r_of_t(t + H) - r_of_t(t - H)) / (2 * H)
            exact = pp.transform_gain_rate(e, de, env.psi, env.dpsi, DELTA)
            assert abs(exact - fd) < 1e-6 * max(1.0, abs(fd))
            printed = printed_r_dot(e, de, env.psi, env.dpsi, env.ddpsi, DELTA)
            worst_printed = max(worst_printed, abs(printed - fd))
        assert worst_printed > 1.0

    def test_second_derivative(self):
        """z̈ = ṙ ϑ1 + r (ë + ϑ2) with the corrected ϑ2; the printed ϑ2 fails."""
        worst_printed = 0.0
        for t in TIMES:
            e, de, dde = error(t)
            env = envelope(t)
            fd = (z_of_t(t + H) - 2 * z_of_t(t) + z_of_t(t - H)) / H**2
            th1 = pp.theta1(e, de, env.psi, env.dpsi)
            r = pp.transform_gain(e, env.psi, DELTA)
            dr = pp.transform_gain_rate(e, de, env.psi, env.dpsi, DELTA)
            th2 = pp.theta2(e, de, env.psi, env.dpsi, env.ddpsi)
            assert abs(dr * th1 + r * (dde + th2) - fd) < 1e-3
            bad = printed_theta2(e, de, env.psi, env.dpsi, env.ddpsi)
            worst_printed = max(worst_printed, abs(dr * th1 + r * (dde + bad) - fd))
        assert worst_printed > 0.1  # a hundred times the tolerance
