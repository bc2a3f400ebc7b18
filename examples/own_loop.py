"""Drive a controller from your own fixed-rate loop, as on a real arm.

MuJoCo stands in for the robot (``pip install -e ".[mujoco]"``); on hardware,
``plant.reset``/``plant.step`` become "read the encoders" and "send the
torque". The loop asks the reference for (q_d, q̇_d, q̈_d) at its own times,
so it can run at another rate than the reference's grid or, with
``--realtime``, read t from the wall clock (with its jitter) and sleep to the
next deadline. It prints the JSON entry of its logs, the shape of
``circle_tracking.py --json``'s results.

    python examples/own_loop.py --ctrl ppsmc
    python examples/own_loop.py --ctrl smc --rate 500 --realtime --duration 2
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from toolkit.exceptions import BoundViolation
from toolkit.mujoco import MuJoCoPlant
from toolkit.study import entry_from_logs, make_controller, paper_scenario, prepare


def main(argv: list[str] | None = None) -> int:
    """Run the loop and print its metrics as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ctrl", default="ppsmc", help="controller (default: ppsmc)")
    parser.add_argument("--rate", type=float, default=1000.0, help="loop rate [Hz]")
    parser.add_argument("--duration", type=float, default=10.0, help="[s], <= 10")
    parser.add_argument(
        "--realtime", action="store_true", help="pace on the wall clock, t from it"
    )
    args = parser.parse_args(argv)
    experiment = prepare(paper_scenario())
    reference = experiment.reference
    controller = make_controller(experiment, args.ctrl)
    plant = MuJoCoPlant(experiment.model)
    q, v = experiment.q0, experiment.v0
    plant.reset(q, v)
    period, end = 1.0 / args.rate, min(args.duration, float(reference.t[-1]))
    log: dict[str, list] = {"t": [], "q": [], "v": [], "tau": [], "bound": []}
    divergence, late, k, start = None, 0, 0, time.perf_counter()
    while True:
        t = time.perf_counter() - start if args.realtime and k else k * period
        if t > end:
            break
        q_d, v_d, a_d = reference.at(t)
        try:
            tau, _, bound = controller.compute(t, q, v, q_d, v_d, a_d)
        except BoundViolation as err:  # the law is undefined: stop the arm
            divergence = err
            break
        for name, value in zip(log, (t, q, v, tau, bound)):
            log[name].append(value)
        k += 1
        deadline = min(k * period, end)
        if deadline <= t and t < end:  # this cycle overran: count it, go on
            late += 1
            k = math.floor(t / period) + 1  # the next deadline still ahead
            deadline = min(k * period, end)
        if deadline <= t:  # at the end of the run
            break
        controller.advance(deadline - t)  # a stateful law's state, held as tau
        q, v = plant.step(t, tau, deadline - t)  # the robot moves until then
        if args.realtime:
            wait = start + deadline - time.perf_counter()
            time.sleep(max(wait, 0.0))
    bounds = log.pop("bound")  # PPSMC's δψ(t) per instant, else None
    arrays = {name: np.array(values) for name, values in log.items()}
    entry = entry_from_logs(
        experiment.model,
        reference,
        **arrays,
        axes=experiment.scenario.axes,
        bound=None if bounds[0] is None else np.array(bounds),
        divergence=divergence,
    )
    steps = len(arrays["t"])
    ended = f"stopped at t = {t:.3f} s: {divergence}" if divergence else "completed"
    print(
        f"{args.ctrl}: {steps} steps at {args.rate:g} Hz, {late} late cycles "
        f"(skipped to the next deadline), {ended}",
        file=sys.stderr,
    )
    print(json.dumps(entry, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
