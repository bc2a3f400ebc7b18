"""Robustness study: every controller under disturbance, mismatch, noise, saturation."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from toolkit.report import result_entry
from toolkit.robustness import (
    CONDITIONS,
    STUDY_CONTROLLERS,
    markdown_table,
    save_study_figures,
    study,
    switching_table,
)


def main() -> None:
    """Run the study, print the table, write JSON, Markdown and figures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0, help="[s]")
    parser.add_argument("--out", type=Path, default=Path("out/robustness"))
    parser.add_argument("--ctrl", nargs="+", default=list(STUDY_CONTROLLERS))
    parser.add_argument("--conditions", nargs="+", default=list(CONDITIONS))
    parser.add_argument("--no-figures", action="store_true")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    def progress(i, total, condition, ctrl):
        print(f"[{i:2d}/{total}] {condition:<12} {ctrl}", file=sys.stderr, flush=True)

    scenario, runs = study(args.ctrl, args.conditions, args.duration, progress)
    table = markdown_table(runs) + "\n\n" + switching_table(args.duration)
    print(table)
    document = {
        "scenario": {
            "robot": scenario.robot,
            "duration_s": scenario.duration,
            "dt_s": scenario.dt,
        },
        "conditions": {
            name: dataclasses.asdict(c)
            for name, c in CONDITIONS.items()
            if name in args.conditions
        },
        "results": {
            cond: {ctrl: result_entry(r) for ctrl, r in by_ctrl.items()}
            for cond, by_ctrl in runs.items()
        },
    }
    (args.out / "robustness.json").write_text(json.dumps(document, indent=2) + "\n")
    (args.out / "robustness.md").write_text(table + "\n")
    print(f"\nwrote {args.out / 'robustness.json'} and {args.out / 'robustness.md'}")
    if not args.no_figures:
        for path in save_study_figures(scenario, runs, args.out, args.duration):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
