"""Track a circle with SMC, FTSMC, PPSMC or a variant and report the metrics.

The command-line program behind ``examples/circle_tracking.py`` (also
installed as ``smc-circle-tracking``). Its options and ``--json`` keys are a
contract: extend, never rename.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Sequence

import numpy as np

from ..control.observer import SUFFIX as OBSERVED
from ..control.registry import ALIASES, CONTROLLERS, PAPER_CONTROLLERS
from ..exceptions import InvalidParameter, ToolkitError
from ..outputs import check_output_dir, check_output_file, write_text
from ..robot.model import PinocchioModel
from ..sim.loop import LOOPS, using_loop
from ..sim.simulation import Progress
from ..study.engine import Plan, Trial, execute, plan_trials
from ..study.experiment import PLANTS, Experiment, Run
from ..study.report import format_table, study_document
from .parsing import format_disturbance, valid_keys
from .scenario_options import (
    CONDITIONS,
    PATH,
    ROBOT,
    TIMING,
    add_options,
    build_scenario,
)
from .terminal import (
    Interrupted,
    ProgressBar,
    fail,
    fix_negative_values,
    run_program,
)

EPILOG = """\
examples:
  %(prog)s --ctrl ppsmc          the paper's experiment, viewer in the browser
  %(prog)s --ctrl all --no-viewer --json out/paper.json --plots out/plots
  %(prog)s --robot ur5 --ctrl smc --set smc.k2=8 --duration 3 --no-viewer
  %(prog)s --ctrl ppsmc --disturbance paper --mismatch 1.2,0.5 --no-viewer
  %(prog)s --robot panda --path waypoints:examples/data/pick_and_place.csv \
      --orientation hold --no-viewer

--set keys (all: --list-keys): smc.lam, smc.k1, smc.k2, ftsmc.alpha, ftsmc.beta,
  ppsmc.psi0, ppsmc.c, ppsmc.k5, ppsmc.k6, circle.center, circle.radius,
  scenario.q0, scenario.duration, scenario.disturbance, ...

exit status: 0 when the runs completed (a diverged run is a result),
  2 for bad input (one line on stderr, before anything runs),
  1 when the viewer cannot start, 130 on Ctrl+C, 143 on SIGTERM,
  141 (quietly) when stdout is closed early (%(prog)s | head -1).
"""

#: Options that take a value which may start with a minus sign.
VALUE_OPTIONS = (
    "--noise",
    "--mismatch",
    "--disturbance",
    "--torque-limit",
    "--set",
    "--seed",
    "--duration",
    "--dt",
    "--substeps",
    "--playback-speed",
    "--orientation",
)


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """Command line of the program (a contract: extend, never rename)."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Track a circle with sliding mode controllers and report "
        "the paper's Table 3 metrics.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--ctrl",
        default="ppsmc",
        choices=[*CONTROLLERS, *ALIASES, "all"],
        help="controller to run; all = the paper's smc, ftsmc, ppsmc "
        "(default: %(default)s)",
    )
    parser.add_argument(  # the disturbance observer, with any law
        "--observer",
        default="none",
        choices=("none", "dob"),
        help="dob: feed forward a disturbance observer's estimate with any law "
        "(runs <law>+dob; gain: --set observer.gain=L [1/s]) (default: %(default)s)",
    )
    add_options(parser, "circle_tracking", *ROBOT, *TIMING, *PATH)
    parser.add_argument(
        "--plant",
        default="pinocchio",
        choices=PLANTS,
        help="what integrates the arm: the toolkit's RK4 on Pinocchio, or MuJoCo "
        '(pip install -e ".[mujoco]"; no --mismatch or friction) '
        "(default: %(default)s)",
    )
    add_options(parser, "circle_tracking", "--set", "--list-keys", *CONDITIONS)
    parser.add_argument(
        "--loop",
        default="auto",
        choices=LOOPS,
        help="the closed loop: native (compiled against Pinocchio's C++ API: smc, "
        "ftsmc, ppsmc, rppsmc, ntsmc, ct, sta, asmc, ismc, with or without "
        "--observer, on the Pinocchio plant), python, or "
        "auto (native when the run has a native version and the extension is "
        'built, else python); the --json key "loop" says which ran; '
        "python also makes the joint reference (the IK) in Python, the others "
        "compiled (default: %(default)s)",
    )
    parser.add_argument("--json", help="write the results to this file")
    parser.add_argument("--plots", help="write PNG figures to this folder")
    parser.add_argument(
        "--no-viewer", action="store_true", help="do not start the meshcat viewer"
    )
    parser.add_argument("--html", help="write a standalone HTML replay to this file")
    parser.add_argument(
        "--viewer-host",
        default="127.0.0.1",
        help="interface the viewer listens on (default: %(default)s, loopback)",
    )
    parser.add_argument(
        "--playback-speed",
        type=float,
        default=1.0,
        help="viewer playback speed, e.g. 0.1 for 10x slow motion (default: 1)",
    )
    return parser


