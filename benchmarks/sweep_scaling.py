"""Throughput of one sweep: serial simulate, batched in one process, Dask workers.

Run: python benchmarks/sweep_scaling.py [--runs 1000] [--duration 2]
     [--workers 1 2] [--chunk-size 64] [--skip-serial]

The issue's benchmark: one sweep of ``--runs`` runs on the paper scenario
(``--duration`` s each; default 1,000 runs of 2 s), the three paper
controllers in turn with their switching gain varied (``smc.k2``,
``ftsmc.k4``, ``ppsmc.k6``), timed wall clock as:

- ``serial``: :func:`toolkit.sim.simulate` once per run, after one
  ``prepare``, plus the same metrics (what circle_tracking in a loop costs,
  minus start-up);
- ``batched``: :func:`toolkit.sweep.execute` in this process, chunks of
  ``--chunk-size`` runs, each one ``simulate_batch`` call, rows with
  metrics;
- ``dask xN``: the same chunks on a local cluster of N single-threaded
  worker processes (cluster start-up excluded: timed from the first
  submit, after the workers imported the toolkit).

It prints runs per second and the ratios (batched / serial, and each
worker count against one worker). Shrink it with ``--runs`` and
``--duration``; ``--serial-runs`` times the serial loop on fewer runs and
scales it (the serial loop is the slow one).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from toolkit.study import make_controller, prepare
from toolkit.study.metrics import evaluate
from toolkit.sweep import (
    Axis,
    SweepSpec,
    dask_client,
    execute,
    make_chunks,
    scenario_of,
)

#: The switching gain varied per controller.
VARIED = {"smc": "k2", "ftsmc": "k4", "ppsmc": "k6"}


def sweep(runs: int, duration: float) -> SweepSpec:
    """The benchmark's sweep: ``runs`` runs over the three paper controllers."""
    counts = [runs // 3 + (i < runs % 3) for i in range(3)]
    axes = tuple(
        Axis(f"{name}.{gain}", tuple(float(v) for v in np.linspace(2.0, 40.0, count)))
        for (name, gain), count in zip(VARIED.items(), counts)
    )
    return SweepSpec(tuple(VARIED), axes, (("scenario.duration", duration),))


def serial(spec: SweepSpec, count: int) -> float:
    """Seconds for ``count`` runs, one ``simulate`` + metrics each."""
    import dataclasses

    from toolkit.sim import PinocchioPlant, simulate

    base = spec.base_scenario()
    runs = spec.runs()[:: max(len(spec.runs()) // count, 1)][:count]
    start = time.perf_counter()
    experiment = prepare(scenario_of(spec, base, runs[0]))
    for run in runs:
        sc = scenario_of(spec, base, run)
        ex = dataclasses.replace(experiment, scenario=sc)
        controller = make_controller(ex, run.controller)
        plant = ex.plant_conditions
        with np.errstate(all="ignore"):
            result = simulate(
                PinocchioPlant(
                    plant.model, sc.timing.substeps, plant.disturbance, plant.friction
                ),
                controller,
                ex.reference,
                ex.q0,
                ex.v0,
                ex.loop_conditions,
            )
        if not result.diverged:
            evaluate(result, ex.model, sc.axes)
    return time.perf_counter() - start


def main() -> None:
    """Print the table and the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs in the sweep")
    parser.add_argument("--duration", type=float, default=2.0, help="per run [s]")
    parser.add_argument("--chunk-size", type=int, default=64, help="runs per chunk")
    parser.add_argument(
        "--workers", type=int, nargs="*", default=[1, 2], help="Dask worker counts"
    )
    parser.add_argument(
        "--serial-runs",
        type=int,
        help="time the serial loop on this many runs and scale (default: all)",
    )
    args = parser.parse_args()
    spec = sweep(args.runs, args.duration)
    total = spec.size
    base = spec.base_scenario()
    chunks = make_chunks(spec, base, spec.runs(), args.chunk_size)
    print(
        f"{total} runs of {args.duration:g} s (paper scenario; SMC, FTSMC, PPSMC, "
        f"switching gain varied), {len(chunks)} chunks of <= {args.chunk_size}; "
        f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}",
        flush=True,
    )
    results: list[tuple[str, float, int | None]] = []
    count = total if args.serial_runs is None else min(args.serial_runs, total)
    wall = serial(spec, count) * total / count
    results.append(("serial" + ("" if count == total else f" ({count}, scaled)"),
                    wall, None))  # fmt: skip
    print(f"serial done: {wall:.1f} s", flush=True)

    def counter():
        done = [0]

        def on_chunk(chunk, rows):
            done[0] += sum(r["status"] != "failed" for r in rows)

        return done, on_chunk

    done, on_chunk = counter()
    start = time.perf_counter()
    execute(chunks, on_chunk)
    results.append(("batched", time.perf_counter() - start, done[0]))
    print(f"batched done: {results[-1][1]:.1f} s", flush=True)
    for n in args.workers:
        with dask_client(workers=n) as client:
            client.run(__import__, "toolkit.sweep.runner")  # imports: start-up
            done, on_chunk = counter()
            start = time.perf_counter()
            execute(chunks, on_chunk, client)
            results.append((f"dask x{n}", time.perf_counter() - start, done[0]))
        print(f"dask x{n} done: {results[-1][1]:.1f} s", flush=True)
    print(f"{'mode':<22}{'wall [s]':>10}{'runs/s':>10}{'vs serial':>11}{'rows':>6}")
    for name, t, rows in results:
        print(
            f"{name:<22}{t:>10.2f}{total / t:>10.1f}{results[0][1] / t:>11.2f}"
            f"{'' if rows is None else rows:>6}"
        )
    times = dict((name, t) for name, t, _ in results)
    print(f"batched / serial: {results[0][1] / times['batched']:.2f}x (target >= 5)")
    if "dask x1" in times:
        for n in args.workers:
            if n != 1:
                ratio = times["dask x1"] / times[f"dask x{n}"]
                target = " (target >= 1.8)" if n == 2 else ""
                print(f"dask x{n} / dask x1: {ratio:.2f}x{target}")


if __name__ == "__main__":
    main()
