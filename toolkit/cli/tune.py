"""Tune one controller's gains by differential evolution, one batch per population.

The command-line program behind ``examples/tune_gains.py``. Its options and
``--json`` keys are a contract: extend, never rename.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence

from ..exceptions import ToolkitError
from ..outputs import check_output_file, write_text
from ..sweep.spec import SweepSpec
from ..sweep.tuning import TuningSpec, parse_bound, tune
from .terminal import fail, fix_negative_values, run_program

EPILOG = """\
examples:
  %(prog)s --ctrl smc --tune smc.k2=1:40 --tune smc.lam=1:30 --duration 2
  %(prog)s --ctrl ppsmc --tune ppsmc.c=10:200 --metric max_error.q1 --json out/t.json

The population of each generation (popsize x number of gains) is simulated
as one batch. A member that diverges or cannot start costs 1e6.

exit status: 0 when the search ran, 2 for bad input, 130 on Ctrl+C, 143 on
  SIGTERM.
"""


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """Command line of the program (a contract: extend, never rename)."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Tune a controller's gains to minimise a tracking metric.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--ctrl", default="smc", help="controller (default: smc)")
    parser.add_argument(
        "--tune",
        action="append",
        default=[],
        metavar="KEY=LOW:HIGH",
        help="a per-joint gain and its search interval (repeatable)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a gain or scenario parameter, as circle_tracking --set",
    )
    parser.add_argument("--robot", default="planar_2dof", help="robot or URDF")
    parser.add_argument(
        "--duration", type=float, help="simulated time [s] (default: 10)"
    )
    parser.add_argument("--dt", type=float, help="control period [s]")
    parser.add_argument(
        "--metric", default="rmse.x", help="metric to minimise (default: rmse.x)"
    )
    parser.add_argument(
        "--popsize", type=int, default=8, help="population per gain (default: 8)"
    )
    parser.add_argument(
        "--maxiter", type=int, default=10, help="generations at most (default: 10)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    parser.add_argument("--json", help="write the best gains and cost here")
    return parser


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the search; 0 when it ran, 2 on bad input."""
    parser = build_parser(prog)
    args = parser.parse_args(fix_negative_values(argv, ("--set", "--tune")))
    try:
        fixed = [
            f"scenario.{name}={value!r}"
            for name, value in (("duration", args.duration), ("dt", args.dt))
            if value is not None
        ]
        sweep = SweepSpec((args.ctrl,), (), (*fixed, *args.overrides), args.robot)
        spec = TuningSpec(
            sweep,
            tuple(parse_bound(text) for text in args.tune),
            args.metric,
            args.popsize,
            args.maxiter,
            args.seed,
        )
        if args.json is not None:
            args.json = check_output_file(args.json, "--json")
        members = spec.popsize * len(spec.bounds)
        print(
            f"tuning {spec.controller} on {sweep.robot}: {len(spec.bounds)} gains, "
            f"{members} runs per generation (one batch each), metric {spec.metric}"
        )
        start = time.perf_counter()

        def report(generation: int, cost: float) -> None:
            print(f"generation {generation}: best {spec.metric} = {cost:.4e}")

        result = tune(spec, report)
    except ToolkitError as err:
        return fail(err)
    elapsed = time.perf_counter() - start
    sets = " ".join(f"--set {a}" for a in (*sweep.fixed, *result.assignments))
    print(
        f"best {spec.metric} = {result.cost:.4e} with "
        f"{' '.join(result.assignments)} ({result.evaluations} runs in "
        f"{result.generations} batches, {elapsed:.1f} s)"
    )
    print(
        f"check: python examples/circle_tracking.py --ctrl {args.ctrl} {sets} "
        "--no-viewer"
    )
    if args.json is not None:
        document = {
            "controller": spec.controller,
            "robot": sweep.robot,
            "set": list(sweep.fixed),
            "metric": spec.metric,
            "bounds": {b.key: [b.low, b.high] for b in spec.bounds},
            "best": result.best,
            "cost": result.cost,
            "evaluations": result.evaluations,
            "generations": result.generations,
        }
        write_text(args.json, json.dumps(document, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def entry_point() -> None:
    """Console-script entry: SIGTERM and Ctrl+C end the program cleanly."""
    run_program(main, "")


if __name__ == "__main__":
    entry_point()
