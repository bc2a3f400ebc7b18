"""Every law side by side on the paper arm: the chattering-accuracy trade-off.

Runs each law (the paper's three, NTSMC, RPPSMC, STA, ASMC, ISMC, each with
and without the disturbance observer, and sat boundary-layer variants of the
switching laws) with its DEFAULT gains under a 50 N m torque limit, nominal
and disturbed (the paper disturbance plus a 20 % mass mismatch); writes a
table (Markdown) and a Pareto figure of chattering index against Cartesian
RMSE. Gains are not tuned here (see docs/controllers.md).

    python examples/compare_laws.py --out out/compare            # 10 s runs
    python examples/compare_laws.py --out out/compare --duration 3
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from toolkit.control.registry import controller_class
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.study import paper_scenario
from toolkit.study.engine import Trial, run_trials
from toolkit.task import Timing

LAWS = ("smc", "ftsmc", "ppsmc", "ntsmc", "rppsmc", "sta", "asmc", "ismc")
#: Laws with a sat boundary-layer variant (their gains have switching/phi).
LAYERED = ("smc", "ntsmc", "asmc", "ismc")
LIMIT = 50.0


def variants(scenario):
    """(label, controller name, scenario) of every variant."""
    out = []
    for law in LAWS:
        for name in (law, f"{law}+dob"):
            out.append((name, name, scenario))
        if law in LAYERED:
            gains = dataclasses.replace(
                scenario.gains_for(law), switching="sat", phi=0.05
            )
            layered = dataclasses.replace(scenario, gains={law: gains})
            for name in (law, f"{law}+dob"):
                out.append((f"{name} sat", name, layered))
    return out


def row(label, case, outcome):
    """The table row of one run (None entries when it did not run)."""
    m = None if outcome.run is None else outcome.run.metrics
    if m is None or outcome.run.result.diverged:
        return {"law": label, "case": case, "diverged": True}
    return {
        "law": label,
        "case": case,
        "rmse_mm": 1e3 * math.hypot(m.rmse["x"], m.rmse["y"]),
        "settling_s": m.settling_time_s,
        "peak_torque": max(m.peak_torque.values()),
        "chattering": float(np.mean(list(m.chattering_index.values()))),
        "violations": m.bound_violations,
        "diverged": False,
    }


def table(rows):
    """The rows as a Markdown table."""
    head = (
        "| law | case | RMSE [mm] | settling [s] | peak τ [N m] "
        "| chattering [N m/s] | bound violations |"
    )
    lines = [head, "|" + "---|" * 7]
    for r in rows:
        if r["diverged"]:
            lines.append(f"| {r['law']} | {r['case']} | diverged | | | | |")
            continue
        settle = "-" if r["settling_s"] is None else f"{r['settling_s']:.3f}"
        lines.append(
            f"| {r['law']} | {r['case']} | {r['rmse_mm']:.2f} | {settle} | "
            f"{r['peak_torque']:.1f} | {r['chattering']:.3g} | {r['violations']} |"
        )
    return "\n".join(lines)


def pareto(rows):
    """Labels of the non-dominated runs (lower RMSE and chattering), per case."""
    front = set()
    for r in rows:
        if r["diverged"]:
            continue
        dominated = any(
            o is not r
            and not o["diverged"]
            and o["case"] == r["case"]
            and o["rmse_mm"] <= r["rmse_mm"]
            and o["chattering"] <= r["chattering"]
            and (o["rmse_mm"] < r["rmse_mm"] or o["chattering"] < r["chattering"])
            for o in rows
        )
        if not dominated:
            front.add((r["law"], r["case"]))
    return front


def figure(rows, front, path):
    """Chattering index against RMSE, nominal and disturbed; front labelled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, case in zip(axes, ("nominal", "disturbed")):
        for r in (r for r in rows if r["case"] == case and not r["diverged"]):
            base = r["law"].split()[0].removesuffix("+dob")
            color = controller_class(base).description().color
            marker = "s" if "+dob" in r["law"] else "o"
            face = "none" if " sat" in r["law"] else color
            on = (r["law"], case) in front
            ax.scatter(
                r["chattering"],
                r["rmse_mm"],
                marker=marker,
                s=60 if on else 30,
                edgecolors=color,
                facecolors=face,
                linewidths=1.5 if on else 0.8,
            )
            if on:
                ax.annotate(
                    r["law"],
                    (r["chattering"], r["rmse_mm"]),
                    fontsize=7,
                    xytext=(4, 3),
                    textcoords="offset points",
                )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{case} (labelled: Pareto front)", fontsize=10)
        ax.set_xlabel("chattering index, mean over joints [N m/s]")
    axes[0].set_ylabel("Cartesian RMSE [mm]")
    fig.suptitle(
        "Chattering vs accuracy, default gains, |τ| ≤ 50 N m "
        "(○ law, □ +dob, hollow: sat φ = 0.05)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    """Run every variant in both cases; write the table and the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", required=True, help="folder for table.md and pareto.png"
    )
    parser.add_argument("--duration", type=float, default=10.0, help="[s] (default 10)")
    args = parser.parse_args(argv)
    base = dataclasses.replace(paper_scenario(), timing=Timing(args.duration))
    cases = {
        "nominal": Conditions(torque_limit=(LIMIT,)),
        "disturbed": Conditions(
            torque_limit=(LIMIT,), disturbance=PaperDisturbance(), mass_scale=1.2
        ),
    }
    trials, labels = [], []
    for case, conditions in cases.items():
        for label, name, scenario in variants(base):
            trials.append(
                Trial(dataclasses.replace(scenario, conditions=conditions), name)
            )
            labels.append((label, case))
    outcomes = run_trials(trials)
    rows = [row(label, case, o) for (label, case), o in zip(labels, outcomes)]
    front = pareto(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = table(rows)
    text += "\n\nPareto front (lower RMSE and chattering):\n" + "\n".join(
        f"- {law} ({case})" for law, case in sorted(front, key=lambda x: (x[1], x[0]))
    )
    (out / "table.md").write_text(text + "\n")
    figure(rows, front, out / "pareto.png")
    print(text)
    print(f"wrote {out / 'table.md'} and {out / 'pareto.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