def _check_outputs(args: argparse.Namespace) -> None:
    if args.json is not None:
        args.json = check_output_file(args.json, "--json")
    if args.plots is not None:
        args.plots = check_output_dir(args.plots, "--plots")
    if args.html is not None:
        args.html = check_output_file(args.html, "--html")
    if not (args.playback_speed > 0 and args.playback_speed < float("inf")):
        raise InvalidParameter(
            f"--playback-speed must be positive and finite, got {args.playback_speed}"
        )


def _simulate_all(plan: Plan) -> dict[str, Run]:
    """Run the plan's trials with one progress bar; runs by controller name."""
    timing = plan.trials[0].scenario.timing
    current = [plan.trials[0].controller]
    with ProgressBar(timing.steps * len(plan.trials), "simulating") as bar:

        def progress(group: Sequence[Trial]) -> Progress:
            current[0] = ", ".join(t.controller for t in group)
            bar.describe(current[0], timing.dt)
            return bar.advance

        try:
            outcomes = execute(plan, strict=True, progress=progress)
        except KeyboardInterrupt:
            raise Interrupted(current[0], bar.simulated_time) from None
    runs: dict[str, Run] = {}
    for outcome in outcomes:
        name, done = outcome.trial.controller, outcome.run
        assert done is not None  # strict: every trial ran or raised
        runs[name] = done
        if done.result.diverged:
            print(f"{name}: {done.result.divergence}", file=sys.stderr)
    return runs


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the study; 0 on success (diverged runs included), 2 on bad input."""
    parser = build_parser(prog)
    args = parser.parse_args(fix_negative_values(argv, VALUE_OPTIONS))
    if args.list_keys:
        print("\n".join(valid_keys()))
        return 0
    with using_loop(args.loop):  # checked by argparse's choices
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """The study of parsed arguments, on the chosen closed loop."""
    names = list(PAPER_CONTROLLERS) if args.ctrl == "all" else [args.ctrl]
    if args.observer == "dob":
        names = [f"{name}{OBSERVED}" for name in names]
    live = not args.no_viewer
    try:
        plan = _prepare(args, names, live)
        for ready in plan.ready:
            if ready.warning is not None:
                print(f"warning: {ready.warning}", file=sys.stderr)
    except ToolkitError as err:
        return fail(err)
    experiment = plan.ready[0].experiment
    try:
        # Huge gains overflow to inf/NaN: reported as a divergence, not a warning.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            runs = _simulate_all(plan)
    except Interrupted as stop:
        print(f"interrupted: {stop}", file=sys.stderr)
        return stop.exit_code
    except InvalidParameter as err:  # --loop native for a run it cannot take
        return fail(err)
    try:
        return _report(args, experiment, runs, live)
    except BrokenPipeError:  # stdout's reader left (| head): run_program's case
        raise
    except (ToolkitError, OSError) as err:  # a failed write, after the runs
        return fail(InvalidParameter(f"writing the outputs failed: {err}"))


def _prepare(args: argparse.Namespace, names: list[str], live: bool) -> Plan:
    """Everything checked and precomputed before the first simulation step."""
    _check_outputs(args)
    if live:
        from ..viewer import check_host

        check_host(args.viewer_host)
    scenario = build_scenario(args)
    trials = [Trial(scenario, name, args.plant) for name in names]
    plan = plan_trials(trials, strict=True)  # one reference, every start checked
    if live or args.html:
        from ..viewer import check_visuals

        check_visuals(_viewer_model(plan.ready[0].experiment))
    return plan


def _report(
    args: argparse.Namespace, experiment: Experiment, runs: dict[str, Run], live: bool
) -> int:
    """Print the table, write the outputs, show the viewer."""
    scenario = experiment.scenario
    timing = scenario.timing
    integrator = "MuJoCo RK4" if experiment.plant == "mujoco" else "RK4"
    kind = scenario.path.kind
    title = "Circle" if kind == "circle" else f"Path ({kind})"
    print(
        f"{title} tracking: {scenario.robot.name}, T = {timing.duration:g} s, "
        f"Ts = {timing.dt:g} s, {integrator} x{timing.substeps}\n"
    )
    print(
        format_table(
            runs, list(scenario.axes), experiment.model.nv, paper=scenario.is_paper
        )
    )
    if args.json is not None:
        document = study_document(
            scenario,
            runs,
            experiment.q0,
            experiment.v0,
            disturbance_text=format_disturbance,
        )
        if experiment.plant != "pinocchio":  # the paper's keys stay as they were
            document["scenario"]["plant"] = experiment.plant
        loops = {run.result.loop for run in runs.values()}
        document["loop"] = "native" if loops == {"native"} else "python"
        write_text(args.json, json.dumps(document, indent=2, allow_nan=False) + "\n")
        print(f"\nwrote {args.json}")
    if args.plots is not None:
        from ..figures.tracking import save_figures

        for path in save_figures(runs, scenario, args.plots):
            print(f"wrote {path}")
    if live or args.html is not None:
        return _show(experiment, runs, args)
    return 0


def _viewer_model(experiment: Experiment) -> PinocchioModel:
    """The experiment's model, which the viewer draws with Pinocchio."""
    model = experiment.model
    if not isinstance(model, PinocchioModel):
        raise InvalidParameter("the viewer needs a PinocchioModel; use --no-viewer")
    return model


