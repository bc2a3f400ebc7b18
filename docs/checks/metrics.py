"""The numbers of docs/metrics.md, computed.

Run: python docs/checks/metrics.py [--json out/smc.json]

Prints the hand-computable example's intermediate values and its
``tracking_metrics``, and, given the JSON of
``circle_tracking.py --ctrl smc --json``, its x and y RMSE and their
root sum of squares (the EE RMSE).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from toolkit.study.metrics import tracking_metrics


def example() -> None:
    """The page's four-sample example, by hand and by the toolkit."""
    t = np.array([0.0, 0.001, 0.002, 0.003])
    ex = np.array([[0.003, 0.004], [0.0006, 0.0008], [0.0003, 0.0], [0.0, 0.0]])
    e = np.array([[0.1], [0.05], [0.02], [0.01]])
    tau = np.array([[1.0], [3.0], [2.0], [2.5]])
    bound = np.array([[0.2], [0.05], [0.03], [0.01]])
    print(tracking_metrics(t, ex, ["x", "y"], e, tau, bound))
    squares = (ex**2).sum(axis=0)
    print(f"sum of squares x {squares[0]:.3g}, y {squares[1]:.3g}")
    print(f"mean square y {squares[1] / 4:.3g}")
    rmse = np.sqrt(squares / 4)
    print(f"RMSE x {rmse[0]:.4g}, y {rmse[1]:.4g}")
    norms_mm = np.linalg.norm(ex, axis=1) * 1e3
    print("EE norms [mm]:", " ".join(f"{v:g}" for v in norms_mm))
    print("EE norms squared [mm^2]:", " ".join(f"{v:g}" for v in norms_mm**2))
    print(f"EE RMSE {math.sqrt((norms_mm**2).sum() * 1e-6 / 4):.4g}")
    print("tau:", " ".join(f"{v:g}" for v in tau[:, 0]))
    variation = np.abs(np.diff(tau[:, 0])).sum()
    print(f"total variation {variation:g}, over T {variation / 0.003:.1f}")
    print("bounds at the violations:", " ".join(f"{v:g}" for v in bound[1::2, 0]))


def main() -> None:
    """Print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="circle_tracking's --json of --ctrl smc")
    args = parser.parse_args()
    example()
    if args.json:
        with open(args.json) as f:
            rmse = json.load(f)["results"]["smc"]["rmse"]
        ee = math.hypot(rmse["x"], rmse["y"])
        print(f"SMC rmse x {rmse['x']:.4g}, y {rmse['y']:.4g}, EE {ee:.4g}")


if __name__ == "__main__":
    main()
