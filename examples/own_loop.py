"""Drive a controller from a fixed-rate loop, as on a real arm: the toolkit's runner.

MuJoCo stands in for the robot (``pip install -e ".[mujoco]"``), stepped in
this process by ``InProcessArm``; on hardware it becomes your driver's
``ArmIO`` (read the state, write the torque, docs/deploy.md). The loop is
``toolkit.realtime.run_loop``: it asks the reference for (q_d, q̇_d, q̈_d) at
the arm's time, so it can run at another rate than the reference's grid,
saturates the torque at the URDF effort limits (or ``--torque-limit``), as
the simulator does, and with ``--realtime`` keeps each cycle's deadline on
the wall clock (a late cycle is counted, the loop goes on). It prints the
JSON entry of its logs, the shape of ``circle_tracking.py --json``'s
results, and one summary line on stderr. ``--duration`` is at most the
reference's 10 s and ``--rate`` at most 10 kHz (refused up front otherwise);
exit status as ``circle_tracking.py``'s: 2 for bad input (one line), 130 on
Ctrl+C, 143 on SIGTERM, 141 (quietly) when stdout is closed early.

    python examples/own_loop.py --ctrl ppsmc
    python examples/own_loop.py --ctrl smc --rate 500 --realtime --duration 2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

from toolkit.cli.loop_options import check_timing
from toolkit.cli.terminal import fail, run_program
from toolkit.control import TorqueLimit
from toolkit.exceptions import ToolkitError
from toolkit.mujoco import MuJoCoPlant
from toolkit.realtime import InProcessArm, LoopOptions, run_loop
from toolkit.study import entry_from_logs, make_controller, paper_scenario, prepare


def main(argv: list[str] | None = None) -> int:
    """Run the loop and print its metrics as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ctrl", default="ppsmc", help="controller (default: ppsmc)")
    parser.add_argument("--rate", type=float, default=1000.0, help="[Hz], <= 10000")
    parser.add_argument("--duration", type=float, default=10.0, help="[s], <= 10")
    parser.add_argument(
        "--realtime", action="store_true", help="keep each cycle's wall-clock deadline"
    )
    parser.add_argument(
        "--torque-limit",
        type=float,
        help="saturate at this budget [N m] (default: the URDF effort limits)",
    )
    args = parser.parse_args(argv)
    if args.torque_limit is not None and not 0 < args.torque_limit < math.inf:
        parser.error(f"--torque-limit must be > 0 N m, got {args.torque_limit:g}")
    try:
        scenario = paper_scenario()
        check_timing(args.rate, args.duration, scenario.timing.duration)
        experiment = prepare(scenario)
        controller = make_controller(experiment, args.ctrl)
        limit = TorqueLimit.from_model(experiment.model, args.torque_limit)
        reference = experiment.reference
        end = min(args.duration, float(reference.t[-1]))
        # Cycles at t = k / rate for every t <= end: the start and the end too.
        options = LoopOptions(args.rate, end, paced=args.realtime)
        cycles = math.floor(end * args.rate + 1e-9) + 1
        options = dataclasses.replace(options, duration=cycles / args.rate)
    except ToolkitError as err:
        return fail(err)
    plant = MuJoCoPlant(experiment.model)  # on hardware: your driver's ArmIO
    arm = InProcessArm(plant, experiment.q0, experiment.v0, options.period)
    result = run_loop(arm, controller, reference, options, limit)
    entry = entry_from_logs(
        experiment.model,
        reference,
        **result.logs(),
        axes=experiment.scenario.axes,
        divergence=result.error,
    )
    report, error = result.report, result.error
    ended = f"stopped: {error}" if error else "completed"
    print(
        f"{args.ctrl}: {report.cycles} steps at {args.rate:g} Hz, {report.missed} "
        f"late cycles (counted, the loop went on), {report.clipped} clipped "
        f"cycles (|tau| at the limit), {ended}",
        file=sys.stderr,
        flush=True,
    )
    print(json.dumps(entry, indent=2))
    return 0


if __name__ == "__main__":
    run_program(main, "during the loop")