def _show(experiment: Experiment, runs: dict[str, Run], args) -> int:
    from ..viewer import ViewerError, open_live, write_html
    from ..viewer.server import LOCAL_HOSTS

    model = _viewer_model(experiment)
    arms = {name: (model, r.result) for name, r in runs.items()}
    if args.html:  # a failed write is a bad output path: 2, like --json
        try:
            write_html(arms, args.html, playback_speed=args.playback_speed)
        except ViewerError as err:
            return fail(err)
        print(f"wrote {args.html}")
    try:
        if args.no_viewer:
            return 0
        if args.viewer_host not in LOCAL_HOSTS:
            print(
                f"warning: the viewer listens on {args.viewer_host}, not only on "
                "this machine: anyone who can reach it sees the scene",
                file=sys.stderr,
            )
        with open_live(arms, args.viewer_host, args.playback_speed) as viewer:
            print(f"\nmeshcat viewer: {viewer.url}", flush=True)
            if sys.stdin is None or not sys.stdin.isatty():
                print(
                    "stdin is not a terminal: not waiting; use --html FILE for a "
                    "replay that outlives this run"
                )
                return 0
            print("Press Enter (or Ctrl+C) to stop the viewer.", flush=True)
            with contextlib.suppress(KeyboardInterrupt, EOFError):
                sys.stdin.readline()
    except ViewerError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


def entry_point() -> None:
    """Console-script entry: SIGTERM and Ctrl+C end the program cleanly."""
    run_program(main, "before the simulation")


if __name__ == "__main__":
    entry_point()
