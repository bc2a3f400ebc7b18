"""Where the paper scenario's RMSE comes from: transient versus tracking."""

from __future__ import annotations

import argparse

import numpy as np

from toolkit.report import PAPER_TABLE3
from toolkit.scenario import (
    CONTROLLERS,
    desired_trajectory,
    load_robot,
    make_controller,
    paper_scenario,
    run,
)


def main() -> None:
    """Print RMSE over [t0, T] and the share of squared error before t0."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--from",
        dest="starts",
        type=float,
        nargs="+",
        default=[0.0, 0.25, 0.5, 1.0],
        help="window starts [s]",
    )
    args = parser.parse_args()
    scenario = paper_scenario()
    model = load_robot(scenario)
    reference = desired_trajectory(model, scenario)
    labels = list(scenario.axes) + [f"q{i + 1}" for i in range(model.nv)]
    print(
        f"{'ctrl':<6}{'window':>12}"
        + "".join(f"{x:>11}" for x in labels)
        + "   share of sum of squares before t0"
    )
    for name in CONTROLLERS:
        r = run(model, make_controller(name, model), scenario, reference)
        t = r.result.t
        err = np.hstack(
            [
                (r.result.ee_position - r.result.ee_desired) @ scenario.projection.T,
                r.result.q - r.result.q_d,
            ]
        )
        total = np.sum(err**2, axis=0)
        for t0 in args.starts:
            late = t >= t0
            rmse = np.sqrt(np.mean(err[late] ** 2, axis=0))
            share = np.sum(err[~late] ** 2, axis=0) / total
            print(
                f"{name:<6}{f'[{t0:g}, {scenario.duration:g}]':>12}"
                + "".join(f"{x:>11.2e}" for x in rmse)
                + "   "
                + " ".join(f"{x:.4f}" for x in share)
            )
        paper = PAPER_TABLE3["rmse"][name]
        print(f"{name:<6}{'paper':>12}" + "".join(f"{paper[x]:>11.2e}" for x in labels))


if __name__ == "__main__":
    main()
