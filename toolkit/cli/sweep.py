"""Run a parameter sweep: controllers × a grid of ``--set`` values, on Dask.

The command-line program behind ``examples/sweep.py``. Its options and the
columns of ``results.csv`` are a contract: extend, never rename.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..control.observer import SUFFIX
from ..control.registry import ALIASES, CONTROLLERS, PAPER_CONTROLLERS
from ..exceptions import InvalidParameter, ToolkitError
from ..outputs import check_output_dir, write_text
from ..study.parameters import ParameterError
from ..study.scenario import Scenario, robot_model
from ..sweep.chunks import Chunk, make_chunks
from ..sweep.execution import dask_client, execute, max_workers
from ..sweep.results import ResultStore, columns, numeric_metrics, parameter_keys
from ..sweep.spec import FORMAT, SweepPoint, SweepSpec, check_axis_values, spec_document
from .grammar import parse_axis, parse_sample, read_spec, spec_from_document
from .parsing import format_disturbance, format_value, parse_assignment, valid_keys
from .scenario_options import (
    ROBOT,
    TIMING,
    add_options,
    lock_of,
    sweep_spec,
    timing_values,
)
from .terminal import (
    ProgressBar,
    Terminated,
    add_execution_options,
    fail,
    fix_negative_values,
    run_program,
)
from .workers import starting_workers

EPILOG = """\
examples:
  %(prog)s --ctrl smc --grid smc.k2=5,10,20 --grid circle.radius=0.05:0.1:3
  %(prog)s --ctrl smc,ppsmc --set scenario.duration=2 --grid ppsmc.psi0=0.35,0.5
  %(prog)s --spec sweep.json --scheduler tcp://127.0.0.1:8786
  %(prog)s --ctrl all --duration 2 --sample scenario.payload=uniform:0:1 \
      --sample scenario.seed=uniform:0:999 --samples 50 --seed 1 --plots

--grid KEY=V1,V2,...   values as --set takes them; vectors: "KEY=5,8;6,9"
--grid KEY=LO:HI:N     N evenly spaced numbers (log:LO:HI:N: log-spaced)
--sample KEY=uniform:LO:HI (or normal:MEAN:STD, loguniform:LO:HI) with
  --samples N --seed S: N Monte Carlo draws for every grid point, the same
  N for every point and controller, reproducible from S (integer keys such
  as scenario.seed are drawn as integers)
Every --set key can be varied (--list-keys). A controller runs only over the
axes that concern it (varying smc.k2 does not multiply the PPSMC runs).

results: OUT/chunks/chunk-*.parquet as chunks finish, then OUT/results.csv
(one row per run). Run the same command again to resume: runs already in
OUT are kept (ids are stable), the others run.

exit status: 0 when every run is recorded (diverged and failed runs
  included), 2 for bad input or an unreachable scheduler, 1 when writing
  the results fails after the runs (full disk: finished chunks are kept),
  130 on Ctrl+C, 143 on SIGTERM (finished chunks are kept).
