"""Tune one controller's gains by differential evolution, one batch per population.

The command-line program behind ``examples/tune_gains.py``. Its options and
``--json`` keys are a contract: extend, never rename.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import shlex
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ..control.observer import SUFFIX
from ..exceptions import InvalidParameter, ToolkitError, UnreachableTarget
from ..outputs import check_output_file, write_text
from ..study.experiment import prepare
from ..study.parameters import ParameterError, with_parameters
from ..study.scenario import robot_model
from ..sweep.execution import dask_client
from ..sweep.results import EE_RMSE, numeric_metrics
from ..sweep.tuning import PENALTY, Evaluator, TuningSpec, tune
from .grammar import parse_bound, parse_sample, sample_text
from .parsing import format_assignment, format_value, parse_assignment
from .scenario_options import add_options, sweep_spec, timing_values
from .sweep import check_execution, observed_names
from .terminal import add_execution_options, fail, fix_negative_values, run_program
from .workers import starting_workers

EPILOG = """\
examples:
  %(prog)s --ctrl smc --tune smc.k2=1:40 --tune smc.lam=1:30 --duration 2
  %(prog)s --ctrl ppsmc --tune ppsmc.c=10:200 --torque-limit 50 --duration 2
  %(prog)s --ctrl smc --observer dob --tune smc.k2=1:40 \\
      --tune observer.gain=5:200 --torque-limit 50 --duration 2
  %(prog)s --ctrl smc --tune smc.k2=1:40 --torque-limit 50 \\
      --sample scenario.payload=uniform:0:1 --samples 8 --quantile 0.9

