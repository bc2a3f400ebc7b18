"""Per-step cost of the closed loop against the bare Pinocchio calls it makes.

Run: python benchmarks/step_cost.py [--repeats 5] [--substeps 1] [--velocity exact]

For each controller on the paper scenario this prints the wall time per
control step of ``simulate`` (controller + RK4 plant + logging), the time of
the Pinocchio calls that step makes (one ``rnea`` for the controller, 4 x
substeps ``aba`` for the plant) timed bare in a loop, their ratio, and the
real-time factor (simulated seconds per wall second). IK is done once before
timing and is not included. Targets: ratio <= 3, real-time factor >= 50.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pinocchio as pin

from toolkit.control import PAPER_CONTROLLERS
from toolkit.sim import LoopConditions, PinocchioPlant, Sensing, simulate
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
    loop = LoopConditions(sensing=Sensing(args.velocity))
    scenario = dataclasses.replace(
        paper_scenario(), timing=Timing(10.0, 1e-3, args.substeps)
    )
    experiment = prepare(scenario)
    model, reference = experiment.model, experiment.reference
    steps = len(reference.t)
    bare = bare_pinocchio(model, reference, args.substeps, args.repeats)
    print(
        f"paper scenario: {steps} control steps, T = {scenario.timing.duration:g} s, "
        f"Ts = {scenario.timing.dt:g} s, RK4 x{args.substeps}; "
        f"velocity {args.velocity}; best of {args.repeats}"
    )
    print(
        f"bare Pinocchio calls per step (rnea + {4 * args.substeps} aba): "
        f"{bare * 1e6:.2f} us\n"
    )
    print(f"{'controller':<11}{'us/step':>9}{'ratio':>8}{'real-time x':>13}")
    for name in PAPER_CONTROLLERS:
        controller = make_controller(experiment, name)
        best = np.inf
        for _ in range(args.repeats):
            start = time.perf_counter()
            simulate(
                PinocchioPlant(model, args.substeps),
                controller,
                reference,
                experiment.q0,
                experiment.v0,
                loop,
            )
            best = min(best, time.perf_counter() - start)
        per_step = best / steps
        print(
            f"{name:<11}{per_step * 1e6:>9.2f}{per_step / bare:>8.2f}"
            f"{scenario.timing.duration / best:>13.1f}"
        )


if __name__ == "__main__":
    main()
