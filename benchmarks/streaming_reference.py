"""Cost of the streaming reference per call against the precomputed reference.

Run: python benchmarks/streaming_reference.py [--duration 5] [--knot-step 0.01]
     [--priority 50] [--paced [--spin 2e-4]]

(``--priority``: time the calls under SCHED_FIFO, as a deployed loop runs,
so that other processes of a shared machine do not preempt them. ``--spin``:
the part of each period spent spinning before the call, as
``LoopOptions.spin``; a whole period, 1e-3, never sleeps, so no other
process runs on the core and evicts the loop's data between calls.)

For each arm: the wall time of ``StreamingReference.at(t)`` at every instant
of a 1 kHz loop, back to back or (``--paced``) once a period (median, p99,
max [µs]; the budget on the Panda is 50 µs median and 200 µs p99); beside it, in
the same run, the precomputed reference (``track_circle`` on the same grid,
its cost per sample, and ``JointTrajectory.at(t)`` per call) and the old
``OnlineCircleIK.sample`` (first second); then the largest difference of the
streamed (q, q̇, q̈) from ``track_circle``'s samples.
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from toolkit.realtime import RealtimeSettings, realtime_settings
from toolkit.robot import load_robot
from toolkit.study import paper_scenario, robot_scenario
from toolkit.task import OnlineCircleIK, track_circle
from toolkit.task.ik.stream import StreamingReference, StreamingSettings


def per_call(
    function, times: np.ndarray, period: float = 0.0, spin: float = 2e-4
) -> np.ndarray:
    """Wall time [µs] of ``function(t)`` for each t, garbage collector off.

    Back to back for ``period`` 0; else one call per period, paced like a
    loop (sleep, then spin to each deadline): on this shared virtual machine
    a call after a sleep is slower (cold caches), for every reference alike.
    """
    out = np.empty(len(times))
    clock, sleep = time.perf_counter, time.sleep
    gc.disable()
    try:
        origin = clock() + period
        for k, t in enumerate(times):
            deadline = origin + k * period
            wait = deadline - clock() - spin
            if period and wait > 0.0:
                sleep(wait)
            while clock() < deadline:
                pass
            start = clock()
            function(float(t))
            out[k] = clock() - start
    finally:
        gc.enable()
    return out * 1e6


def stats(us: np.ndarray) -> str:
    """Median, p99 and max of call times [µs]."""
    p50, p99 = np.percentile(us, [50, 99])
    return f"{p50:7.1f}{p99:8.1f}{us.max():8.0f}"


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="[s] streamed")
    parser.add_argument("--knot-step", type=float, default=0.01, help="H [s]")
    parser.add_argument(
        "--robots", nargs="+", default=["planar_2dof", "ur5", "panda"], help="arms"
    )
    parser.add_argument("--priority", type=int, help="SCHED_FIFO priority 1..99")
    parser.add_argument(
        "--paced", action="store_true", help="one call per ms, as in a 1 kHz loop"
    )
    parser.add_argument(
        "--spin", type=float, default=2e-4, help="[s] spun before each paced call"
    )
    args = parser.parse_args()
    with realtime_settings(RealtimeSettings(args.priority, freeze_gc=False)) as notes:
        for note in notes:
            print(note)
        table(args)


def table(args: argparse.Namespace) -> None:
    """Time and check each arm."""
    print(
        f"{'arm':<12}{'stream p50':>10}{'p99':>8}{'max':>8}  |{'track us':>9}"
        f"{'at() p50':>9}{'online p50':>11}  |{'dq':>9}{'dv':>9}{'da':>9}"
    )
    for robot in args.robots:
        scenario = paper_scenario() if robot == "planar_2dof" else robot_scenario(robot)
        model = load_robot(scenario.robot)
        frame, circle = scenario.robot.frame, scenario.path
        q_init = np.array(scenario.start.posture or scenario.start.q0, dtype=float)
        times = np.arange(round(args.duration * 1000) + 1) * 1e-3
        start = time.perf_counter()
        reference = track_circle(model, frame, circle, times, q_init)
        track_us = (time.perf_counter() - start) / len(times) * 1e6
        period = 1e-3 if args.paced else 0.0
        lookup = per_call(reference.at, times[:-1] + 0.5e-3, period, args.spin)
        online = OnlineCircleIK(model, frame, circle, q_init)
        online_us = per_call(
            online.sample, times[: min(len(times), 1000)], period, args.spin
        )
        settings = StreamingSettings(knot_step=args.knot_step)
        stream = StreamingReference(model, frame, circle, q_init, settings)
        streamed = per_call(stream.at, times, period, args.spin)
        check = StreamingReference(model, frame, circle, q_init, settings)
        values = [check.at(float(t)) for t in times]
        errors = [
            np.abs(np.array([v[i] for v in values]) - exact).max()
            for i, exact in enumerate((reference.q, reference.v, reference.a))
        ]
        print(
            f"{robot:<12}{stats(streamed)}  |{track_us:9.1f}"
            f"{np.median(lookup):9.1f}{np.median(online_us):11.1f}  |"
            + "".join(f"{e:9.1e}" for e in errors)
        )


if __name__ == "__main__":
    main()
