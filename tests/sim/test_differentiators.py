"""Velocity estimators: Levant's differentiator and the filtered difference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.sim.differentiators import FilteredDifference, LevantDifferentiator


def run(estimator, samples, v0=None):
    estimator.reset(samples[0], v0)
    return np.array([estimator.update(x) for x in samples])


def polynomial(coefficients, dt, duration=3.0):
    """Samples of f and f' of a polynomial (lowest degree first)."""
    t = np.arange(0.0, duration, dt)
    c = np.array(coefficients[::-1])
    return t, np.polyval(c, t), np.polyval(np.polyder(c), t)


class TestLevant:
    @pytest.mark.parametrize(
        "order,coefficients,lipschitz",
        [
            (1, [0.3, -0.7], 1.0),
            (1, [0.3, -0.7, 0.4], 1.0),
            (2, [0.3, -0.7, 0.4], 10.0),
        ],
    )
    def test_exact_on_polynomials(self, order, coefficients, lipschitz):
        """After convergence on a polynomial of degree <= n (plus L >= |f^(n+1)|),
        the velocity error is within 4 L τ^n and shrinks as τ^n (the discrete
        form's exactness)."""
        errors = []
        for dt in (1e-3, 5e-4):
            t, f, df = polynomial(coefficients, dt)
            v = run(LevantDifferentiator(dt, lipschitz, order), f)
            errors.append(np.abs(v - df)[t > 2.0].max())
            assert errors[-1] < 4.0 * lipschitz * dt**order
        assert errors[0] / errors[1] > 0.9 * 2**order

    @pytest.mark.parametrize("order,tol", [(1, 0.02), (2, 0.005)])
    def test_converges_on_a_sinusoid(self, order, tol):
        """0.5 sin(π t) from a wrong start: within tol [rad/s] after 1 s."""
        dt, amplitude, omega = 1e-3, 0.5, math.pi
        t = np.arange(0.0, 3.0, dt)
        lipschitz = 1.5 * amplitude * omega ** (order + 1)
        v = run(
            LevantDifferentiator(dt, lipschitz, order), amplitude * np.sin(omega * t)
        )
        error = np.abs(v - amplitude * omega * np.cos(omega * t))
        assert error[:10].max() > 0.5  # it started 1.57 rad/s off
        assert error[t > 1.0].max() < tol

    def test_second_order_estimates_acceleration(self):
        """z_2 of the second-order form is within 5 % of max|f''| after 2 s."""
        dt, omega = 1e-3, math.pi
        t = np.arange(0.0, 3.0, dt)
        estimator = LevantDifferentiator(dt, 1.5 * omega**3, order=2)
        estimator.reset(0.0)
        accelerations = []
        for x in np.sin(omega * t):
            estimator.update(x)
            accelerations.append(estimator.estimates[2])
        # z after the update is the estimate at the next instant.
        error = np.abs(np.array(accelerations) + omega**2 * np.sin(omega * (t + dt)))
        assert error[t > 2.0].max() < 0.05 * omega**2

    def test_attenuates_noise_against_plain_difference(self):
        """With 1e-4 rad of noise, the rms error is 5x below the plain difference."""
        dt, omega = 1e-3, math.pi
        t = np.arange(0.0, 3.0, dt)
        rng = np.random.default_rng(0)
        f = 0.5 * np.sin(omega * t) + 1e-4 * rng.standard_normal(len(t))
        df = 0.5 * omega * np.cos(omega * t)
        v = run(LevantDifferentiator(dt, 1.5 * 0.5 * omega**3, order=2), f)
        plain = np.diff(f) / dt
        late = t > 1.0
        rms = np.sqrt(np.mean((v - df)[late] ** 2))
        rms_plain = np.sqrt(np.mean((plain - df[1:])[late[1:]] ** 2))
        assert rms < rms_plain / 5

    def test_batched_equals_one_by_one(self):
        """A (B, nv) batch gives each row's own estimates, per-joint L broadcast."""
        dt = 1e-3
        t = np.arange(0.0, 0.5, dt)
        signals = np.stack(
            [np.sin(t)[:, None] * [1.0, 2.0], np.cos(t)[:, None] * [0.5, -1.0]], axis=1
        )  # (T, B=2, nv=2)
        lipschitz = np.array([2.0, 4.0])
        batch = run(LevantDifferentiator(dt, lipschitz), signals)
        assert batch.shape == signals.shape
        for b in range(2):
            single = run(LevantDifferentiator(dt, lipschitz), signals[:, b])
            np.testing.assert_array_equal(batch[:, b], single)

    @pytest.mark.parametrize(
        "kwargs,field",
        [
            ({"dt": 0.0}, "dt"),
            ({"lipschitz": -1.0}, "lipschitz"),
            ({"lipschitz": [1.0, float("nan")]}, "lipschitz"),
            ({"order": 3}, "order"),
            ({"order": True}, "order"),
            ({"gains": (1.1, 1.5)}, "gains"),
            ({"gains": (1.1, 0.0, 2.0)}, "gains"),
        ],
    )
    def test_bad_parameters(self, kwargs, field):
        """Settings out of range are refused, naming the field."""
        settings = {"dt": 1e-3, "lipschitz": 1.0, **kwargs}
        with pytest.raises(InvalidParameter, match=f"LevantDifferentiator.{field} "):
            LevantDifferentiator(**settings)

    def test_update_before_reset_and_wrong_shape(self):
        """update needs reset first, and the shape given to it."""
        estimator = LevantDifferentiator(1e-3, 1.0)
        with pytest.raises(InvalidParameter, match="call reset"):
            estimator.update(np.zeros(2))
        estimator.reset(np.zeros(2))
        with pytest.raises(DimensionMismatch, match=r"q has shape \(3,\)"):
            estimator.update(np.zeros(3))


