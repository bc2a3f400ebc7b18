"""Run SMC, FTSMC and PPSMC on several arms and print a Markdown table."""

from __future__ import annotations

import argparse
import dataclasses

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import numpy as np

from toolkit.cli.terminal import fail, run_program
from toolkit.control import PAPER_CONTROLLERS
from toolkit.exceptions import InvalidParameter, ToolkitError
from toolkit.study import make_controller, prepare, robot_scenario, run
from toolkit.task import Timing

ARMS = [
    "planar_2dof",
    "ur5",
    "ur10",
    "ur3_limited",
    "panda",
    "xarm7",
    "z1",
    "kinova",
    "talos_arm",
    "asr_twodof",
]


def main(argv: list[str] | None = None) -> int:
    """One row per arm and controller: what the toolkit reports; 2 on bad input."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--robots", nargs="+", default=ARMS, help="arms to run (default: nine arms)"
    )
    parser.add_argument(
        "--duration", type=float, default=10.0, help="simulated time [s] (default: 10)"
    )
    args = parser.parse_args(argv)
    experiments = {}
    try:  # every arm loaded and checked before the first run
        try:
            timing = Timing(args.duration)
        except ToolkitError as err:
            raise InvalidParameter(f"--duration: {err}") from None
        for robot in args.robots:
            scenario = dataclasses.replace(robot_scenario(robot), timing=timing)
            try:
                experiments[robot] = prepare(scenario, len(PAPER_CONTROLLERS))
            except ToolkitError as err:
                raise InvalidParameter(f"--robots {robot}: {err}") from None
    except ToolkitError as err:
        return fail(err)
    print(
        "| arm | nq/nv | frame | ctrl | EE RMSE [m] | EE max error after 2 s [m] "
        "| settling [s] | peak torque [N m] | diverged |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for robot, experiment in experiments.items():
        scenario = experiment.scenario
        model, frame = experiment.model, scenario.robot.frame
        for name in PAPER_CONTROLLERS:
            r = run(experiment, make_controller(experiment, name))
            res, m = r.result, r.metrics
            if m is None or res.ee_position is None or res.ee_desired is None:
                when = f"at {res.divergence.time:.3f} s" if res.divergence else "?"
                print(
                    f"| {robot} | {model.nq}/{model.nv} | {frame} | {name} "
                    f"| – | – | – | – | {when} |"
                )
                continue
            err = np.linalg.norm(res.ee_position - res.ee_desired, axis=1)
            rmse = float(np.sqrt(np.mean(err**2)))
            late = float(err[res.t >= min(2.0, 0.5 * res.t[-1])].max())
            settle = (
                "never" if m.settling_time_s is None else f"{m.settling_time_s:.3f}"
            )
            print(
                f"| {robot} | {model.nq}/{model.nv} | {frame} | {name} "
                f"| {rmse:.2e} | {late:.1e} | {settle} "
                f"| {max(m.peak_torque.values()):.1f} | no |"
            )
    return 0


if __name__ == "__main__":
    run_program(main, "during the runs")
