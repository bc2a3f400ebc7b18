"""Robustness study: every controller under disturbance, mismatch, noise, saturation."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

from toolkit.cli.parsing import format_disturbance
from toolkit.cli.terminal import fail, run_program
from toolkit.exceptions import ToolkitError
from toolkit.figures.robustness import save_robustness_figures
from toolkit.outputs import check_output_dir, write_text
from toolkit.study.report import conditions_document, result_entry
from toolkit.study.robustness import (
    STUDY_CONDITIONS,
    STUDY_CONTROLLERS,
    markdown_table,
    study,
    switching_table,
)


def main(argv: list[str] | None = None) -> int:
    """Run the study once, print the table, write JSON, Markdown and figures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--duration", type=float, default=10.0, help="simulated time [s] (default: 10)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/robustness"),
        help="output folder (default: %(default)s)",
    )
    parser.add_argument(
        "--ctrl",
        nargs="+",
        default=list(STUDY_CONTROLLERS),
        choices=list(STUDY_CONTROLLERS),
        help="controllers (default: all six)",
    )
    parser.add_argument(
        "--conditions",
        nargs="+",
        default=list(STUDY_CONDITIONS),
        choices=list(STUDY_CONDITIONS),
        help="conditions (default: all six)",
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    args = parser.parse_args(argv)
    try:
        check_output_dir(args.out, "--out")

        def progress(i, total, condition, ctrl):
            print(f"[{i:2d}/{total}] {condition:<12} {ctrl}", file=sys.stderr)

        result = study(args.ctrl, args.conditions, args.duration, progress)
    except ToolkitError as err:
        return fail(err)
    table = markdown_table(result) + "\n\n" + switching_table(result)
    print(table)
    timing = result.scenario.timing
    document = {
        "scenario": {
            "robot": result.scenario.robot.name,
            "duration_s": timing.duration,
            "dt_s": timing.dt,
        },
        "conditions": {
            name: conditions_document(STUDY_CONDITIONS[name], format_disturbance)
            for name in args.conditions
        },
        "results": {
            cond: {ctrl: result_entry(r) for ctrl, r in by_ctrl.items()}
            for cond, by_ctrl in result.runs.items()
        },
    }
    write_text(args.out / "robustness.json", json.dumps(document, indent=2) + "\n")
    write_text(args.out / "robustness.md", table + "\n")
    print(f"\nwrote {args.out / 'robustness.json'} and {args.out / 'robustness.md'}")
    if not args.no_figures:
        for path in save_robustness_figures(result, args.out):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    run_program(main, "during the study")
