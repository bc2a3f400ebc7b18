"""Largest relative difference of two runs' metrics (circle_tracking --json).

Run: python docs/checks/relative.py A.json B.json [--ctrl NAME]

Each file is a ``--json`` document (its ``results``) or one entry (what
``examples/own_loop.py`` prints); with ``--ctrl`` only that controller of a
document is compared. Prints the largest |a/b - 1| over the RMSE, max
error, peak torque and chattering index of every axis and joint.
"""

from __future__ import annotations

import argparse
import json

METRICS = ("rmse", "max_error", "peak_torque", "chattering_index")


def entries(path: str, ctrl: str | None) -> dict[str, dict]:
    """The controller entries of a file, by name."""
    with open(path) as f:
        document = json.load(f)
    if "results" not in document:
        return {ctrl or "entry": document}
    results = document["results"]
    return {ctrl: results[ctrl]} if ctrl else results


def main() -> None:
    """Print the largest relative difference, per controller and overall."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--ctrl")
    args = parser.parse_args()
    a, b = entries(args.a, args.ctrl), entries(args.b, args.ctrl)
    if len(a) == 1 and len(b) == 1:
        a = {"entry": next(iter(a.values()))}
        b = {"entry": next(iter(b.values()))}
    worst = 0.0
    for name in b:
        diff = max(
            abs(a[name][m][k] / b[name][m][k] - 1) for m in METRICS for k in b[name][m]
        )
        worst = max(worst, diff)
        print(f"{name}: largest relative difference {diff:.2g}")
    print(f"all: largest relative difference {worst:.2g}")


if __name__ == "__main__":
    main()
