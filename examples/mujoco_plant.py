"""Run circle_tracking.py's scenario with MuJoCo as the plant; same table and JSON.

Needs the extra: ``pip install -e ".[mujoco]"``. Every option of
``circle_tracking.py`` is accepted (``--robot ur5``, ``--json``, ...), plus
``--integrator``; the plant-side conditions MuJoCo's model cannot hold
(``--mismatch``, friction) are refused.

    python examples/mujoco_plant.py --ctrl all --no-viewer --json out/mj.json
"""

from __future__ import annotations

import json
import sys

import numpy as np

from toolkit.cli.circle_tracking import build_parser, build_scenario
from toolkit.control.registry import PAPER_CONTROLLERS
from toolkit.exceptions import InvalidParameter, ToolkitError
from toolkit.mujoco import INTEGRATORS, MuJoCoPlant
from toolkit.outputs import check_output_file, write_text
from toolkit.sim import simulate
from toolkit.study import Experiment, Run, evaluate, make_controller, prepare
from toolkit.study.report import format_table, study_document


def run_on_mujoco(experiment: Experiment, name: str, integrator: str) -> Run:
    """One controller against the MuJoCo plant, evaluated like toolkit.run."""
    conditions = experiment.plant
    if conditions.plant is not experiment.model or conditions.friction is not None:
        raise InvalidParameter(
            "the MuJoCo plant is built from the URDF: --mismatch and friction "
            "are not available (use circle_tracking.py)"
        )
    plant = MuJoCoPlant(
        experiment.model,
        experiment.scenario.timing.substeps,
        integrator,
        conditions.disturbance,
    )
    result = simulate(
        plant,
        make_controller(experiment, name),
        experiment.reference,
        experiment.q0,
        experiment.v0,
        torque_limit=conditions.torque_limit,
        noise=conditions.noise,
    )
    metrics = None
    if not result.diverged:
        metrics = evaluate(result, experiment.model, experiment.scenario.axes)
    return Run(result, metrics)


def main(argv: list[str] | None = None) -> int:
    """Simulate, print the table, write the JSON; 2 on bad input."""
    parser = build_parser("mujoco_plant.py")
    parser.add_argument(
        "--integrator",
        default="rk4",
        choices=INTEGRATORS,
        help="MuJoCo integrator (default: %(default)s, the toolkit's RK4)",
    )
    args = parser.parse_args(argv)
    names = list(PAPER_CONTROLLERS) if args.ctrl == "all" else [args.ctrl]
    try:
        if args.json is not None:
            args.json = check_output_file(args.json, "--json")
        experiment = prepare(build_scenario(args), len(names))
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            runs = {
                name: run_on_mujoco(experiment, name, args.integrator) for name in names
            }
    except ToolkitError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    scenario, timing = experiment.scenario, experiment.scenario.timing
    print(
        f"Circle tracking on MuJoCo ({args.integrator}): {scenario.robot.name}, "
        f"T = {timing.duration:g} s, Ts = {timing.dt:g} s, x{timing.substeps}\n"
    )
    print(
        format_table(runs, list(scenario.axes), experiment.model.nv, scenario.is_paper)
    )
    if args.json is not None:
        document = study_document(scenario, runs, experiment.q0, experiment.v0)
        document["scenario"]["plant"] = f"mujoco {args.integrator}"
        write_text(args.json, json.dumps(document, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    if not args.no_viewer or args.html:
        from toolkit.viewer import write_html

        path = args.html or "out/mujoco_plant.html"
        arms = {name: (experiment.model, r.result) for name, r in runs.items()}
        print(f"wrote {write_html(arms, path)} (a replay; no live viewer here)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
