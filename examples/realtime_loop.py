"""Run a controller in the toolkit's real-time loop against a MuJoCo arm.

``--io standin`` puts the arm in another process that steps MuJoCo on its
own clock and talks over shared memory (with a watchdog), as a real arm's
driver does; ``--io inprocess`` steps it inside the loop. Prints the loop's
report and the metrics of its logs (the JSON entry of circle_tracking.py).
``--loop native`` runs the law compiled, in C++ that no other Python thread
interrupts (``auto``: when it can; the report and the JSON's "loop" say
which). ``--duration`` is at most the scenario's length (10 s), ``--rate``
at most 10 kHz; bad input is one line and exit 2 before the arm starts,
Ctrl+C 130, SIGTERM 143, a closed stdout 141 (quietly).

    python examples/realtime_loop.py --io standin --duration 10
    python examples/realtime_loop.py --robot panda --reference streaming --priority 50
"""

from __future__ import annotations

import argparse
import json
import sys

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import numpy as np

import toolkit
from toolkit.cli.loop_options import check_timing
from toolkit.cli.terminal import fail, run_program
from toolkit.exceptions import ToolkitError
from toolkit.mujoco import MuJoCoPlant
from toolkit.realtime import (
    ArmFault,
    InProcessArm,
    LoopOptions,
    RealtimeSettings,
    StandInArm,
    choose_law,
    run_loop,
)
from toolkit.sim.loop import LOOPS
from toolkit.task.ik.stream import StreamingReference


def main(argv: list[str] | None = None) -> int:
    """Run the loop, print the report and the metrics."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="planar_2dof", help="arm (default: paper)")
    parser.add_argument("--ctrl", default="ppsmc", help="controller (default: ppsmc)")
    parser.add_argument("--duration", type=float, default=2.0, help="[s], <= 10")
    parser.add_argument("--rate", type=float, default=1000.0, help="[Hz], <= 10000")
    parser.add_argument("--io", choices=("inprocess", "standin"), default="standin")
    parser.add_argument(
        "--reference", choices=("precomputed", "streaming"), default="precomputed"
    )
    parser.add_argument("--priority", type=int, help="SCHED_FIFO priority 1..99")
    parser.add_argument(
        "--loop",
        choices=LOOPS,
        default="auto",
        help="the law each cycle: native (compiled against Pinocchio's C++ API), "
        "python, or auto (native when it can; the report says which) "
        "(default: auto)",
    )
    args = parser.parse_args(argv)
    try:
        if args.robot == "planar_2dof":
            scenario = toolkit.paper_scenario()
        else:
            scenario = toolkit.robot_scenario(args.robot)
        check_timing(args.rate, args.duration, scenario.timing.duration)
        settings = RealtimeSettings(priority=args.priority)
        options = LoopOptions(args.rate, args.duration, settings=settings)
        experiment = toolkit.prepare(scenario)
        controller = toolkit.make_controller(experiment, args.ctrl)
        law = choose_law(controller, args.loop)  # before the arm starts
    except ToolkitError as err:
        return fail(err)
    model, dt = experiment.model, 1.0 / args.rate
    reference = experiment.reference
    if args.reference == "streaming":
        start = scenario.start.posture or scenario.start.q0
        q_init = np.array(start, dtype=float)
        reference = StreamingReference(
            model, scenario.robot.frame, scenario.path, q_init
        )
    if args.io == "inprocess":
        arm = InProcessArm(MuJoCoPlant(model), experiment.q0, experiment.v0, dt)
        result = run_loop(arm, law, reference, options, loop=args.loop)
        notes: list[str] = []
    else:
        priority = None if args.priority is None else min(args.priority + 10, 99)
        with StandInArm(
            model, experiment.q0, experiment.v0, dt, priority=priority
        ) as arm:
            result = run_loop(arm, law, reference, options, loop=args.loop)
        notes = [f"stand-in: {arm.diagnostics}", *arm.notes]
    for line in [*result.report.lines(), *notes]:
        print(line, file=sys.stderr)
    if isinstance(result.error, ArmFault):  # the arm failed, not the control
        print(f"error: {' '.join(str(result.error).split())}", file=sys.stderr)
        return 1
    entry = toolkit.entry_from_logs(
        model,
        experiment.reference,
        **result.logs(),
        axes=scenario.axes,
        divergence=result.error,
    )
    print(json.dumps({**entry, "loop": result.report.law}, indent=2))
    return 0


if __name__ == "__main__":
    run_program(main, "during the loop")
