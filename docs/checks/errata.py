"""The measured numbers of docs/errata.md, from the paper scenario.

Run: python docs/checks/errata.py

Prints the time at which eq. (65) as printed drives the error out of its
bound on the paper's run (the law of
``tests/control/test_ppsmc_erratum.py``), the initial joint error of the
paper scenario, and the FTSMC guard's default.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from toolkit.control import PPSMCGains
from toolkit.control.ftsmc import FTSMCGains
from toolkit.robot.source import load_robot
from toolkit.sim.simulation import simulate
from toolkit.study.experiment import desired_trajectory
from toolkit.study.scenario import paper_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.*
from tests.control.test_ppsmc_erratum import PrintedEq65  # noqa: E402  (the law on trial lives there)


def main() -> None:
    """Print the numbers."""
    scenario = paper_scenario()
    model = load_robot(scenario.robot)
    reference = desired_trajectory(model, scenario).head(1001)
    q0 = np.array(scenario.start.q0)
    run = simulate(model, PrintedEq65(model, PPSMCGains()), reference, q0, np.zeros(2))
    print(f"eq. (65) as printed leaves its bound at t = {run.divergence.time:.4f} s")
    e0 = q0 - reference.q[0]
    print(f"initial joint error: {e0[0]:+.4f}, {e0[1]:+.4f} rad")
    print(f"FTSMC guard default: {FTSMCGains().guard:g} rad")


if __name__ == "__main__":
    main()
