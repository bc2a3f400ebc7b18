"""Velocity from position in the simulator: exact v, Levant, filtered FD, with noise."""

from __future__ import annotations

import argparse
import sys

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

from toolkit.cli.terminal import fail, run_program
from toolkit.exceptions import InvalidParameter, ToolkitError
from toolkit.sim.sensing import DEFAULT_CUTOFF, DEFAULT_LIPSCHITZ, VELOCITY_SOURCES
from toolkit.study.engine import Trial, execute, plan_trials
from toolkit.study.parameters import with_parameters
from toolkit.study.scenario import robot_scenario

ROBOTS = ("planar_2dof", "panda")
LAWS = ("smc", "ppsmc")
NOISE = (1e-4, 1e-3)  # std of the noise on q [rad] and on v [rad/s] (exact only)


def cell(outcome) -> str:
    """Largest Cartesian RMSE [m] / largest joint chattering index [N m/s]."""
    if outcome.run is None or outcome.run.metrics is None:
        return "diverged" if outcome.run is not None else "failed"
    m = outcome.run.metrics
    rmse = max(v for k, v in m.rmse.items() if not k.startswith("q"))
    return f"{rmse:.3e} / {max(m.chattering_index.values()):.0f}"


def main(argv: list[str] | None = None) -> int:
    """Run every (robot, noise, law, source) once, in batches; print the table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--duration", type=float, default=10.0, help="simulated time [s] (default: 10)"
    )
    parser.add_argument(
        "--robot", nargs="+", default=list(ROBOTS), help="arms (default: %(default)s)"
    )
    parser.add_argument(
        "--no-viewer", action="store_true", help="accepted; this example has none"
    )
    args = parser.parse_args(argv)
    try:
        if not args.duration > 0:
            raise InvalidParameter(f"--duration must be > 0, got {args.duration}")
        trials, rows = [], []
        for robot in args.robot:
            base = with_parameters(
                robot_scenario(robot), {"scenario.duration": args.duration}
            )
            for noisy in (False, True):
                std_q, std_v = NOISE if noisy else (0.0, 0.0)
                for law in LAWS:
                    rows.append((robot, f"{std_q:g}", law))
                    for source in VELOCITY_SOURCES:
                        values = {
                            "scenario.noise_q": std_q,
                            "scenario.noise_v": std_v,
                            "sensing.velocity": source,
                        }
                        trials.append(Trial(with_parameters(base, values), law))
        plan = plan_trials(trials, strict=True)  # every trial checked, before any run
    except ToolkitError as err:
        return fail(err)
    outcomes = execute(plan)
    print(
        f"T = {args.duration:g} s, Ts = 1 ms; noise: std {NOISE[0]:g} rad on q "
        f"({NOISE[1]:g} rad/s on v, seen by exact only); Levant order 2, L = "
        f"{DEFAULT_LIPSCHITZ:g} rad/s^3; FD {DEFAULT_CUTOFF:g} Hz\ncell: largest "
        "Cartesian RMSE [m] / largest joint chattering index [N m/s]\n"
    )
    print("| arm | noise [rad] | law | " + " | ".join(VELOCITY_SOURCES) + " |")
    print("|---|---|---|" + "---|" * len(VELOCITY_SOURCES))
    width = len(VELOCITY_SOURCES)
    for i, (robot, noise, law) in enumerate(rows):
        cells = [cell(o) for o in outcomes[i * width : (i + 1) * width]]
        print(f"| {robot} | {noise} | {law.upper()} | " + " | ".join(cells) + " |")
    failed = [o for o in outcomes if o.error is not None]
    for o in failed:
        print(f"{o.trial.controller}: {o.error}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    run_program(main, "during the runs")
