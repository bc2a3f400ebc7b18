"""sliding_summary: the band, the sign changes and the median of s after a time."""

import numpy as np
import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.study import paper_scenario
from toolkit.study.sliding import MIN_INSIDE, band_width, sliding_summary

T = np.arange(7) * 0.5  # 0, 0.5, ..., 3 s
S = np.array(
    [
        [5.0, -7.0],
        [5.0, 3.0],  # before the window: its sign change does not count
        [0.01, 2.0],  # t = 1 s: the window starts here
        [-0.02, 0.04],
        [0.03, 1.0],
        [-0.05, 0.0],  # |s| = w counts as inside; an exact zero has no sign
        [0.0, -3.0],
    ]
)


class TestSlidingSummary:
    def test_hand_computed_values(self):
        """Per joint: 5/5 and 2/5 in the band, 3 and 1 sign changes in 2 s."""
        out = sliding_summary(T, S, width=0.05, after=1.0)
        assert out.duration == 2.0 and out.after == 1.0 and out.width == 0.05
        np.testing.assert_allclose(out.inside, [1.0, 0.4])
        np.testing.assert_allclose(out.flips_per_s, [1.5, 0.5])
        np.testing.assert_allclose(out.median_abs, [0.02, 1.0])
        assert not out.slides  # joint 2 is out of the band 60 % of the time

    def test_slides_needs_every_joint_in_the_band(self):
        """One joint alone (the first) slides; the threshold is MIN_INSIDE."""
        assert sliding_summary(T, S[:, 0], 0.05, 1.0).slides
        k = 20
        t = np.arange(k) * 0.1
        inside = int(np.ceil(MIN_INSIDE * k))
        s = np.where(np.arange(k) < inside, 0.0, 1.0)
        assert sliding_summary(t, s, 0.5, 0.0).slides
        s[inside - 1] = 1.0  # one sample fewer in the band
        assert not sliding_summary(t, s, 0.5, 0.0).slides

    def test_bad_input_is_named(self):
        """Shapes, non-finite values, a band <= 0, a window of < 2 samples."""
        with pytest.raises(InvalidParameter, match=r"shape \(K, nv\)"):
            sliding_summary(T, S[:-1], 0.05, 1.0)
        with pytest.raises(InvalidParameter, match="finite"):
            sliding_summary(T, np.where(S > 4, np.nan, S), 0.05, 1.0)
        with pytest.raises(InvalidParameter, match="increasing"):
            sliding_summary(T[::-1], S, 0.05, 1.0)
        with pytest.raises(InvalidParameter, match="width must be > 0"):
            sliding_summary(T, S, 0.0, 1.0)
        with pytest.raises(InvalidParameter, match="fewer than 2 samples"):
            sliding_summary(T, S, 0.05, 3.0)


class TestBandWidth:
    def test_layer_or_threshold(self):
        """sat/tanh: the widest φ; sign or no switching field: the threshold."""
        scenario = paper_scenario()
        smc = scenario.gains_for("smc")
        assert smc.switching == "sign" and band_width(smc, 0.07) == 0.07
        assert band_width(scenario.gains_for("rppsmc"), 0.07) == 10.0  # sat, φ = 10
        assert band_width(scenario.gains_for("sta"), 0.07) == 0.07


def test_a_sliding_sign_law_and_one_that_never_reaches_its_surface():
    """SMC's sign law on the paper arm holds s in the band and switches often;
    the same law with its surface slope λ and gains cut to nearly nothing
    (a slow linear feedback) is far from s = 0 and barely changes sign."""
    import dataclasses

    from toolkit.study.engine import Trial, run_trials
    from toolkit.study.parameters import with_parameters
    from toolkit.task import Timing

    base = dataclasses.replace(paper_scenario(), timing=Timing(2.0))
    slow = with_parameters(base, (("smc.k1", (0.01,)), ("smc.k2", (0.01,))))
    sliding, lazy = (
        o.run.result for o in run_trials([Trial(base, "smc"), Trial(slow, "smc")])
    )
    out = sliding_summary(sliding.t, sliding.s, 0.05, 1.0)
    assert out.slides and np.all(out.flips_per_s > 50)
    out = sliding_summary(lazy.t, lazy.s, 0.05, 1.0)
    assert not out.slides and np.all(out.flips_per_s < 5)
