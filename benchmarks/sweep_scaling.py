"""Throughput of a sweep: serial runs, batched chunks, and Dask workers.

Run: python benchmarks/sweep_scaling.py [--runs 128] [--duration 1] [--workers 1 2]

One sweep of ``--runs`` SMC runs (``smc.k2`` varied) on the paper arm is
timed, wall clock, as:

- ``serial``: one :func:`toolkit.study.run` per run after one ``prepare``
  (what calling circle_tracking in a loop costs, minus the start-up);
- ``chunks``: :func:`toolkit.sweep.execute` in this process, chunks of
  ``--chunk-size`` runs, each one batch (IK and base scenario per chunk);
- ``dask xN``: the same chunks on a local cluster of N single-threaded
  workers (start-up and imports excluded: timed from the first submit).

It prints runs per second and the speed-up over ``serial``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from toolkit.study import make_controller, paper_scenario, prepare, run
from toolkit.sweep import SweepSpec, dask_client, execute, make_chunks, parse_axis
from toolkit.task import Timing


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=128, help="runs in the sweep")
    parser.add_argument("--duration", type=float, default=1.0, help="per run [s]")
    parser.add_argument("--chunk-size", type=int, default=64, help="runs per chunk")
    parser.add_argument(
        "--workers", type=int, nargs="*", default=[1, 2], help="Dask worker counts"
    )
    args = parser.parse_args()
    values = ";".join(f"{k:.6g}" for k in np.linspace(2.0, 20.0, args.runs))
    spec = SweepSpec(
        ("smc",),
        (parse_axis(f"smc.k2={values}"),),
        (f"scenario.duration={args.duration}",),
    )
    base = spec.base_scenario()
    chunks = make_chunks(spec, base, spec.runs(), args.chunk_size)

    scenario = dataclasses.replace(paper_scenario(), timing=Timing(args.duration))
    start = time.perf_counter()
    experiment = prepare(scenario)
    for k in np.linspace(2.0, 20.0, args.runs):
        gains = dataclasses.replace(scenario.gains_for("smc"), k2=k)
        ex = dataclasses.replace(
            experiment, scenario=dataclasses.replace(scenario, gains={"smc": gains})
        )
        run(ex, make_controller(ex, "smc"))
    serial = time.perf_counter() - start

    def rows_counter():
        count = [0]

        def on_chunk(chunk, rows):
            count[0] += sum(r["status"] == "ok" for r in rows)

        return count, on_chunk

    results = [("serial", serial, args.runs)]
    count, on_chunk = rows_counter()
    start = time.perf_counter()
    execute(chunks, on_chunk)
    results.append(("chunks", time.perf_counter() - start, count[0]))
    for n in args.workers:
        with dask_client(workers=n) as client:
            client.run(__import__, "toolkit.sweep.runner")  # imports: start-up
            count, on_chunk = rows_counter()
            start = time.perf_counter()
            execute(chunks, on_chunk, client)
            results.append((f"dask x{n}", time.perf_counter() - start, count[0]))
    print(
        f"{args.runs} SMC runs of {args.duration:g} s, {len(chunks)} chunks of <= "
        f"{args.chunk_size}"
    )
    print(f"{'mode':<10}{'wall [s]':>10}{'runs/s':>10}{'vs serial':>11}{'ok':>6}")
    for name, wall, ok in results:
        print(
            f"{name:<10}{wall:>10.2f}{args.runs / wall:>10.1f}{serial / wall:>11.1f}"
            f"{ok:>6}"
        )


if __name__ == "__main__":
    main()
