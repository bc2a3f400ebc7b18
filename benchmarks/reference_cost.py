"""Cost of the IK reference per sample against one simulation step, and import time.

Run: python benchmarks/reference_cost.py [--duration 5] [--repeats 3]

For each arm: the wall time per sample of the joint reference (IK of the
circle, q_d, q̇_d, q̈_d) and of one serial ``simulate`` step with SMC on the
same arm (frame positions included), and their ratio (target <= 1). Then
the time of ``import toolkit`` against ``import pinocchio`` in fresh
interpreters (target <= 2x).
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
import time
from functools import partial

import numpy as np

from toolkit.control import SMC
from toolkit.robot import load_robot
from toolkit.sim import simulate
from toolkit.study import (
    desired_trajectory,
    initial_state,
    paper_scenario,
    robot_scenario,
)
from toolkit.task import Timing


def best_of(repeats: int, work) -> float:
    """Best wall time [s] of ``repeats`` calls of ``work()``."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def import_time(module: str, repeats: int) -> float:
    """Best time [s] to import ``module`` in a fresh interpreter."""
    code = f"import time; t = time.perf_counter(); import {module}; "
    code += "print(time.perf_counter() - t)"
    return min(
        float(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(repeats)
    )


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="[s] of reference")
    parser.add_argument("--repeats", type=int, default=3, help="timings, best kept")
    parser.add_argument(
        "--robots", nargs="+", default=["planar_2dof", "panda", "ur5"], help="arms"
    )
    args = parser.parse_args()
    print(f"{'arm':<12}{'IK us/sample':>14}{'step us':>10}{'IK/step':>9}")
    for robot in args.robots:
        base = paper_scenario() if robot == "planar_2dof" else robot_scenario(robot)
        scenario = dataclasses.replace(base, timing=Timing(args.duration))
        model = load_robot(scenario.robot)
        reference = desired_trajectory(model, scenario)
        samples = len(reference.t)
        ik = best_of(args.repeats, partial(desired_trajectory, model, scenario))
        q0, v0 = initial_state(model, scenario, reference)
        controller = SMC(model, scenario.gains_for("smc"))
        step = best_of(
            args.repeats, partial(simulate, model, controller, reference, q0, v0)
        )
        print(
            f"{robot:<12}{ik / samples * 1e6:>14.1f}{step / samples * 1e6:>10.1f}"
            f"{ik / step:>9.2f}"
        )
    ours, base = import_time("toolkit", args.repeats), import_time("pinocchio", 3)
    print(
        f"\nimport toolkit {ours:.3f} s, import pinocchio {base:.3f} s: "
        f"{ours / base:.2f}x"
    )


if __name__ == "__main__":
    main()
