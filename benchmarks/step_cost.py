"""Per-step cost of the closed loop, Python and native, against the two floors.

Run: python benchmarks/step_cost.py [--repeats 5] [--substeps 1] [--velocity exact]

For each controller on the paper scenario this prints the wall time per
control step of ``simulate`` (controller + RK4 plant + logging) on the Python
loop and on the native loop (toolkit/native, when built), against the
Pinocchio calls a step makes (one ``rnea`` for the controller, 4 x substeps
``aba`` for the plant) timed bare from Python (the Python floor) and in C++
by the extension itself (the compiled floor), all in this one process, with
the ratios (each step over the compiled floor, the Python step over the
Python floor, the Python step over the native one) and the real-time
factors (simulated seconds per wall second).
IK is done once before timing and is not included. Targets: native within
1.5x the compiled floor; real-time factor >= 50.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pinocchio as pin

from toolkit import native
from toolkit.control import PAPER_CONTROLLERS
from toolkit.sim import LoopConditions, PinocchioPlant, Sensing, simulate
from toolkit.sim.loop import using_loop
from toolkit.sim.sensing import VELOCITY_SOURCES
from toolkit.study import make_controller, paper_scenario, prepare
from toolkit.task import Timing


def bare_pinocchio(model, reference, substeps: int, repeats: int) -> float:
    """Best wall time [s] per step of rnea + 4 * substeps aba, called bare."""
    md, dd = model.model, model.data
    qs, vs, acc = reference.q, reference.v, reference.a
    rnea, aba = pin.rnea, pin.aba
    calls = range(4 * substeps)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(len(qs)):
            q, v = qs[k], vs[k]
            tau = rnea(md, dd, q, v, acc[k])
            for _ in calls:
                aba(md, dd, q, v, tau)
        best = min(best, time.perf_counter() - start)
    return best / len(qs)


def compiled_floor(model, reference, substeps: int, repeats: int) -> float:
    """Best wall time [s] per step of rnea + 4 * substeps aba, in C++."""
    ext = native.extension()
    text = model.model.saveToString()
    steps = len(reference.t)
    best = np.inf
    for _ in range(repeats):
        seconds = ext.floor_seconds(
            text, reference.q[0], reference.v[0], steps, 4 * substeps
        )
        best = min(best, seconds)
    return best / steps


def step_time(experiment, name, loop, substeps, repeats, conditions) -> float:
    """Best wall time [s] per control step of ``simulate`` on ``loop``."""
    model, reference = experiment.model, experiment.reference
    controller = make_controller(experiment, name)
    best = np.inf
    with using_loop(loop):
        for _ in range(repeats):
            start = time.perf_counter()
            result = simulate(
                PinocchioPlant(model, substeps),
                controller,
                reference,
                experiment.q0,
                experiment.v0,
                conditions,
            )
            best = min(best, time.perf_counter() - start)
    assert result.loop == loop, (result.loop, loop)
    return best / len(reference.t)


def main() -> None:
    """Print the benchmark table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repeats", type=int, default=5, help="timings per figure, best kept"
    )
    parser.add_argument(
        "--substeps", type=int, default=1, help="RK4 steps per control period"
    )
    parser.add_argument(
        "--velocity",
        default="exact",
        choices=VELOCITY_SOURCES,
        help="the controller's velocity: exact, or estimated from q (levant, fd)",
    )
    args = parser.parse_args()
    conditions = LoopConditions(sensing=Sensing(args.velocity))
    scenario = dataclasses.replace(
        paper_scenario(), timing=Timing(10.0, 1e-3, args.substeps)
    )
    experiment = prepare(scenario)
    model, reference = experiment.model, experiment.reference
    steps, duration = len(reference.t), scenario.timing.duration
    bare = bare_pinocchio(model, reference, args.substeps, args.repeats)
    compiled = native.extension() is not None and args.velocity == "exact"
    print(
        f"paper scenario: {steps} control steps, T = {duration:g} s, "
        f"Ts = {scenario.timing.dt:g} s, RK4 x{args.substeps}; "
        f"velocity {args.velocity}; best of {args.repeats}"
    )
    print(
        f"Python floor (rnea + {4 * args.substeps} aba called from Python): "
        f"{bare * 1e6:.2f} us per step"
    )
    floor = np.nan
    if compiled:
        floor = compiled_floor(model, reference, args.substeps, args.repeats)
        print(
            f"compiled floor (the same calls in C++): {floor * 1e6:.2f} us per step; "
            f"Python floor / compiled floor {bare / floor:.2f}"
        )
    else:
        print(f"no native loop: {native.unavailable() or 'velocity estimated'}")
    print(
        f"\n{'controller':<11}{'python us':>10}{'native us':>10}{'py/floor':>9}"
        f"{'nat/floor':>10}{'py/pyfloor':>11}{'py x rt':>9}{'nat x rt':>9}"
        f"{'py/nat':>8}"
    )
    for name in PAPER_CONTROLLERS:
        py = step_time(
            experiment, name, "python", args.substeps, args.repeats, conditions
        )
        nat = np.nan
        if compiled:
            nat = step_time(
                experiment, name, "native", args.substeps, args.repeats, conditions
            )
        print(
            f"{name:<11}{py * 1e6:>10.2f}{nat * 1e6:>10.2f}{py / floor:>9.2f}"
            f"{nat / floor:>10.2f}{py / bare:>11.2f}"
            f"{duration / (py * steps):>9.1f}{duration / (nat * steps):>9.1f}"
            f"{py / nat:>8.2f}"
        )


if __name__ == "__main__":
    main()
