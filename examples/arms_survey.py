"""Run SMC, FTSMC and PPSMC on several arms and print a Markdown table."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from toolkit.exceptions import ToolkitError
from toolkit.overrides import apply_overrides
from toolkit.scenario import (
    CONTROLLERS,
    desired_trajectory,
    initial_state,
    load_robot,
    robot_scenario,
    run,
)

ARMS = [
    "planar_2dof",
    "ur3",
    "ur5",
    "ur10",
    "panda",
    "xarm7",
    "z1",
    "kinova",
    "talos_arm",
    "asr_twodof",
]


def main() -> None:
    """One row per arm and controller: what the toolkit reports."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robots", nargs="+", default=ARMS)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    print(
        "| arm | nq/nv | frame | ctrl | EE RMSE [m] | EE max error after 2 s [m] "
        "| settling [s] | peak torque [N m] | diverged |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for robot in args.robots:
        try:
            scenario = dataclasses.replace(
                robot_scenario(robot), duration=args.duration
            )
            model = load_robot(scenario)
            reference = desired_trajectory(model, scenario)
            q0, v0 = initial_state(model, scenario, reference)
        except ToolkitError as err:
            print(f"| {robot} | | | | {err} | | | | |")
            continue
        gains = apply_overrides(
            {name: g() for name, (_, g) in CONTROLLERS.items()},
            [a for a in scenario.gain_defaults],
        )
        for name, (cls, _) in CONTROLLERS.items():
            r = run(model, cls(model, gains[name]), scenario, reference, q0=q0, v0=v0)
            res, m = r.result, r.metrics
            if m is None:
                print(
                    f"| {robot} | {model.nq}/{model.nv} | {scenario.frame} | {name} "
                    f"| – | – | – | – | at {res.divergence.time:.3f} s |"
                )
                continue
            err = np.linalg.norm(res.ee_position - res.ee_desired, axis=1)
            rmse = float(np.sqrt(np.mean(err**2)))
            late = float(err[res.t >= 2.0].max())
            settle = (
                "never" if m.settling_time_s is None else f"{m.settling_time_s:.3f}"
            )
            print(
                f"| {robot} | {model.nq}/{model.nv} | {scenario.frame} | {name} "
                f"| {rmse:.2e} | {late:.1e} | {settle} "
                f"| {max(m.peak_torque.values()):.1f} | no |"
            )


if __name__ == "__main__":
    main()
