"""Measured numbers of docs/controllers.md's law sections.

Run: python docs/checks/controllers.py

ASMC's gain cycle under a constant δ = 2 rad/s² on one joint (from e = 0
and from e = 0.05 rad, over 5–20 s: min, max, mean of K, share of time with
|s| > ε; the loop of ``tests/docs/test_law_statements.py``), ISMC's sampling error
on the paper scenario without a limit (max |s| over 0.3 s with the nominal
tuning of ``tests/control/test_ismc_windup.py``), and super-twisting against SMC
on the 10 s paper run (Cartesian RMSE √(x² + y²) in mm, chattering per
joint and SMC's over it, peak τ₁), for STA's defaults and k₁ = 15.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from toolkit.control import SMC, STA, ASMCGains, SMCGains, STAGains
from toolkit.control.ismc import ISMC
from toolkit.study import paper_scenario, prepare, run
from toolkit.task import Timing

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.*
from tests.control.test_ismc_windup import TUNED  # noqa: E402  (the tuning the tests use)
from tests.docs.test_law_statements import asmc_under_constant_delta  # noqa: E402


def asmc() -> None:
    """K's cycle and the share of time outside the layer."""
    eps = float(np.ravel(ASMCGains().eps)[0])
    for e0 in (0.0, 0.05):
        gain, s = asmc_under_constant_delta(2.0, 20.0, e0=e0)
        k, late = gain[5000:], np.abs(s[5000:])
        print(
            f"asmc from e = {e0:g}: K over {k.min():.2f}-{k.max():.2f} "
            f"about {k.mean():.2f}, |s| > eps {100 * np.mean(late > eps):.0f} %"
        )


def ismc() -> None:
    """ISMC's sampling error without a limit."""
    free = dataclasses.replace(paper_scenario(), timing=Timing(duration=0.3))
    experiment = prepare(free)
    s = run(experiment, ISMC(experiment.model, TUNED)).result.s
    print(f"ismc, no limit, 0.3 s: max |s| {np.abs(s).max():.3f} rad/s")


def sta() -> None:
    """STA against SMC on the paper run."""
    experiment = prepare(paper_scenario())

    def metrics(controller):
        outcome = run(experiment, controller)
        rmse = outcome.metrics.rmse
        chat = outcome.metrics.chattering_index
        peak = np.abs(outcome.result.tau[:, 0]).max()
        return math.hypot(rmse["x"], rmse["y"]) * 1e3, chat["q1"], chat["q2"], peak

    smc = metrics(SMC(experiment.model, SMCGains()))
    print(
        f"smc: rmse {smc[0]:.2f} mm, chattering {smc[1]:.0f}, {smc[2]:.0f}, "
        f"peak {smc[3]:.1f}"
    )
    for label, gains in (("defaults", STAGains()), ("k1 = 15", STAGains(k1=15.0))):
        law = metrics(STA(experiment.model, gains))
        print(
            f"sta {label}: rmse {law[0]:.2f} mm ({law[0] / smc[0]:.2f}x), "
            f"chattering {law[1]:.3g}, {law[2]:.3g} "
            f"(1/{smc[1] / law[1]:.1f}, 1/{smc[2] / law[2]:.1f}), peak {law[3]:.1f}"
        )


if __name__ == "__main__":
    asmc()
    ismc()
    sta()
