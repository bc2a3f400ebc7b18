"""The real-time runner's compute time with the Python law and the native law.

Run: python benchmarks/realtime_law.py [--robot panda] [--ctrl ppsmc]
     [--duration 10] [--priority 50] [--busy] [--loops python,native]

Each run is ``run_loop`` at 1 kHz against the stand-in arm (MuJoCo in its
own process, over shared memory), exactly as ``examples/realtime_loop.py
--io standin`` drives it, and prints the runner's own report (the compute
line says which law ran). ``--busy`` adds a Python thread in the same
process that runs bytecode for the whole loop (what "what Python does
meanwhile" means: another thread of the program competing for the GIL).
The runs alternate python, native, python, native... (``--repeats``) so both
see the same machine; ``uptime`` is printed before and after. ``native-held``
in ``--loops`` is the native law holding the GIL while it computes.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading

import toolkit
from toolkit.realtime import (
    LoopOptions,
    RealtimeSettings,
    StandInArm,
    choose_law,
    run_loop,
)
from toolkit.sim.native_law import NativeLaw


def busy(stop: threading.Event, counter: list[int]) -> None:
    """Pure-Python work until ``stop``: holds the GIL whenever it can."""
    n = 0
    while not stop.is_set():
        for i in range(1000):
            n += i * i % 7
        counter[0] += 1


def one_run(experiment, ctrl, engine, args) -> list[str]:
    """The runner's report lines of one run (a fresh controller)."""
    controller = toolkit.make_controller(experiment, ctrl)
    if engine == "native-held":  # the native law holding the GIL as it computes
        law, engine = NativeLaw(controller, release_gil=False), "native"
    else:
        law = choose_law(controller, engine)
    settings = RealtimeSettings(priority=args.priority)
    options = LoopOptions(1000.0, args.duration, settings=settings)
    priority = None if args.priority is None else min(args.priority + 10, 99)
    stop, counter = threading.Event(), [0]
    worker = threading.Thread(target=busy, args=(stop, counter), daemon=True)
    with StandInArm(
        experiment.model, experiment.q0, experiment.v0, 1e-3, priority=priority
    ) as arm:
        if args.busy:
            worker.start()
        try:
            result = run_loop(arm, law, experiment.reference, options, engine=engine)
        finally:
            stop.set()
            if args.busy:
                worker.join()
    lines = [*result.report.lines()]
    if args.busy:
        lines.append(f"busy thread: {counter[0]} blocks of 1000 iterations")
    if result.error is not None:
        lines.append(f"stopped: {result.error}")
    return lines


def main() -> None:
    """Alternate the laws, print each run's report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--ctrl", default="ppsmc")
    parser.add_argument("--duration", type=float, default=10.0, help="[s]")
    parser.add_argument("--priority", type=int, help="SCHED_FIFO priority 1..99")
    parser.add_argument("--busy", action="store_true", help="a busy Python thread")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--loops", default="python,native")
    parser.add_argument(
        "--switch-interval", type=float, help="sys.setswitchinterval [s]"
    )
    args = parser.parse_args()
    if args.switch_interval is not None:
        sys.setswitchinterval(args.switch_interval)
    scenario = (
        toolkit.paper_scenario()
        if args.robot == "planar_2dof"
        else toolkit.robot_scenario(args.robot)
    )
    experiment = toolkit.prepare(scenario)
    print(f"uptime: {os.getloadavg()}")
    for _ in range(args.repeats):
        for engine in args.loops.split(","):
            print(f"--- {args.robot} {args.ctrl} {engine} busy={args.busy}")
            print("\n".join(one_run(experiment, args.ctrl, engine, args)), flush=True)
    print(f"uptime: {os.getloadavg()}")


if __name__ == "__main__":
    main()
