"""Throughput of the batched simulator against its floor and the serial loop.

Run: python benchmarks/batch_throughput.py [--sizes 1 16 64 256] [--duration 1]

For each arm (the paper's planar arm and the Panda) and controller, this
prints the cost per run-step (one control period of one run) of:

- ``batch``: :func:`toolkit.sim.simulate_batch` over B runs with mixed gains,
  frame positions off (``batch+fk``: on, i.e. what the metrics need);
- ``floor``: the bare batched Pinocchio calls a step makes (one
  ``rneaInParallel`` and 4 ``abaInParallel`` over B states), timed alone;
- ``serial``: :func:`toolkit.sim.simulate`, one run at a time (frame positions
  included, as always there);

and the ratios batch/floor and serial/batch (the batch's speed-up per core),
all on the Python loop; then, when the native loop is built,

- ``nat1``, ``nat2``: the same batch on the native loop (toolkit/native) on 1
  and 2 threads (frame positions off), and ``nat2/nat1`` speed-up;
- ``cfloor``: the compiled floor, the same Pinocchio calls of one step made
  in C++ by the extension (one run, per step, timed between the native
  batches), and the ratios ``nat1/cfloor``
  (the native batch against it) and ``batch/nat1`` (the Python batch against
  the native one);
- ``cpu2/cpu1``: the CPU time of the native batch on 2 threads over 1 thread
  (1 when the second thread adds no work: the wall-time speed-up then depends
  only on whether the machine has a second core free).

Targets (paper arm, B >= 64): batch/floor <= 1.3, serial/batch >= 6; a batch
of 256 on 2 threads >= 1.8x one thread.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from functools import partial

import numpy as np
import pinocchio as pin

from toolkit import native
from toolkit.control import CONTROLLERS
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.loop import set_native_threads, using_loop
from toolkit.study import paper_scenario, prepare, robot_scenario
from toolkit.task import Timing


def best_of(repeats: int, work) -> float:
    """Best wall time [s] of ``repeats`` calls of ``work()`` on the Python loop.

    (``native_batch`` chooses the native loop inside.)
    """
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        with using_loop("python"):
            work()
        best = min(best, time.perf_counter() - start)
    return best


def floor(model, reference, size: int, repeats: int) -> float:
    """Best time [s] per step of rnea + 4 aba batched over ``size`` states."""
    pool = pin.ModelPool(model.model, 1)
    q = np.ascontiguousarray(np.repeat(reference.q[:1], size, axis=0))
    v = np.zeros((size, model.nv))
    a = np.zeros((size, model.nv))
    tau, acc = np.empty_like(a), np.empty_like(a)
    steps = len(reference.t)

    def work():
        for _ in range(steps):
            pin.rneaInParallel(1, pool, q.T, v.T, a.T, tau.T)
            for _ in range(4):
                pin.abaInParallel(1, pool, q.T, v.T, tau.T, acc.T)

    return best_of(repeats, work) / steps


def compiled_floor(model, reference, repeats: int) -> float:
    """Best time [s] per step of rnea + 4 aba in C++ (the extension's floor)."""
    ext = native.extension()
    text = model.model.saveToString()
    steps = len(reference.t)
    best = min(
        ext.floor_seconds(text, reference.q[0], reference.v[0], steps, 4)
        for _ in range(repeats)
    )
    return best / steps


def native_batch(cls, model, runs, threads: int) -> None:
    """One native batch on ``threads`` threads."""
    set_native_threads(threads)
    try:
        with using_loop("native"):
            simulate_batch(cls, model, runs, frame_positions=False)
    finally:
        set_native_threads(1)


def native_times(cls, model, reference, runs, repeats: int):
    """Best times [s] of a native batch on 1 and 2 threads, and of the floor.

    Returns the wall times, the CPU times and the compiled floor per step.
    The compiled floor and the two thread counts alternate within each
    repeat, so all three see the same machine; the CPU time
    (``time.process_time``, every thread of the process) is the work done,
    whether or not a second core was free.
    """
    wall, cpu = [np.inf, np.inf], [np.inf, np.inf]
    cfloor = np.inf
    for _ in range(repeats):
        cfloor = min(cfloor, compiled_floor(model, reference, 1))
        for i, threads in enumerate((1, 2)):
            start_cpu, start = time.process_time(), time.perf_counter()
            native_batch(cls, model, runs, threads)
            wall[i] = min(wall[i], time.perf_counter() - start)
            cpu[i] = min(cpu[i], time.process_time() - start_cpu)
    return wall, cpu, cfloor


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=[1, 16, 64, 256], help="batch sizes B"
    )
    parser.add_argument(
        "--duration", type=float, default=1.0, help="simulated time per run [s]"
    )
    parser.add_argument("--repeats", type=int, default=3, help="timings, best kept")
    parser.add_argument(
        "--ctrl", nargs="+", default=["smc", "ppsmc"], help="controllers to time"
    )
    parser.add_argument(
        "--robots", nargs="+", default=["planar_2dof", "panda"], help="arms"
    )
    args = parser.parse_args()
    print(
        f"{'arm':<12}{'ctrl':<7}{'B':>5}{'batch':>9}{'batch+fk':>10}{'floor':>8}"
        f"{'serial':>9}{'batch/floor':>13}{'serial/batch':>14}"
        f"{'nat1':>8}{'nat2':>8}{'nat2/nat1':>10}"
        f"{'cfloor':>8}{'nat1/cfloor':>12}{'batch/nat1':>11}{'cpu2/cpu1':>10}"
        "   [us per run-step]"
    )
    compiled = native.extension() is not None
    for robot in args.robots:
        base = paper_scenario() if robot == "planar_2dof" else robot_scenario(robot)
        scenario = dataclasses.replace(base, timing=Timing(args.duration))
        experiment = prepare(scenario)
        model, reference = experiment.model, experiment.reference
        steps = len(reference.t)
        for name in args.ctrl:
            cls = CONTROLLERS[name]
            serial_controller = cls(model, scenario.gains_for(name))
            serial = (
                best_of(
                    args.repeats,
                    partial(
                        simulate,
                        model,
                        serial_controller,
                        reference,
                        experiment.q0,
                        experiment.v0,
                    ),
                )
                / steps
            )
            for size in args.sizes:
                rng = np.random.default_rng(size)
                base_gains = scenario.gains_for(name)
                runs = [
                    RunInputs(
                        _scaled(base_gains, rng.uniform(0.9, 1.1)),
                        experiment.q0,
                        experiment.v0,
                        reference,
                    )
                    for _ in range(size)
                ]
                per_step = size * steps
                batch = (
                    best_of(
                        args.repeats,
                        partial(
                            simulate_batch, cls, model, runs, frame_positions=False
                        ),
                    )
                    / per_step
                )
                with_fk = best_of(1, partial(simulate_batch, cls, model, runs))
                with_fk /= per_step
                bare = floor(model, reference, size, args.repeats) / size
                nat1 = nat2 = cpu_ratio = cfloor = np.nan
                if compiled:
                    (nat1, nat2), (cpu1, cpu2), cfloor = native_times(
                        cls, model, reference, runs, args.repeats
                    )
                    nat1, nat2 = nat1 / per_step, nat2 / per_step
                    cpu_ratio = cpu2 / cpu1
                print(
                    f"{robot:<12}{name:<7}{size:>5}{batch * 1e6:>9.2f}"
                    f"{with_fk * 1e6:>10.2f}{bare * 1e6:>8.2f}{serial * 1e6:>9.2f}"
                    f"{batch / bare:>13.2f}{serial / batch:>14.1f}"
                    f"{nat1 * 1e6:>8.2f}{nat2 * 1e6:>8.2f}{nat1 / nat2:>10.2f}"
                    f"{cfloor * 1e6:>8.2f}{nat1 / cfloor:>12.2f}{batch / nat1:>11.2f}"
                    f"{cpu_ratio:>10.2f}"
                )


def _scaled(gains, factor: float):
    """The gains with every switching or reaching gain scaled by ``factor``."""
    changes = {
        name: np.asarray(getattr(gains, name)) * factor
        for name in ("k1", "k2", "k3", "k4", "k5", "k6", "kp", "kd", "k", "eta")
        if hasattr(gains, name)
    }
    return dataclasses.replace(gains, **changes)


if __name__ == "__main__":
    main()
