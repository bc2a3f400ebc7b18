"""docs/sweeps.md's tuned-gains table, from the JSON the commands write.

Run: python docs/checks/tuned.py out/paper_50nm.json out/tuned_smc.json ...

For a ``circle_tracking.py --json`` document: per controller, rmse.ee (the
norm of the axes' RMSE), settling time, the largest peak torque and the
mean chattering index over the joints, or where it diverged. For a
``tune_gains.py --json`` document: the best gains, the same metrics of the
tuned run, and the runs and generations of the search.
"""

from __future__ import annotations

import json
import math
import sys


def show(name: str, m: dict) -> None:
    """One line of metrics from flat keys (tuning) or nested ones (a run)."""

    def per_joint(prefix: str) -> list[float]:
        if prefix in m:  # circle_tracking's nested form
            return list(m[prefix].values())
        return [v for k, v in m.items() if k.startswith(prefix + ".q")]

    if m.get("diverged"):
        print(f"{name}: diverged at {m.get('diverged_at_s')} s")
        return
    rmse = m.get("rmse.ee")
    if rmse is None:
        rmse = math.hypot(*(v for k, v in m["rmse"].items() if not k.startswith("q")))
    peak = max(per_joint("peak_torque"))
    chattering = sum(per_joint("chattering_index")) / len(per_joint("chattering_index"))
    settling = m["settling_time_s"]
    joints = " ".join(f"{v:.0f}" for v in per_joint("chattering_index"))
    print(
        f"{name}: rmse.ee {rmse:.4g} ({rmse * 1e3:.1f} mm) settling"
        f" {'never' if settling is None else f'{settling:.3f}'}"
        f" peak {peak:.1f} chattering mean {chattering:.3g} per joint {joints}"
        f" bound violations {m['bound_violations']}"
    )


def main() -> None:
    """Print one line per controller or tuning result."""
    for path in sys.argv[1:]:
        with open(path) as f:
            document = json.load(f)
        if "results" in document:
            for name, entry in document["results"].items():
                show(f"{path} {name}", entry)
            continue
        gains = " ".join(f"{k} {v:.4g}" for k, v in document["best"].items())
        print(f"{path}: {gains}")
        show(f"{path} tuned", document["after"])
        print(
            f"{path}: {document['evaluations']} runs,"
            f" {document['generations']} generations, objective {document['cost']:.4g}"
        )


if __name__ == "__main__":
    main()