An --out folder holds one sweep: the same command resumes it, another
sweep into it is refused (use a new --out). An unreadable chunk file
(a corrupt or empty chunks/*.parquet) is skipped with a warning and its
runs run again.
"""

#: Options that take a value which may start with a minus sign.
VALUE_OPTIONS = ("--set", "--grid", "--sample", "--duration", "--dt")


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """Command line of the program (a contract: extend, never rename)."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Sweep controllers over a grid of gains and scenario "
        "parameters; one row of metrics per run.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--ctrl",
        help="controllers, comma-separated, or all (the paper's three) "
        "(default: ppsmc, or the spec file's)",
    )
    parser.add_argument(  # as circle_tracking's --observer
        "--observer",
        default="none",
        choices=("none", "dob"),
        help="dob: run every controller with the disturbance observer (as "
        "<law>+dob; its gain: observer.gain [1/s]) (default: %(default)s)",
    )
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        help="an axis of the grid (repeatable): KEY=V1,V2,..., KEY=V1;V2 for "
        "vector values, or KEY=LO:HI:N",
    )
    add_options(parser, "sweep", "--set")
    parser.add_argument(
        "--sample",
        action="append",
        default=[],
        metavar="KEY=DIST",
        help="a Monte Carlo key (repeatable): KEY=uniform:LO:HI, "
        "KEY=normal:MEAN:STD or KEY=loguniform:LO:HI",
    )
    parser.add_argument(
        "--samples",
        type=int,
        help="Monte Carlo draws per grid point (default: 1, or the spec file's)",
    )
    parser.add_argument(
        "--seed", type=int, help="seed of the draws (default: 0, or the spec file's)"
    )
    parser.add_argument("--spec", help="JSON file with controllers, grid, set, robot")
    add_options(parser, "sweep", *ROBOT, *TIMING)
    parser.add_argument(
        "--out",
        default="out/sweep",
        help="results folder (default: %(default)s); resumes what it holds",
    )
    add_execution_options(parser)
    parser.add_argument(
        "--chunk-size",
        type=int,
        default=64,
        help="most runs per chunk, simulated as one batch (default: %(default)s)",
    )
    parser.add_argument(
        "--metric",
        default="rmse.x",
        help="column the summary ranks by, lower is better (default: %(default)s)",
    )
    parser.add_argument(
        "--plot-metrics",
        metavar="M1,M2",
        help="metrics whose distribution --plots draws in a Monte Carlo sweep "
        "(default: --metric)",
    )
    parser.add_argument(
        "--plots", action="store_true", help="write figures to OUT/figures"
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="print the plan and exit"
    )
    add_options(parser, "sweep", "--list-keys")
    return parser


def _controllers(text: str) -> tuple[str, ...]:
    if text == "all":
        return tuple(PAPER_CONTROLLERS)
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    for name in names:
        law = name.removesuffix(SUFFIX)  # a law with the disturbance observer
        if law not in CONTROLLERS and law not in ALIASES:
            raise InvalidParameter(
                f"--ctrl: unknown controller '{name}'; known: {', '.join(CONTROLLERS)}"
            )
    return names


def observed_names(
    names: Sequence[str], option: str = "--observer dob"
) -> tuple[str, ...]:
    """Each controller name with the observer (``smc`` -> ``smc+dob``).

    Raises:
        InvalidParameter: a name that already has it (``smc+dob``).
    """
    for name in names:
        if name.endswith(SUFFIX):
            raise InvalidParameter(
                f"{option}: {name} already has the observer; give --ctrl "
                f"{name.removesuffix(SUFFIX)} with {option}, or {name} without it"
            )
    return tuple(f"{name}{SUFFIX}" for name in names)


def build_spec(args: argparse.Namespace) -> SweepSpec:
    """The sweep the options (and the ``--spec`` file) describe.

    Options add to the file: ``--grid`` axes after the file's, ``--set``
    after its ``set``; ``--ctrl`` and ``--robot`` replace its values.

    Raises:
        InvalidParameter: one line naming the option or file and the problem.
    """
    kwargs: dict[str, Any] = {}
    if args.spec is not None:
        path = Path(args.spec)
        document = read_spec(path)  # bounded, UTF-8, not too deep
        kwargs = spec_from_document(document, f"--spec {path}")
    if args.ctrl is not None:
        kwargs["controllers"] = _controllers(args.ctrl)
    if args.observer == "dob":
        kwargs["controllers"] = observed_names(
            kwargs.get("controllers", SweepSpec.controllers)
        )
    kwargs["axes"] = (
        *kwargs.get("axes", ()),
        *(parse_axis(text) for text in args.grid),
    )
    kwargs["fixed"] = (
        *kwargs.get("fixed", ()),
        *timing_values(args),
        *(parse_assignment(text) for text in args.overrides),
    )
    kwargs["distributions"] = (
        *kwargs.get("distributions", ()),
        *(parse_sample(text) for text in args.sample),
    )
    if args.samples is not None:
        kwargs["samples"] = args.samples
    if args.seed is not None:
        kwargs["seed"] = args.seed
    if args.robot is not None:
        kwargs["robot"] = args.robot
    if args.ee_frame is not None:
        kwargs["ee_frame"] = args.ee_frame
    if args.lock is not None:
        kwargs["lock"] = lock_of(args)
    if args.package_dir:
        kwargs["package_dirs"] = tuple(args.package_dir)
    return sweep_spec(kwargs)


def check_execution(workers: int, timeout: float) -> None:
    """Refuse a worker count or a connect timeout before anything starts.

    Raises:
        InvalidParameter: workers below 0 or above :func:`max_workers`, or a
            timeout that is not a positive finite number of seconds.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise InvalidParameter(f"--workers must be an integer >= 0, got {workers}")
    if workers > max_workers():
        raise InvalidParameter(
            f"--workers {workers}: at most {max_workers()} (4 per CPU) on this "
            "machine; use a --scheduler for more"
        )
    if not (math.isfinite(timeout) and timeout > 0):
        raise InvalidParameter(
            f"--connect-timeout must be a positive finite number of seconds, "
            f"got {timeout:g}"
        )


def _check(args: argparse.Namespace, metrics: Sequence[str]) -> None:
    """The execution options, and the metrics against this arm's numeric ones."""
    if args.chunk_size < 1:
        raise InvalidParameter(
            f"--chunk-size must be an integer >= 1, got {args.chunk_size}"
        )
    for option, metric in (
        ("--metric", args.metric),
        *(("--plot-metrics", m) for m in plot_metrics(args)),
    ):
        if metric not in metrics:
            raise InvalidParameter(
                f"{option} {metric}: not a numeric metric of this arm; "
                f"metrics: {', '.join(metrics)}"
            )


def plot_metrics(args: argparse.Namespace) -> list[str]:
    """The metrics of the Monte Carlo figures (``--plot-metrics``)."""
    if args.plot_metrics is None:
        return [args.metric]
    return [m.strip() for m in args.plot_metrics.split(",") if m.strip()]


def check_folder(out: Path, spec: SweepSpec | None = None) -> None:
    """Refuse a results folder this sweep cannot resume, before any run.

    Refused: a folder an older smc-toolkit wrote (see ``FORMAT``), one that
    holds another sweep (its ``sweep.json`` differs from ``spec``'s), and
    one whose own entries have the wrong type (``chunks`` or ``sweep.json``
    a file where a folder belongs, ``results.csv`` a folder, ...).

    Raises:
        InvalidParameter: one line saying why and what to do.
    """
    for name, folder in (
        ("chunks", True),
        ("figures", True),
        ("results.csv", False),
        ("sweep.json", False),
    ):
        entry = out / name
        if entry.exists() and entry.is_dir() != folder:
            want = "a folder" if folder else "a file"
            raise InvalidParameter(
                f"--out {out}: {entry} is not {want}; move it away or use a new --out"
            )
    manifest = out / "sweep.json"
    chunks = out / "chunks"
    if not manifest.exists():
        if chunks.is_dir() and any(chunks.glob("chunk-*.parquet")):
            raise InvalidParameter(
                f"{out} holds chunks but no sweep.json (an older smc-toolkit or "
                "another program wrote it); use a new --out"
            )
        return
    try:
        document = json.loads(manifest.read_text())
        found = document.get("format", 1)
    except (OSError, ValueError, AttributeError):
        document, found = None, "unknown"
    if found != FORMAT:
        raise InvalidParameter(
            f"{out} was written by an older smc-toolkit (format {found}); "
            "use a new --out"
        )
    if spec is not None and document != _manifest(spec):
        raise InvalidParameter(
            f"{out} holds another sweep (its sweep.json differs); use a new --out "
            "or delete it"
        )


def _manifest(spec: SweepSpec) -> Any:
    """``sweep.json``'s document as it reads back (JSON round trip)."""
    return json.loads(json.dumps(spec_document(spec), allow_nan=False))


def option_of(spec: SweepSpec, key: str) -> str:
    """The option a key's values came from: ``--grid``, ``--sample`` or ``--set``."""
    if key in spec.varied_keys:
        return "--grid"
    return "--sample" if key in spec.sampled_keys else "--set"


def _with_option(spec: SweepSpec, err: ParameterError) -> InvalidParameter:
    return InvalidParameter(
        f"{option_of(spec, err.key)} {err.key}={format_value(err.value)}: {err.reason}"
    )


def plan(
    spec: SweepSpec, base: Scenario, runs: list[SweepPoint], size: int
) -> list[Chunk]:
    """:func:`~toolkit.sweep.make_chunks`, a rejected value shown with its option.

    Raises:
        InvalidParameter: ``--grid smc.k2=-1.0: SMCGains.k2 must be ...``.
    """
    try:
        return make_chunks(spec, base, runs, size)
    except ParameterError as err:
        raise _with_option(spec, err) from None


#: Largest dry run whose chunks are planned (above it, runs are only counted).
DRY_RUN_PLAN = 10_000


def _prepare(args: argparse.Namespace) -> tuple[SweepSpec, Scenario, ResultStore]:
    """The spec, its base scenario and its store, every input checked.

    Raises:
        ToolkitError: one line, before anything is simulated or written.
    """
    spec = build_spec(args)
    check_execution(args.workers, args.connect_timeout)
    out = check_output_dir(args.out, "--out")
    check_folder(out, spec)
    base = spec.base_scenario()
    model = robot_model(base.robot)
    names = columns(spec, list(base.axes), model.nv)
    _check(args, numeric_metrics(list(base.axes), model.nv))
    if args.plots:
        check_output_dir(out / "figures", "--plots")
    store = ResultStore(out, spec, names, disturbance_text=format_disturbance)
    return spec, base, store


def _warn_unreadable(store: ResultStore) -> None:
    for path, reason in store.unreadable.items():
        print(
            f"warning: skipped unreadable {path} ({reason}); its runs run again",
            file=sys.stderr,
        )


def _dry_run(args: argparse.Namespace, spec: SweepSpec, base: Scenario, store) -> int:
    """The plan of a sweep counted, not built (quick for the largest sweep)."""
    try:
        check_axis_values(spec, base)
        written = store.done_ids()
    except ParameterError as err:
        return fail(_with_option(spec, err))
    _warn_unreadable(store)
    done = sum(r.run_id in written for r in spec.iter_runs()) if written else 0
    todo = spec.size - done
    if todo <= DRY_RUN_PLAN:
        runs = [r for r in spec.iter_runs() if r.run_id not in written]
        try:
            chunks = f"in {len(plan(spec, base, runs, args.chunk_size))} chunks"
        except ToolkitError as err:
            return fail(err)
    else:
        chunks = f"in chunks of at most {args.chunk_size} (not planned above "
        chunks += f"{DRY_RUN_PLAN} runs)"
    _print_plan(spec, store.folder, spec.size, done, todo, chunks)
    return 0


def _print_plan(
    spec: SweepSpec, out: Path, size: int, done: int, todo: int, chunks: str
) -> None:
    drawn = (
        f", {spec.samples} draws of {len(spec.distributions)} keys per point"
        if spec.monte_carlo
        else ""
    )
    print(
        f"sweep: {size} runs ({', '.join(spec.controllers)} over "
        f"{len(spec.axes)} axes{drawn}) on {spec.robot}; {done} already in "
        f"{out}, {todo} to run {chunks}"
    )


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the sweep; 0 when every run is recorded, 2 on bad input, 1 late."""
    parser = build_parser(prog)
    args = parser.parse_args(fix_negative_values(argv, VALUE_OPTIONS))
    if args.list_keys:
        print("\n".join(valid_keys()))
        return 0
    try:
        spec, base, store = _prepare(args)
    except ToolkitError as err:
        return fail(err)
    if args.dry_run:
        return _dry_run(args, spec, base, store)
    out = store.folder
    try:
        store.remove_stale()
        runs = spec.runs()
        done = {r.run_id for r in runs} & store.done_ids()
        todo = [r for r in runs if r.run_id not in done]
        chunks = plan(spec, base, todo, args.chunk_size)
    except ToolkitError as err:
        return fail(err)
    except OSError as err:
        return write_failed(out, err)
    _warn_unreadable(store)
    _print_plan(spec, out, len(runs), len(done), len(todo), f"in {len(chunks)} chunks")
    start = time.perf_counter()
    code = _write_manifest(spec, out)
    if code is None:
        code = _execute(args, chunks, store, runs, len(todo))
    if code is not None:
        return code
    elapsed = time.perf_counter() - start
    rows = store.table(runs)
    try:
        path = store.write_csv(rows)
    except OSError as err:
        return write_failed(out / "results.csv", err)
    _summary(rows, parameter_keys(spec), args.metric, elapsed, len(todo))
    if spec.monte_carlo:
        _monte_carlo_summary(rows, spec, args.metric)
    print(f"wrote {path}")
    if args.plots:
        return _figures(args, rows, spec, out / "figures")
    return 0


def _write_manifest(spec: SweepSpec, out: Path) -> int | None:
    """Write ``sweep.json`` (atomically) unless it is there; a status on failure."""
    manifest = out / "sweep.json"
    if manifest.exists():  # the same sweep's (check_folder refused another)
        return None
    document = json.dumps(spec_document(spec), indent=2, allow_nan=False)
    try:
        write_text(manifest, document + "\n")
    except OSError as err:
        return write_failed(manifest, err)
    return None


def _execute(
    args: argparse.Namespace,
    chunks: list[Chunk],
    store: ResultStore,
    runs: list[SweepPoint],
    todo: int,
) -> int | None:
    """Run the chunks; None when every one finished, else the exit status."""
    try:
        _run(args, chunks, store, todo)
    except OSError as err:
        return write_failed(store.chunk_folder, err)
    except ToolkitError as err:
        return fail(err)
    except KeyboardInterrupt as stop:
        saved = len({r.run_id for r in runs} & store.done_ids())
        print(
            f"interrupted: {saved} of {len(runs)} runs saved in {store.chunk_folder}; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 143 if isinstance(stop, Terminated) else 130
    return None


def write_failed(path: Path, err: OSError) -> int:
    """Print ``error: writing PATH failed: REASON`` and return exit status 1."""
    reason = err.strerror or " ".join(str(err).split())
    print(f"error: writing {path} failed: {reason}", file=sys.stderr)
    return 1


def _figures(
    args: argparse.Namespace, rows: list[dict], spec: SweepSpec, folder: Path
) -> int:
    from ..figures.sweep import save_monte_carlo_figures, save_sweep_figures

    try:
        figures = save_sweep_figures(rows, spec, args.metric, folder)
        if spec.monte_carlo:
            figures += save_monte_carlo_figures(rows, spec, plot_metrics(args), folder)
    except OSError as err:
        return write_failed(folder, err)
    for figure in figures:
        print(f"wrote {figure}")
    return 0


def _run(
    args: argparse.Namespace, chunks: list[Chunk], store: ResultStore, total: int
) -> None:
    with ProgressBar(total, "runs") as bar:

        def on_chunk(chunk: Chunk, rows: list[dict]) -> None:
            store.write_chunk(chunk.chunk_id, rows)
            bar.advance(len(rows), 0)

        if not chunks:
            return
        if args.workers == 0 and args.scheduler is None:
            execute(chunks, on_chunk)
            return
        with dask_client(
            args.scheduler, args.workers, args.connect_timeout, starting_workers
        ) as client:
            execute(chunks, on_chunk, client)


def _summary(
    rows: list[dict], keys: Sequence[str], metric: str, elapsed: float, ran: int
) -> None:
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "diverged")}
    failed = len(rows) - counts["ok"] - counts["diverged"]
    print(
        f"done: {len(rows)} runs ({counts['ok']} ok, {counts['diverged']} diverged, "
        f"{failed} failed); {ran} ran in {elapsed:.1f} s"
    )
    by_controller: dict[str, dict] = {}
    for row in rows:
        value = row.get(metric)
        if value is None:
            continue
        best = by_controller.get(row["controller"])
        if best is None or value < best[metric]:
            by_controller[row["controller"]] = row
    for name, row in by_controller.items():
        varied = [
            f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
            for k in keys
            if (v := row.get(k)) is not None
        ]
        print(f"best {metric} {name}: {row[metric]:.3e} ({' '.join(varied) or '-'})")
    if failed:
        first = next(r for r in rows if r["status"] == "failed")
        print(
            f"warning: {failed} runs failed (error column of results.csv), e.g. "
            f"{first['error']}",
            file=sys.stderr,
        )


def _monte_carlo_summary(rows: list[dict], spec: SweepSpec, metric: str) -> None:
    from ..sweep.results import failure_rates

    for name, rates in failure_rates(rows, spec).items():
        values = sorted(
            r[metric]
            for r in rows
            if r["controller"] == name and r.get(metric) is not None
        )
        median = f"{values[len(values) // 2]:.3e}" if values else "-"
        print(
            f"monte carlo {name}: median {metric} {median} over {len(values)} runs; "
            f"bound left {rates['bound left']:.1%}, diverged otherwise "
            f"{rates['diverged otherwise']:.1%}, failed to start "
            f"{rates['failed to start']:.1%}; completed but touched the bound "
            f"{rates['bound touched']:.1%}"
        )


def entry_point() -> None:
    """Console-script entry: SIGTERM and Ctrl+C end the program cleanly."""
    run_program(main, "before the sweep started")


if __name__ == "__main__":
    entry_point()
