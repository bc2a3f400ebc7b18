"""Track the paper's circle with SMC, FTSMC or PPSMC and report Table 3."""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
from pathlib import Path

from toolkit.exceptions import ToolkitError
from toolkit.options import with_conditions
from toolkit.overrides import apply_overrides
from toolkit.report import format_table, study_document
from toolkit.scenario import (
    ALL_CONTROLLERS,
    CONTROLLERS,
    desired_trajectory,
    initial_state,
    load_robot,
    robot_scenario,
    run,
    run_conditions,
)


def parse_args(argv=None) -> argparse.Namespace:
    """Command line of the example (a contract: extend, never rename)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--ctrl",
        default="ppsmc",
        choices=[*ALL_CONTROLLERS, "all"],
        help="a controller, or all = the paper's smc, ftsmc, ppsmc",
    )
    parser.add_argument(
        "--robot",
        default="planar_2dof",
        help="planar_2dof, an example-robot-data arm (ur5, panda, ...) or a URDF path",
    )
    parser.add_argument("--ee-frame", help="tracked frame (default per robot)")
    parser.add_argument("--lock", help="JOINT,... to lock (default per robot)")
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        help="folder where package:// meshes resolve (repeatable)",
    )
    parser.add_argument("--duration", type=float, default=10.0, help="[s]")
    parser.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    parser.add_argument("--substeps", type=int, default=1, help="RK4 steps per period")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="e.g. ppsmc.psi0=0.25, smc.k2=5,5",
    )
    parser.add_argument("--disturbance", help="none, paper, or e.g. sin:2,1/0.5/1,0")
    parser.add_argument(
        "--mismatch",
        help="SCALE[,PAYLOAD]: plant masses x SCALE, + PAYLOAD kg at the end effector",
    )
    parser.add_argument("--noise", help="STD_Q[,STD_V]: measurement noise [rad, rad/s]")
    parser.add_argument(
        "--saturate", action="store_true", help="saturate at the URDF effort limits"
    )
    parser.add_argument("--torque-limit", help="saturate at LIMIT[,...] N m")
    parser.add_argument("--seed", type=int, help="seed of the measurement noise")
    parser.add_argument("--json", type=Path, help="write the results here")
    parser.add_argument("--plots", type=Path, help="write PNG figures to this folder")
    parser.add_argument("--no-viewer", action="store_true", help="skip meshcat")
    parser.add_argument("--html", type=Path, help="write a standalone HTML replay")
    parser.add_argument(
        "--viewer-host",
        default="127.0.0.1",
        help="interface the viewer listens on (default: loopback)",
    )
    return parser.parse_args(argv)


def main(argv=None) -> int:
    """Run the study; 0 on success (diverged runs included), 2 on bad input."""
    args = parse_args(argv)
    names = list(CONTROLLERS) if args.ctrl == "all" else [args.ctrl]
    try:
        lock = None if args.lock is None else tuple(filter(None, args.lock.split(",")))
        scenario = dataclasses.replace(
            robot_scenario(args.robot, args.ee_frame, lock, tuple(args.package_dir)),
            duration=args.duration,
            dt=args.dt,
            substeps=args.substeps,
        )
        scenario = with_conditions(
            scenario,
            args.disturbance,
            args.mismatch,
            args.noise,
            args.saturate,
            args.torque_limit,
            args.seed,
        )
        groups = {name: gains() for name, (_, gains) in ALL_CONTROLLERS.items()}
        groups = apply_overrides(
            {**groups, "circle": scenario.circle, "scenario": scenario},
            [*scenario.gain_defaults, *args.overrides],
        )
        scenario = dataclasses.replace(groups["scenario"], circle=groups["circle"])
        model = load_robot(scenario)
        controllers = {n: ALL_CONTROLLERS[n][0](model, groups[n]) for n in names}
        reference = desired_trajectory(model, scenario)
        q0, v0 = initial_state(model, scenario, reference)
        conditions = run_conditions(model, scenario, q0)
        for controller in controllers.values():
            controller.check_initial_state(
                controller.error(q0, reference.q[0]), v0 - reference.v[0]
            )
    except ToolkitError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    runs = {}
    for name, controller in controllers.items():
        runs[name] = run(
            model, controller, scenario, reference, q0=q0, v0=v0, conditions=conditions
        )
        if runs[name].result.diverged:
            print(f"{name}: {runs[name].result.divergence}", file=sys.stderr)
    print(
        f"Circle tracking: {scenario.robot}, T = {scenario.duration:g} s, "
        f"Ts = {scenario.dt:g} s, RK4 x{scenario.substeps}\n"
    )
    print(format_table(runs, paper=scenario.robot == "planar_2dof"))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        document = study_document(scenario, groups, runs, q0, v0)
        args.json.write_text(json.dumps(document, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    if args.plots:
        from toolkit.plotting import save_figures

        for path in save_figures(runs, scenario, args.plots):
            print(f"wrote {path}")
    if not args.no_viewer or args.html:
        from toolkit.visualization import ViewerError, present

        try:
            present(
                {n: (model, r.result) for n, r in runs.items()},
                live=not args.no_viewer,
                html=args.html,
                host=args.viewer_host,
            )
        except ViewerError as err:
            print(f"error: {err}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    # SIGTERM ends the run like Ctrl+C does, so the viewer's server is stopped.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
