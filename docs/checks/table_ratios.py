"""Ratios of a ``velocity_sensing.py`` table: each estimate against exact v.

Run: python examples/velocity_sensing.py > out/sensing.md &&
     python docs/checks/table_ratios.py out/sensing.md

Each cell of the table is ``RMSE / chattering``; prints the file, then, per row, each
estimate's RMSE change against the exact column [%] and its chattering
index over the exact column's, and the largest RMSE change of the table.
"""

from __future__ import annotations

import sys


def cells(line: str) -> list[str]:
    """The cells of a Markdown table row."""
    return [c.strip() for c in line.strip().strip("|").split("|")]


def main() -> None:
    """Print the ratios."""
    with open(sys.argv[1]) as f:
        text = f.read()
    print(text, end="")  # the table itself, then its ratios
    lines = [line for line in text.splitlines() if line.startswith("|")]
    header = cells(lines[0])
    first = header.index("exact")
    largest = 0.0
    for line in lines[2:]:
        row = cells(line)
        pairs = [tuple(float(v) for v in c.split(" / ")) for c in row[first:]]
        rmse0, chatter0 = pairs[0]
        shown = []
        for name, (rmse, chatter) in zip(header[first + 1 :], pairs[1:]):
            change = 100 * (rmse / rmse0 - 1)
            largest = max(largest, abs(change))
            ratio = chatter / chatter0
            shown.append(f"{name} RMSE {change:+.1f} % chattering {ratio:.1f}x")
        print(" ".join(row[:first]) + ": " + "; ".join(shown))
    print(f"largest RMSE change {largest:.1f} %")


if __name__ == "__main__":
    main()