class TestFilteredDifference:
    def test_exact_on_a_ramp(self):
        """On a ramp the filtered difference settles on the slope to 1e-9."""
        dt = 1e-3
        t = np.arange(0.0, 1.0, dt)
        v = run(FilteredDifference(dt, 50.0), 0.2 + 0.7 * t)
        assert abs(v[-1] - 0.7) < 1e-9

    def test_lag_of_a_sinusoid(self):
        """Amplitude and phase of a 1 Hz sine through a 10 Hz cutoff match the
        first-order filter's (1 + (f/f_c)^2)^-1/2 and atan(f/f_c)."""
        dt, f, fc = 1e-4, 1.0, 10.0
        t = np.arange(0.0, 4.0, dt)
        v = run(FilteredDifference(dt, fc), np.sin(2 * math.pi * f * t))
        late = t > 2.0
        omega = 2 * math.pi * f
        phase = math.atan(f / fc)
        gain = 1 / math.sqrt(1 + (f / fc) ** 2)
        # the backward difference adds a half-sample delay
        expected = gain * omega * np.cos(omega * (t - dt / 2) - phase)
        assert np.abs(v - expected)[late].max() < 2e-3 * omega

    def test_attenuates_noise(self):
        """At 20 Hz, noise of 1e-4 rad gives a 3x smaller rms error than FD."""
        dt = 1e-3
        t = np.arange(0.0, 3.0, dt)
        rng = np.random.default_rng(1)
        f = 0.5 * np.sin(t) + 1e-4 * rng.standard_normal(len(t))
        v = run(FilteredDifference(dt, 20.0), f)
        plain = np.diff(f) / dt
        df = 0.5 * np.cos(t)
        rms = np.sqrt(np.mean((v - df)[1000:] ** 2))
        rms_plain = np.sqrt(np.mean((plain - df[1:])[999:] ** 2))
        assert rms < rms_plain / 3

    def test_batched_shapes(self):
        """(B, nv) in, (B, nv) out, rows independent."""
        estimator = FilteredDifference(1e-3, [5.0, 10.0])
        estimator.reset(np.zeros((4, 2)))
        out = estimator.update(np.ones((4, 2)) * [1e-3, 2e-3])
        assert out.shape == (4, 2)
        np.testing.assert_allclose(out[0], estimator.alpha * [1.0, 2.0])

    @pytest.mark.parametrize(
        "kwargs,field", [({"dt": -1.0}, "dt"), ({"cutoff": 0.0}, "cutoff")]
    )
    def test_bad_parameters(self, kwargs, field):
        """Settings out of range are refused, naming the field."""
        settings = {"dt": 1e-3, "cutoff": 10.0, **kwargs}
        with pytest.raises(InvalidParameter, match=f"FilteredDifference.{field} "):
            FilteredDifference(**settings)
