"""Cost of the IK reference per sample against one simulation step, and import time.

Run: python benchmarks/reference_cost.py [--duration 5] [--repeats 3]

For each arm, in the same run: the wall time per sample of the joint
reference (IK of the scenario's circle, q_d, q̇_d, q̈_d) computed in Python
(``--loop python``) and compiled (toolkit/native/reference.cpp, the default
loop), and of one serial ``simulate`` step with SMC on the same arm (frame
positions included) on the Python and the native loop; then each
reference's cost over the step of its loop (IK/step, target <= 1). The
compiled columns read "-" when the extension is not built. Last, the time
of ``import toolkit`` against ``import pinocchio`` in fresh interpreters
(target <= 2x).
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
import time
from functools import partial

import numpy as np

from toolkit import native
from toolkit.control import SMC
from toolkit.robot import load_robot
from toolkit.sim import simulate
from toolkit.sim.loop import using_loop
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
    compiled = native.extension() is not None
    loops = {"python": "python", "native": "auto"}
    print(
        "us per sample; IK/step is a reference's cost over the step of its loop"
        + ("" if compiled else f" (compiled: {native.unavailable()})")
    )
    print(
        f"{'arm':<12}{'IK py':>8}{'IK nat':>8}{'py/nat':>8}{'step py':>9}"
        f"{'step nat':>9}{'IK/step py':>11}{'IK/step nat':>12}"
    )
    for robot in args.robots:
        base = paper_scenario() if robot == "planar_2dof" else robot_scenario(robot)
        scenario = dataclasses.replace(base, timing=Timing(args.duration))
        model = load_robot(scenario.robot)
        reference = desired_trajectory(model, scenario)
        samples = len(reference.t)
        q0, v0 = initial_state(model, scenario, reference)
        controller = SMC(model, scenario.gains_for("smc"))
        ik, step = {}, {}
        for name, loop in loops.items():
            if name == "native" and not compiled:
                continue
            with using_loop(loop):
                ik[name] = best_of(
                    args.repeats, partial(desired_trajectory, model, scenario)
                )
                step[name] = best_of(
                    args.repeats,
                    partial(simulate, model, controller, reference, q0, v0),
                )

        def us(times: dict, name: str, samples: int = samples) -> str:
            return f"{times[name] / samples * 1e6:.2f}" if name in times else "-"

        def ratio(a: dict, b: dict, x: str, y: str) -> str:
            return f"{a[x] / b[y]:.3f}" if x in a and y in b else "-"

        print(
            f"{robot:<12}{us(ik, 'python'):>8}{us(ik, 'native'):>8}"
            f"{ratio(ik, ik, 'python', 'native'):>8}{us(step, 'python'):>9}"
            f"{us(step, 'native'):>9}{ratio(ik, step, 'python', 'python'):>11}"
            f"{ratio(ik, step, 'native', 'native'):>12}"
        )
    ours, base = import_time("toolkit", args.repeats), import_time("pinocchio", 3)
    print(
        f"\nimport toolkit {ours:.3f} s, import pinocchio {base:.3f} s: "
        f"{ours / base:.2f}x"
    )


if __name__ == "__main__":
    main()