Objective: --metric (default rmse.ee, the Cartesian RMSE: the norm of the
per-axis RMSEs, sqrt(mean |e|^2) of the frame's position error [m]) plus
--chattering-weight x the mean chattering index [N m/s]. settling_time_s of
a run that never settles counts as the duration plus its rmse.ee.

Constraints: the run starts, does not diverge, has no bound violation
(PPSMC), and peak |tau| <= --torque-limit (the simulation saturates there
too) or the URDF limits (--saturate). A violated run costs 1e6 x (1 + v),
v >= 1 ordered by the violation, so the evolution still ranks it.

Robust tuning: --sample KEY=DIST --samples N (as the sweep) runs every
member on N drawn conditions; its cost is the worst case, or --quantile Q.

Each generation's population (popsize x number of gains, x N conditions)
is split into batches over the Dask workers (--workers, --scheduler as
the sweep; --workers 0 runs in this process). The same --seed gives the
same result.

exit status: 0 when the search found feasible gains, 1 when it found none
  (every candidate penalised) or writing --json failed after the search,
  2 for bad input or an unreachable scheduler, 130 on Ctrl+C, 143 on SIGTERM.
--maxiter counts populations, the initial one included (--maxiter 3: three
generations). A gain tuned onto its search bound is flagged (a warning line
and the JSON's on_bound). The check: command runs the tuned gains with
circle tracking as this program was run (python examples/circle_tracking.py
from the example, smc-circle-tracking from the smc-tune console script).
"""

#: Columns of the before/after metrics in the JSON document and the table.
SHOWN = (EE_RMSE, "settling_time_s", "bound_violations", "diverged_at_s")


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """Command line of the program (a contract: extend, never rename)."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Tune a controller's gains to minimise a tracking metric "
        "under a torque budget.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--ctrl", default="smc", help="controller (default: smc)")
    parser.add_argument(  # as circle_tracking's --observer
        "--observer",
        default="none",
        choices=("none", "dob"),
        help="dob: tune the law with the disturbance observer (as --ctrl "
        "<law>+dob); --tune observer.gain=LOW:HIGH [1/s] tunes its gain "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--tune",
        action="append",
        default=[],
        metavar="KEY=LOW:HIGH",
        help="a per-joint gain and its search interval (repeatable)",
    )
    add_options(parser, "tune", "--set", "--robot", "--duration", "--dt")
    parser.add_argument(
        "--metric",
        default=EE_RMSE,
        help="metric to minimise: a results column (default: %(default)s, the "
        "Cartesian RMSE [m]; also rmse.x, settling_time_s, max_error.q1, ...)",
    )
    parser.add_argument(
        "--chattering-weight",
        type=float,
        default=0.0,
        help="add W x the mean chattering index [N m/s] to the metric (default: 0)",
    )
    parser.add_argument(
        "--torque-limit",
        type=float,
        help="torque budget [N m]: saturate there and require peak |tau| <= it",
    )
    parser.add_argument(
        "--saturate",
        action="store_true",
        help="saturate at the URDF effort limits and require peak |tau| <= them",
    )
    parser.add_argument(
        "--no-saturation",
        action="store_true",
        help="with --torque-limit or --saturate: simulate without saturating and "
        "require the commanded peak |tau| <= the budget (gains that never saturate)",
    )
    parser.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="KEY=DIST",
        help="robust tuning: a Monte Carlo condition, as the sweep's --sample",
    )
    parser.add_argument(
        "--samples", type=int, help="conditions drawn per member (default: 1)"
    )
    parser.add_argument(
        "--sample-seed", type=int, help="seed of the draws (default: --seed)"
    )
    parser.add_argument(
        "--quantile",
        type=float,
        help="robust cost: this quantile over the conditions (default: worst)",
    )
    parser.add_argument(
        "--popsize", type=int, default=8, help="population per gain (default: 8)"
    )
    parser.add_argument(
        "--maxiter",
        type=int,
        default=10,
        help="generations at most, the initial population included (default: 10)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    add_execution_options(parser)
    parser.add_argument(
        "--chunk-size",
        type=int,
        help="most runs per batch (default: a population split evenly over the "
        "workers)",
    )
    parser.add_argument("--json", help="write the best gains and cost here")
    return parser


def build_spec(args: argparse.Namespace) -> TuningSpec:
    """The tuning the options describe.

    Raises:
        InvalidParameter: one line naming the option and the problem.
    """
    fixed = (
        *timing_values(args),
        *(parse_assignment(text) for text in args.overrides),
    )
    controllers: tuple[str, ...] = (args.ctrl,)
    if args.observer == "dob":
        controllers = observed_names(controllers)
    kwargs: dict[str, Any] = {"controllers": controllers, "fixed": fixed}
    kwargs["robot"] = args.robot
    if args.sample:
        kwargs["distributions"] = tuple(parse_sample(t) for t in args.sample)
        kwargs["samples"] = 1 if args.samples is None else args.samples
        kwargs["seed"] = args.seed if args.sample_seed is None else args.sample_seed
    elif args.samples is not None and args.samples != 1:
        raise InvalidParameter("--samples needs at least one --sample KEY=DIST")
    elif args.sample_seed is not None:
        raise InvalidParameter("--sample-seed needs at least one --sample KEY=DIST")
    for key, _ in fixed:
        if key in ("scenario.torque_limit", "scenario.saturate"):
            raise InvalidParameter(
                "tuning: give the budget with --torque-limit or --saturate, not "
                "--set scenario.torque_limit/saturate (it is also a constraint)"
            )
    seed_option = "--seed" if args.sample_seed is None else "--sample-seed"
    sweep = sweep_spec(kwargs, seed_option)
    if args.chunk_size is not None and args.chunk_size < 1:
        raise InvalidParameter(f"--chunk-size must be >= 1, got {args.chunk_size}")
    check_execution(args.workers, args.connect_timeout)
    _check_settings(args)
    if not args.tune:
        raise InvalidParameter("give at least one --tune KEY=LOW:HIGH")
    bounds = tuple(parse_bound(text) for text in args.tune)
    try:
        return TuningSpec(
            sweep,
            bounds,
            args.metric,
            args.popsize,
            args.maxiter,
            args.seed,
            args.chattering_weight,
            args.torque_limit,
            args.saturate,
            args.quantile,
            not args.no_saturation,
        )
    except InvalidParameter as err:
        raise InvalidParameter(f"--tune {err}") from None


@contextlib.contextmanager
def _client(args: argparse.Namespace) -> Iterator[Any]:
    if args.workers == 0 and args.scheduler is None:
        yield None
        return
    with dask_client(
        args.scheduler, args.workers, args.connect_timeout, starting_workers
    ) as client:
        yield client


def with_option(spec: TuningSpec, err: ParameterError) -> InvalidParameter:
    """A rejected value's error with the option it came from."""
    if err.key in {b.key for b in spec.bounds}:
        option = "--tune"
    elif err.key in spec.sweep.sampled_keys:
        option = "--sample"
    else:
        option = "--set"
    value = format_value(err.value)
    return InvalidParameter(f"{option} {err.key}={value}: {err.reason}")


def _check_settings(args: argparse.Namespace) -> None:
    """The tuning's own numbers, checked with their options."""
    for option, value in (("--popsize", args.popsize), ("--maxiter", args.maxiter)):
        if value < 1:
            raise InvalidParameter(f"{option} must be an integer >= 1")
    weight = args.chattering_weight
    if not (math.isfinite(weight) and weight >= 0):
        raise InvalidParameter(
            f"--chattering-weight must be finite and >= 0, got {weight:g}"
        )
    limit = args.torque_limit
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise InvalidParameter(
            f"--torque-limit must be positive and finite, got {limit:g}"
        )
    if args.quantile is not None and not 0 < args.quantile <= 1:
        raise InvalidParameter(f"--quantile must be in (0, 1], got {args.quantile:g}")
    if args.no_saturation and limit is None and not args.saturate:
        raise InvalidParameter("--no-saturation needs --torque-limit or --saturate")


def _check_metric(spec: TuningSpec) -> None:
    """``--metric`` is a numeric metric of this arm (before the search)."""
    base = spec.sweep.base_scenario()
    metrics = numeric_metrics(list(base.axes), robot_model(base.robot).nv)
    if spec.metric not in metrics:
        raise InvalidParameter(
            f"--metric {spec.metric}: not a numeric metric of this arm; "
            f"metrics: {', '.join(metrics)}"
        )


def _check_nominal(spec: TuningSpec) -> None:
    """The scenario to tune on prepares, before the search (not after it).

    The base scenario with the fixed values (``--set``, ``--duration``, ...)
    is prepared once as every member's runs would be: a path out of reach,
    an orientation the arm cannot hold or a start that does not fit is
    refused here, in one line, instead of every member failing and the
    search ending on "no feasible gains".

    Raises:
        ParameterError: a fixed value its object rejects.
        UnreachableTarget, InvalidParameter: the scenario does not prepare.
    """
    sweep = spec.sweep
    scenario = with_parameters(sweep.base_scenario(), sweep.fixed)
    try:
        prepare(scenario)
    except (UnreachableTarget, InvalidParameter) as err:
        raise type(err)(f"the scenario to tune does not run: {err}") from None


def set_texts(assignments: Sequence[tuple[str, Any]]) -> list[str]:
    """Typed ``(key, value)`` pairs as ``KEY=VALUE`` text for ``--set``."""
    return [format_assignment(key, value) for key, value in assignments]


def circle_tracking_program(argv0: str | None = None) -> list[str]:
    """How to run circle tracking the way this program was run.

    From the example (``python examples/tune_gains.py``, a
    ``circle_tracking.py`` beside it): ``python examples/circle_tracking.py``;
    otherwise (the ``smc-tune`` console script of a pip install):
    ``smc-circle-tracking``.
    """
    script = Path(sys.argv[0] if argv0 is None else argv0)
    beside = script.with_name("circle_tracking.py")
    if script.name == "tune_gains.py" and beside.is_file():
        return ["python", str(beside)]
    return ["smc-circle-tracking"]


def check_command(
    spec: TuningSpec, assignments: Sequence[str], program: Sequence[str] = ()
) -> list[str]:
    """Circle-tracking arguments that run the tuned gains on the scenario.

    ``program`` starts the command (default: :func:`circle_tracking_program`).
    """
    law = spec.controller.removesuffix(SUFFIX)
    words = [*(program or circle_tracking_program()), "--ctrl", law]
    if law != spec.controller:
        words += ["--observer", "dob"]
    if spec.sweep.robot != "planar_2dof":
        words += ["--robot", spec.sweep.robot]
    if spec.clip and spec.torque_limit is not None:
        words += ["--torque-limit", f"{float(spec.torque_limit)!r}"]
    elif spec.clip and spec.saturate:
        words.append("--saturate")
    for assignment in (*set_texts(spec.sweep.fixed), *assignments):
        words += ["--set", assignment]
    return [*words, "--no-viewer"]


def _metrics(row: dict) -> dict[str, Any]:
    return {
        k: v
        for k, v in row.items()
        if k == "status"
        or k in ("bound_violations", "diverged", "diverged_at_s", "error")
        or k.startswith(("rmse.", "max_error.", "peak_torque.", "chattering_index."))
        or k == "settling_time_s"
    }


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the search; 0 feasible, 1 infeasible or a failed write, 2 bad input."""
    parser = build_parser(prog)
    args = parser.parse_args(fix_negative_values(argv, ("--set", "--tune", "--sample")))
    try:
        spec = build_spec(args)
        _check_metric(spec)
        _check_nominal(spec)
        if args.json is not None:
            args.json = check_output_file(args.json, "--json")
        sweep = spec.sweep
        members = spec.popsize * len(spec.bounds)
        conditions = sweep.samples if sweep.monte_carlo else 1
        robust = ""
        if sweep.monte_carlo:
            how = "worst case" if spec.quantile is None else f"q{spec.quantile:g}"
            robust = f" x {conditions} conditions ({how})"
        budget = (
            f"peak |tau| <= {spec.torque_limit:g} N m"
            if spec.torque_limit is not None
            else "peak |tau| <= URDF limits"
            if spec.saturate
            else "no torque budget"
        )
        if not spec.clip:
            budget = f"commanded {budget} (not saturated)"
        print(
            f"tuning {spec.controller} on {sweep.robot}: {len(spec.bounds)} gains, "
            f"{members} members per generation{robust}, objective {spec.metric}"
            + (
                f" + {spec.chattering_weight:g} x chattering"
                if spec.chattering_weight
                else ""
            )
            + f"; constraints: starts, no divergence, no bound violation, {budget}"
        )
        start = time.perf_counter()

        def report(generation: int, cost: float, feasible: int, count: int) -> None:
            shown = f"{cost:.4e}" if cost < PENALTY else f"{cost:.4e} (infeasible)"
            print(
                f"generation {generation}: best {spec.metric} = {shown}; "
                f"{feasible}/{count} feasible; {time.perf_counter() - start:.1f} s",
                flush=True,
            )

        with _client(args) as client:
            result = tune(spec, report, client, args.chunk_size)
            evaluator = Evaluator(spec, client, args.chunk_size)
            tuned = tuple(spec.assignments(result.best.values()))
            before, after = (r[0] for r in evaluator.rows_of([(), tuned], True))
            robust_costs = None
            if sweep.monte_carlo:
                before_all, after_all = evaluator.rows_of([(), tuned])
                robust_costs = (evaluator.cost(before_all), evaluator.cost(after_all))
    except ParameterError as err:
        return fail(with_option(spec, err))
    except ToolkitError as err:
        return fail(err)
    elapsed = time.perf_counter() - start
    tuned_sets = set_texts(result.assignments)
    sets = " ".join(f"--set {a}" for a in tuned_sets)
    print(
        f"best {spec.metric} = {result.cost:.4e} with {sets} "
        f"({'feasible' if result.feasible else 'INFEASIBLE'}; {result.evaluations} "
        f"runs in {result.generations} generations, {elapsed:.1f} s)"
    )
    print(f"{'':<8}" + "".join(f"{k:>18}" for k in (*SHOWN, "status")))
    for name, row in (("before", before), ("after", after)):
        cells = ["-" if row.get(k) is None else f"{row[k]:.4g}" for k in SHOWN] + [
            row["status"]
        ]
        print(f"{name:<8}" + "".join(f"{c:>18}" for c in cells))
    command = check_command(spec, tuned_sets)
    print(f"check: {shlex.join(command)}")
    on_bound = _warn_on_bound(result, spec)
    if args.json is not None:
        document = {
            "controller": spec.controller,
            "observer": "dob" if spec.controller.endswith(SUFFIX) else "none",
            "robot": sweep.robot,
            "set": set_texts(sweep.fixed),
            "metric": spec.metric,
            "chattering_weight": spec.chattering_weight,
            "torque_limit": spec.torque_limit,
            "saturate": spec.saturate,
            "saturated": bool(spec.budget),
            "sample": {d.key: sample_text(d) for d in sweep.distributions},
            "samples": conditions,
            "quantile": spec.quantile,
            "bounds": {b.key: [b.low, b.high] for b in spec.bounds},
            "best": result.best,
            "cost": result.cost,
            "feasible": result.feasible,
            "evaluations": result.evaluations,
            "generations": result.generations,
            "seed": spec.seed,
            "set_arguments": [f"--set {a}" for a in tuned_sets],
            "check": command,
            "before": _metrics(before),
            "after": _metrics(after),
            "on_bound": on_bound,
        }
        if robust_costs is not None:
            document["robust_cost"] = {
                "before": robust_costs[0],
                "after": robust_costs[1],
            }
        if not _write_json(args.json, document):
            return 1
    return _feasibility(result)


def _warn_on_bound(result: Any, spec: TuningSpec) -> list[str]:
    """The keys tuned onto their bound, with one warning line if any."""
    on_bound = result.on_bound(spec)
    if on_bound:
        print(
            f"warning: tuned onto the search bound: {', '.join(on_bound)}; the "
            "optimum may lie outside, widen --tune",
            file=sys.stderr,
        )
    return on_bound


def _write_json(path: Path, document: dict) -> bool:
    """Write the document atomically; one error line (False) when it fails."""
    try:
        write_text(path, json.dumps(document, indent=2) + "\n")
    except OSError as err:
        reason = err.strerror or " ".join(str(err).split())
        print(f"error: writing {path} failed: {reason}", file=sys.stderr)
        return False
    print(f"wrote {path}")
    return True


def _feasibility(result: Any) -> int:
    """0 for feasible gains; else one error line and 1."""
    if result.feasible:
        return 0
    print(
        f"error: no feasible gains found (best cost {result.cost:.4e} is a "
        "penalty); widen --tune, relax --torque-limit or raise --maxiter",
        file=sys.stderr,
    )
    return 1


def entry_point() -> None:
    """Console-script entry: SIGTERM and Ctrl+C end the program cleanly."""
    run_program(main, "")


if __name__ == "__main__":
    entry_point()
