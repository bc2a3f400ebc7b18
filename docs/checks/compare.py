"""Derived numbers of docs/controllers.md's comparison, from its table.

Run: python examples/compare_laws.py --out out/compare --objective both \
         2> out/compare.log &&
     python docs/checks/compare.py out/compare/table.md [out/compare.log]

Reads the runs' table that ``compare_laws.py`` writes and prints, per tuning
objective and case, the ranges of RMSE and chattering over the laws that
did not diverge; RPPSMC against ASMC sat (tuned and run nominal: the RMSE
difference and the chattering ratio); and, run disturbed, each sat
variant's disturbed-tuned gains against its nominal-tuned ones (the RMSE
difference in mm and the chattering change in %). With the command's
stderr (its ``tuned LABEL: cost C, N runs, T s`` lines), prints it and the
tuning runs per objective (a label seen again starts the next objective).
"""

from __future__ import annotations

import re
import sys


def cells(line: str) -> list[str]:
    """The cells of a Markdown table row."""
    return [c.strip() for c in line.strip().strip("|").split("|")]


def runs(text: str) -> dict[tuple[str, str, str], tuple[float, float]]:
    """(law, tuned on, case) -> (RMSE [mm], chattering [N m/s]) of each run."""
    out = {}
    for line in text.splitlines():
        if not line.startswith("|"):
            continue
        row = cells(line)
        if len(row) < 7 or row[1] not in ("nominal", "disturbed"):
            continue
        try:
            out[(row[0], row[1], row[2])] = (float(row[3]), float(row[6]))
        except ValueError:  # a diverged run
            continue
    return out


def main() -> None:
    """Print the derived numbers."""
    with open(sys.argv[1]) as f:
        table = runs(f.read())
    for tuned in ("nominal", "disturbed"):
        for case in ("nominal", "disturbed"):
            some = [v for (_, t, c), v in table.items() if (t, c) == (tuned, case)]
            rmse = [r for r, _ in some]
            chat = [c for _, c in some]
            print(
                f"tuned {tuned}, run {case}: RMSE {min(rmse):.2f}-{max(rmse):.2f} mm, "
                f"chattering {min(chat):.3g}-{max(chat):.3g} N m/s"
            )
    rp, asmc = (
        table[("rppsmc", "nominal", "nominal")],
        table[("asmc sat", "nominal", "nominal")],
    )
    print(
        f"rppsmc against asmc sat, nominal: {asmc[0] - rp[0]:.2f} mm better "
        f"at {rp[1] / asmc[1]:.3g} times the chattering"
    )
    for law in (
        "smc sat",
        "smc+dob sat",
        "asmc sat",
        "asmc+dob sat",
        "ismc sat",
        "ismc+dob sat",
    ):
        nominal = table[(law, "nominal", "disturbed")]
        disturbed = table[(law, "disturbed", "disturbed")]
        print(
            f"{law}, run disturbed, tuned disturbed against tuned nominal: "
            f"RMSE {nominal[0] - disturbed[0]:.2f} mm better, chattering "
            f"{100 * (1 - disturbed[1] / nominal[1]):.0f} % less "
            f"({nominal[1]:g} -> {disturbed[1]:g})"
        )


def tuning_runs(log: str) -> None:
    """Print the log and the tuning runs per objective."""
    print(log, end="")
    totals: list[int] = []
    seen: set[str] = set()
    for match in re.finditer(r"^tuned (.+?): cost .*?, (\d+) runs", log, re.M):
        label, count = match.group(1), int(match.group(2))
        if not totals or label in seen:
            totals.append(0)
            seen = set()
        seen.add(label)
        totals[-1] += count
    print(f"tuning runs per objective: {', '.join(map(str, totals))}")


if __name__ == "__main__":
    main()
    if len(sys.argv) > 2:
        with open(sys.argv[2]) as f:
            tuning_runs(f.read())
