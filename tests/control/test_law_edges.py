"""Tests for the gaps that the mutation run of issue #26 found in the new modules.

Each test pins behaviour that a surviving mutant changed and that no fast test
pinned (docs/testing.md, "Mutation run of the new modules"): exact one-period
updates of the laws' states, the boundaries of the gain and limit checks, and
the settings that sensing reports as unused.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.support.pendulum import Pendulum
from toolkit.control import (
    ASMC,
    PPSMC,
    SMC,
    STA,
    ASMCGains,
    LayerCondition,
    RobustPPSMC,
    STAGains,
    lyapunov_certified,
    observed_gains,
    with_observer,
)
from toolkit.control.ntsmc import NTSMCGains
from toolkit.control.sampled_layer import round_up
from toolkit.control.saturation import TorqueLimit
from toolkit.exceptions import InvalidGains, InvalidParameter
from toolkit.sim.differentiators import LevantDifferentiator
from toolkit.sim.sensing import Sensing, velocity_estimator

TS = 1e-3


def _asmc_gain_after(law: ASMC, e: float, de: float) -> float:
    """K after one period held at the error (e, ė) on the pendulum (q_d = 0)."""
    zero = np.zeros(1)
    law.compute_unchecked(0.0, np.array([e]), np.array([de]), zero, zero, zero)
    law.advance(TS)
    return float(law.state.gain[0])


class TestASMCAdaptation:
    """K_{k+1} = clip(K_k + Ts k̄ |s_k| sign(|s_k| - ε), K_min, K_max), exactly."""

    def test_grows_by_ts_rate_s_outside_the_layer_and_shrinks_inside(self):
        g = ASMCGains()  # λ = 10, k̄ = 200, K_min = 0.5, ε = 0.05
        law = ASMC(Pendulum(), g)
        law.start()
        # s = ė + λe = 0.2 > ε: K = 0.5 + 1e-3 * 200 * 0.2 = 0.54
        assert _asmc_gain_after(law, 0.0, 0.2) == pytest.approx(0.54, rel=1e-12)
        # s = 0.01 < ε: K = 0.54 - 1e-3 * 200 * 0.01 = 0.538
        assert _asmc_gain_after(law, 0.0, 0.01) == pytest.approx(0.538, rel=1e-12)
        # s = 0.1 from e alone (λ e): K = 0.538 + 1e-3 * 200 * 0.1
        assert _asmc_gain_after(law, 0.01, 0.0) == pytest.approx(0.558, rel=1e-12)

    def test_never_below_k_min(self):
        """Inside the layer at K = K_min the gain stays at K_min."""
        law = ASMC(Pendulum(), ASMCGains())
        law.start()
        assert _asmc_gain_after(law, 0.0, 0.01) == 0.5

    def test_holds_on_the_layer_edge(self):
        """|s| = ε exactly: sign(0) = 0, K does not move (no division by it)."""
        law = ASMC(Pendulum(), ASMCGains(k_min=0.5, k_max=10.0, eps=0.25))
        law.start()
        assert _asmc_gain_after(law, 0.0, 0.5) == pytest.approx(0.6, rel=1e-12)
        assert _asmc_gain_after(law, 0.0, 0.25) == pytest.approx(0.6, rel=1e-12)

    def test_equal_bounds_are_refused(self):
        with pytest.raises(InvalidGains, match="k_min < k_max"):
            ASMCGains(k_min=5.0, k_max=5.0)


@pytest.mark.parametrize(("p", "q"), [(3, 3), (7, 3), (11, 5)])
def test_ntsmc_exponent_bounds_are_open(p, q):
    """γ = p/q must be strictly inside (1, 2): 1 is refused, and so is any
    γ above 2 (p and q are odd, so γ = 2 itself cannot be given)."""
    with pytest.raises(InvalidGains, match="1 < p/q < 2"):
        NTSMCGains(p=p, q=q)


def test_torque_at_its_limit_is_not_clipped():
    limit = TorqueLimit(np.array([2.0, 3.0]))
    at = np.array([2.0, -3.0])
    assert limit.clipped_joints(at).tolist() == [False, False]
    assert not limit.clips(at)
    assert limit.clipped_joints(np.array([2.0, -3.0 - 1e-9])).tolist() == [False, True]


@pytest.mark.parametrize(
    ("value", "expected"), [(6.63, 6.63), (6.6243, 6.63), (0.00504, 0.00504)]
)
def test_round_up_keeps_a_value_that_has_its_digits(value, expected):
    """round_up never rounds a value that already has 3 digits up a step."""
    assert round_up(value) == expected


@pytest.mark.parametrize(
    ("source", "unused"),
    [
        ("exact", {"levant_lipschitz": "levant", "fd_cutoff": "fd"}),
        ("levant", {"fd_cutoff": "fd"}),
        ("fd", {"levant_lipschitz": "levant"}),
    ],
)
def test_sensing_names_exactly_the_settings_its_source_ignores(source, unused):
    assert Sensing(velocity=source).unused_fields() == unused


class TestSTAAtZero:
    """On the surface (s = 0): w does not move and the torque is finite."""

    def test_w_steps_by_ts_k2_and_holds_at_s_zero(self):
        law = STA(Pendulum(), STAGains())
        law.start()
        zero = np.zeros(1)
        out = law.compute_unchecked(0.0, zero, zero, zero, zero, zero)  # s = 0
        assert np.isfinite(out.tau).all()
        assert out.tau == pytest.approx(Pendulum().gravity(zero), rel=1e-12)
        law.advance(TS)
        assert law.state.w.tolist() == [0.0]
        law.compute_unchecked(TS, zero, np.array([0.1]), zero, zero, zero)  # s = 0.1
        law.advance(TS)
        assert law.state.w[0] == pytest.approx(-TS * 30.0, rel=1e-12)


def test_sta_certificate_is_strict():
    """k₂ = L + 2L²/k₁² exactly (12 for k₁ = L = 10) is not certified."""
    assert not lyapunov_certified(10.0, 12.0, 10.0)
    assert lyapunov_certified(10.0, 12.0 + 1e-9, 10.0)


@pytest.mark.parametrize("law", [STA, ASMC])
def test_sliding_curve_is_the_surface_zero(law):
    """ė = -λe on s = ė + λe = 0 (the phase portraits draw it)."""
    gains = law.gains_type(lam=np.array([4.0, 8.0]))
    e = np.array([0.25, -0.5])
    assert law.sliding_curve(gains, 1, 2, e).tolist() == [-2.0, 4.0]


class TestLayerWidthEdges:
    """φ* = g/(2/Ts - λ - k) where the room 2/Ts - λ - k is > 0, else inf."""

    def test_no_room_is_infinite(self):
        condition = LayerCondition(slope=1000.0, reach=1000.0, switch=1.0)
        assert condition.min_width(1e-3) == np.inf

    def test_a_room_below_one(self):
        condition = LayerCondition(slope=1999.5, reach=0.0, switch=1.0)
        assert condition.min_width(1e-3) == pytest.approx(2.0, rel=1e-9)


def test_observer_refuses_l_ts_of_exactly_one(model):
    law = with_observer(SMC)(model, observed_gains(SMC, observer_gain=1000.0))
    with pytest.raises(InvalidParameter, match="L Ts = 1 >= 1"):
        law.check_sampling(1e-3)
    with_observer(SMC)(model, observed_gains(SMC, observer_gain=999.0)).check_sampling(
        1e-3
    )


def test_prescribed_bound_passes_through_the_robust_and_observed_laws(model):
    """compute() at t > 0 (no precomputed envelope): RobustPPSMC and ppsmc+dob
    give PPSMC's s and bound δψ(t); ppsmc+dob starts at δ̂ = 0, PPSMC's torque."""
    t, q_d = 0.3, np.array([0.5, -0.4])
    q, v_d, a_d = q_d + np.array([0.005, -0.008]), np.array([0.1, 0.2]), np.zeros(2)
    plain = PPSMC(model).compute(t, q, v_d, q_d, v_d, a_d)
    assert plain.bound is not None
    observed = with_observer(PPSMC)(model)
    for law in (RobustPPSMC(model), observed):
        out = law.compute(t, q, v_d, q_d, v_d, a_d)
        assert out.bound is not None
        np.testing.assert_array_equal(out.bound, plain.bound)
        np.testing.assert_array_equal(out.s, plain.s)
    first = observed.compute(t, q, v_d, q_d, v_d, a_d)
    np.testing.assert_allclose(first.tau, plain.tau, rtol=1e-12)


class TestVelocityEstimatorArguments:
    def test_one_joint_arm(self):
        estimator = velocity_estimator([Sensing(velocity="levant")], 1e-3, 1)
        assert isinstance(estimator, LevantDifferentiator)
        estimator.reset(np.zeros(1))
        assert estimator.update(np.zeros(1)).shape == (1,)

    def test_settings_that_are_not_a_list_are_refused(self):
        with pytest.raises(InvalidParameter, match="list of Sensing"):
            velocity_estimator({Sensing(velocity="fd")}, 1e-3, 2)  # type: ignore[arg-type]
