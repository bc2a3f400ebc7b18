"""The real-time runner's compute time with the Python law and the native law.

Run: python benchmarks/realtime_law.py [--robot panda] [--ctrl ppsmc]
     [--duration 10] [--priority 50] [--busy] [--laws python,native]
     [--law-only]

Each run is ``run_loop`` at 1 kHz against the stand-in arm (MuJoCo in its
own process, over shared memory), exactly as ``examples/realtime_loop.py
--io standin`` drives it, and prints the runner's own report (its compute
line, read + reference + law + write + advance, says which law ran).
``--busy`` adds a Python thread in the same process that runs bytecode for
the whole run (what "what Python does meanwhile" means: another thread of
the program competing for the GIL). ``--law-only`` times the law's own
``compute`` + ``advance`` instead, called every 0.5 ms from a thread, idle
and beside the busy thread. The laws alternate in one process (``--repeats``
rounds), so they see the same machine; the load average is printed before
and after. Laws: ``python``, ``native`` (the compiled law, which keeps the
GIL for its few microseconds) and ``native-release`` (the same, releasing
the GIL while it computes).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

import numpy as np

import toolkit
from toolkit.realtime import LoopOptions, RealtimeSettings, StandInArm, run_loop
from toolkit.sim.native_law import NativeLaw


def busy(stop: threading.Event, counter: list[int]) -> None:
    """Pure-Python work until ``stop``: it takes the GIL whenever it can."""
    n = 0
    while not stop.is_set():
        for i in range(1000):
            n += i * i % 7
        counter[0] += 1


def make_law(experiment, ctrl: str, name: str):
    """The law ``name`` runs as: the Python controller or its NativeLaw."""
    controller = toolkit.make_controller(experiment, ctrl)
    if name == "python":
        return controller
    return NativeLaw(controller, release_gil=name == "native-release")


def loop_run(experiment, law, args) -> list[str]:
    """The runner's report lines of one run against the stand-in."""
    settings = RealtimeSettings(priority=args.priority)
    options = LoopOptions(1000.0, args.duration, settings=settings)
    priority = None if args.priority is None else min(args.priority + 10, 99)
    with StandInArm(
        experiment.model, experiment.q0, experiment.v0, 1e-3, priority=priority
    ) as arm:
        result = run_loop(arm, law, experiment.reference, options, loop="python")
    lines = result.report.lines()
    if result.error is not None:
        lines.append(f"stopped: {result.error}")
    return lines


def law_only(experiment, law, calls: int = 3000) -> list[str]:
    """p50/p99/max of compute + advance alone [us], one call every 0.5 ms."""
    q_d, v_d, a_d = experiment.reference.at(0.0)
    times = np.empty(calls)

    def cycles() -> None:
        for k in range(calls):
            time.sleep(5e-4)
            start = time.perf_counter()
            law.compute(k * 1e-3, q_d, v_d, q_d, v_d, a_d)
            law.advance(1e-3, None)
            times[k] = time.perf_counter() - start

    worker = threading.Thread(target=cycles)
    worker.start()
    worker.join()
    p50, p99, most = (1e6 * x for x in np.percentile(times, [50, 99, 100]))
    return [f"law compute+advance p50/p99/max {p50:.1f}/{p99:.1f}/{most:.1f} us"]


def main() -> None:
    """Alternate the laws, print each run's report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--ctrl", default="ppsmc")
    parser.add_argument("--duration", type=float, default=10.0, help="[s]")
    parser.add_argument("--priority", type=int, help="SCHED_FIFO priority 1..99")
    parser.add_argument("--busy", action="store_true", help="a busy Python thread")
    parser.add_argument("--law-only", action="store_true", help="time the law alone")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--laws", default="python,native,native-release")
    parser.add_argument("--switch-interval", type=float, help="[s], for the run")
    args = parser.parse_args()
    if args.switch_interval is not None:
        sys.setswitchinterval(args.switch_interval)
    scenario = (
        toolkit.paper_scenario()
        if args.robot == "planar_2dof"
        else toolkit.robot_scenario(args.robot)
    )
    experiment = toolkit.prepare(scenario)
    print("load average", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(f"switch interval {sys.getswitchinterval() * 1e6:.0f} us")
    for _ in range(args.repeats):
        for name in args.laws.split(","):
            law = make_law(experiment, args.ctrl, name)
            stop, counter = threading.Event(), [0]
            worker = threading.Thread(target=busy, args=(stop, counter), daemon=True)
            if args.busy:
                worker.start()
            try:
                if args.law_only:
                    lines = law_only(experiment, law)
                else:
                    lines = loop_run(experiment, law, args)
            finally:
                stop.set()
            if args.busy:
                worker.join()
                lines.append(f"busy thread: {counter[0]} blocks of 1000 iterations")
            print(f"--- {args.robot} {args.ctrl}, {name} law, busy={args.busy}")
            print("\n".join(lines), flush=True)
    print("load average", " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
