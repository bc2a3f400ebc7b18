"""Where the paper scenario's RMSE comes from: transient versus tracking."""

from __future__ import annotations

import argparse
import math

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import numpy as np

from toolkit.cli.terminal import run_program
from toolkit.control import PAPER_CONTROLLERS
from toolkit.study import make_controller, paper_scenario, prepare, run
from toolkit.study.report import PAPER_TABLE3


def main(argv: list[str] | None = None) -> int:
    """Print RMSE over [t0, T] and the share of squared error before t0."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--from",
        dest="starts",
        type=float,
        nargs="+",
        default=[0.0, 0.25, 0.5, 1.0],
        help="window starts [s] (default: 0 0.25 0.5 1)",
    )
    args = parser.parse_args(argv)
    scenario = paper_scenario()
    duration = scenario.timing.duration
    for t0 in args.starts:  # one line, exit 2, before anything runs
        if not (math.isfinite(t0) and 0 <= t0 < duration):
            parser.error(f"--from must be in [0, {duration:g}) s, got {t0:g}")
    experiment = prepare(scenario, len(PAPER_CONTROLLERS))
    labels = list(scenario.axes) + [f"q{i + 1}" for i in range(experiment.model.nv)]
    print(
        f"{'ctrl':<6}{'window':>12}"
        + "".join(f"{x:>11}" for x in labels)
        + "   share of sum of squares before t0"
    )
    for name in PAPER_CONTROLLERS:
        r = run(experiment, make_controller(experiment, name)).result
        assert r.ee_position is not None and r.ee_desired is not None
        err = np.hstack(
            [(r.ee_position - r.ee_desired) @ scenario.projection.T, r.q - r.q_d]
        )
        total = np.sum(err**2, axis=0)
        for t0 in args.starts:
            late = r.t >= t0
            rmse = np.sqrt(np.mean(err[late] ** 2, axis=0))
            share = np.sum(err[~late] ** 2, axis=0) / total
            print(
                f"{name:<6}{f'[{t0:g}, {duration:g}]':>12}"
                + "".join(f"{x:>11.2e}" for x in rmse)
                + "   "
                + " ".join(f"{x:.4f}" for x in share)
            )
        paper = PAPER_TABLE3["rmse"][name]
        print(f"{name:<6}{'paper':>12}" + "".join(f"{paper[x]:>11.2e}" for x in labels))
    return 0


if __name__ == "__main__":
    run_program(main, "during the runs")
