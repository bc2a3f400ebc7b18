"""docs/deploy.md's streaming-reference errors not printed by its benchmark.

Run: python docs/checks/streaming.py

On the Panda's 10 s circle: the largest q̈ error of ``StreamingReference``
against ``track_circle`` at the knots only (every 10 ms), and the largest
relative difference of the 10 s PPSMC and SMC closed loops' RMSE and
chattering index on the streamed reference against the precomputed one
(what ``tests/task/test_streaming_reference.py`` asserts to 1e-7).
"""

from __future__ import annotations

import dataclasses

import numpy as np

import toolkit
from toolkit.study import make_controller, prepare, robot_scenario
from toolkit.task import StreamingReference


def streamed(stream, times):
    """(q, q̇, q̈) of the stream at each time, one call each, in order."""
    values = [stream.at(float(t)) for t in times]
    return tuple(np.array([v[i] for v in values]) for i in range(3))


def main() -> None:
    """Print the knot error and the closed loops' differences."""
    experiment = prepare(robot_scenario("panda"))
    reference, scenario = experiment.reference, experiment.scenario
    q_init = np.array(scenario.start.posture or scenario.start.q0, dtype=float)
    stream = StreamingReference(
        experiment.model, scenario.robot.frame, scenario.path, q_init
    )
    q, v, a = streamed(stream, reference.t)
    knots = np.arange(0, len(reference.t), 10)
    knot_error = np.abs(a[knots] - reference.a[knots]).max()
    print(f"panda: q'' error at the knots {knot_error:.2g} rad/s^2")
    on_stream = dataclasses.replace(
        experiment, reference=dataclasses.replace(reference, q=q, v=v, a=a)
    )
    worst = {"rmse": 0.0, "chattering_index": 0.0}
    for law in ("ppsmc", "smc"):
        precomputed, on = (
            toolkit.run(e, make_controller(e, law)).metrics
            for e in (experiment, on_stream)
        )
        for field in worst:
            ours, theirs = getattr(on, field), getattr(precomputed, field)
            diff = max(abs(ours[k] / theirs[k] - 1) for k in theirs)
            worst[field] = max(worst[field], diff)
    for field, diff in worst.items():
        print(f"panda PPSMC and SMC on the stream: {field} within {diff:.2g} relative")


if __name__ == "__main__":
    main()
