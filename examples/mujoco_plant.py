"""The paper's circle on MuJoCo instead of the toolkit's RK4: the same metrics.

Needs ``pip install -e ".[mujoco]"``. The command line does the same with
``circle_tracking.py --plant mujoco``; ``--integrator`` (another MuJoCo
integrator, a MuJoCoPlant of your own) is only here.

    python examples/mujoco_plant.py --ctrl smc --integrator implicitfast

A library-usage example, not a program of the toolkit: it writes no file and
shows no viewer (``circle_tracking.py --plant mujoco`` has ``--json``,
``--plots``, ``--html`` and the viewer). It runs through the programs' one
wrapper: bad input is one line and exit 2, Ctrl+C or SIGTERM one line and
exit 130 or 143.
"""

from __future__ import annotations

import argparse

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import toolkit
from toolkit.cli.terminal import fail, run_program
from toolkit.mujoco import INTEGRATORS, MuJoCoPlant
from toolkit.study import evaluate


def main(argv: list[str] | None = None) -> int:
    """Run one controller on both plants and print their X RMSE; 2 on bad input."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ctrl", default="ppsmc", help="controller (default: ppsmc)")
    parser.add_argument("--integrator", default="rk4", choices=INTEGRATORS)
    args = parser.parse_args(argv)
    try:
        experiment = toolkit.prepare(toolkit.paper_scenario(), plant="mujoco")
        controller = toolkit.make_controller(experiment, args.ctrl)
    except toolkit.ToolkitError as err:
        return fail(err)
    runs = {"pinocchio rk4": toolkit.run(experiment, controller, plant="pinocchio")}
    if args.integrator == "rk4":  # the experiment's own plant: MuJoCo, RK4
        runs["mujoco rk4"] = toolkit.run(experiment, controller)
    else:  # another integrator: your own MuJoCoPlant in the same loop
        plant = MuJoCoPlant(experiment.model, integrator=args.integrator)
        ex = experiment
        start = (ex.reference, ex.q0, ex.v0)
        result = toolkit.simulate(plant, controller, *start, ex.loop_conditions)
        metrics = evaluate(result, ex.model, ex.scenario.axes)
        runs[f"mujoco {args.integrator}"] = toolkit.Run(result, metrics)
    for name, done in runs.items():
        print(f"{args.ctrl} on {name}: X RMSE {done.metrics.rmse['x']:.9e} m")
    return 0


if __name__ == "__main__":
    run_program(main, "during the runs")
