"""The smaller statements of docs/controllers.md, docs/theory.md and
docs/deploy.md about the laws, measured: ASMC's gain oscillates (it does not
settle), FTSMC's layer keeps a residual band inside the guard, Levant's
error falls as τ² only without noise, and what deploy.md no longer claims."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tests.support.pendulum import LENGTH, MASS, Pendulum
from toolkit.control import ASMC, FTSMC, SMC, ASMCGains, FTSMCGains, SMCGains
from toolkit.sim.differentiators import LevantDifferentiator

TS = 1e-3
DOCS = Path(__file__).parents[2] / "docs"


def asmc_under_constant_delta(delta: float, seconds: float, e0: float = 0.0):
    """K and s per period of ASMC (defaults) on one joint, exact model,
    ë = a* + δ held over each period, from rest at e = e0."""
    law = ASMC(Pendulum(), ASMCGains())
    q, v, zero = np.array([e0]), np.zeros(1), np.zeros(1)
    count = round(seconds / TS)
    gain, s = np.empty(count), np.empty(count)
    for k in range(count):
        out = law.compute_unchecked(k * TS, q, v, zero, zero, zero)
        a = (out.tau - Pendulum().gravity(q)) / (MASS * LENGTH**2) + delta
        gain[k], s[k] = law.state.gain[0], out.s[0]
        law.advance(TS)
        q, v = q + TS * v + TS * TS / 2 * a, v + TS * a
    return gain, s


def test_asmc_gain_oscillates_about_the_least_gain():
    """δ = 2 rad/s² from e = 0: over 5-20 s K cycles over 1.49-2.01 about
    |δ| - k₁ε = 1.75 and |s| > ε 48 % of the time: no settling, no sliding."""
    gain, s = asmc_under_constant_delta(2.0, 20.0)
    late = slice(5000, None)
    g = ASMCGains()
    eps, k1 = float(g.eps[0]), float(g.k1[0])
    assert gain[late].min() == pytest.approx(1.50, abs=0.01)
    assert gain[late].max() == pytest.approx(2.01, abs=0.01)
    assert gain[late].mean() == pytest.approx(2.0 - k1 * eps, abs=0.02)
    assert np.mean(np.abs(s[late]) > eps) == pytest.approx(0.48, abs=0.01)
    for start in range(5000, 20000, 5000):  # every 5 s window still cycles
        window = gain[start : start + 5000]
        assert window.max() - window.min() > 0.45


def test_asmc_cycle_depends_on_the_start():
    """From e = 0.05 rad the cycle it falls into spans 1.15-4.10."""
    gain, _ = asmc_under_constant_delta(2.0, 20.0, e0=0.05)
    late = gain[5000:]
    assert late.min() == pytest.approx(1.15, abs=0.01)
    assert late.max() == pytest.approx(4.10, abs=0.01)


def test_controllers_page_says_asmc_oscillates():
    """docs/controllers.md states the oscillation, not a settled gain."""
    text = (DOCS / "controllers.md").read_text()
    assert "settles near the least gain" not in text
    assert "K cycles\nover 1.49–2.01 rad/s² about 1.75" in text
    assert "48 % of the time" in text


def layer_band(cls, gains, e0, seconds=20.0):
    """max |s| over the last second of the one-joint sampled loop through
    the law at φ = 1.0003 φ* (above the condition), and over the first."""
    condition = cls.layer_condition(gains)
    phi = 1.0003 * float(np.max(condition.min_width(TS)))
    law = cls(Pendulum(), dataclasses.replace(gains, switching="sat", phi=phi))
    e, de, zero = np.array([e0]), np.zeros(1), np.zeros(1)
    s = np.empty(round(seconds / TS))
    for k in range(len(s)):
        a, s_k, _ = law.acceleration(100.0, e, de, zero)
        e, de = e + TS * de + TS * TS / 2 * a, de + TS * a
        s[k] = abs(s_k[0])
    return s[-1000:].max() / phi, s[:1000].max() / phi


def test_ftsmc_layer_condition_is_not_exact_inside_the_guard():
    """Above φ*, SMC's sampled layer decays by orders of magnitude; FTSMC's,
    started inside the guard, keeps a residual band (under 5 % of φ) from
    β sig(e)^p, whose slope the guard does not cap."""
    smc_last, smc_first = layer_band(SMC, SMCGains(), 1e-7)
    ftsmc_last, _ = layer_band(FTSMC, FTSMCGains(), 1e-8)
    assert smc_last < 1e-3 * smc_first
    assert 1e-3 < ftsmc_last < 0.05


def levant_error(tau: float, noise: float, seconds: float = 4.0) -> float:
    """max |v̂ - v| after 2 s, order 2, L = 20, f = 0.5 sin 2t sampled at τ
    with uniform noise of amplitude ``noise`` [rad] (seed 0)."""
    rng = np.random.default_rng(0)
    estimator = LevantDifferentiator(dt=tau, lipschitz=20.0, order=2)
    t = np.arange(round(seconds / tau)) * tau
    q = 0.5 * np.sin(2 * t) + noise * rng.uniform(-1.0, 1.0, len(t))
    estimator.reset(q[:1])
    v = np.array([estimator.update(q[k : k + 1])[0] for k in range(len(t))])
    late = t > 2.0
    return float(np.abs(v[late] - np.cos(2 * t[late])).max())


def test_levant_error_falls_as_tau_squared_only_without_noise():
    """Halving τ divides the error by about 4 without noise, by about 1
    with 1e-4 rad of noise (the L^(1/3) ε^(2/3) term does not shrink)."""
    clean = [levant_error(tau, 0.0) for tau in (2e-3, 1e-3, 5e-4)]
    noisy = [levant_error(tau, 1e-4) for tau in (2e-3, 1e-3, 5e-4)]
    for a, b in zip(clean, clean[1:]):
        assert 3.5 < a / b < 4.5
    for a, b in zip(noisy, noisy[1:]):
        assert 0.8 < a / b < 1.3
    text = (DOCS / "deploy.md").read_text()
    assert "(its error then falls as τ²; with noise" in text


def test_deploy_page_has_no_unmeasured_differencing_factor():
    """The 6-9x was never measured on that page (its table: 0.72x without
    noise, 143x at 1e-4 rad on the Panda); it is gone."""
    text = (DOCS / "deploy.md").read_text()
    assert "6–9×" not in text
