"""docs/own_law.md's run: the example law registered, then the program run.

Run: python docs/checks/own_law.py

Registers ``tests/support/own_law.py``'s PDSat (as
``tests/control/test_own_law.py`` does),
runs ``circle_tracking --ctrl pdsat --duration 2 --set pdsat.k=3`` (its
table: settling time and RMSE) and then with ``--set pdsat.phi=0.0009``
(the layer warning, naming the φ it needs).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the checkout: tests.*
from tests.support.own_law import PDSat  # noqa: E402  (the page's example law)
from toolkit.cli import circle_tracking  # noqa: E402
from toolkit.control import register  # noqa: E402


def main() -> None:
    """Run the page's two commands."""
    register(PDSat)
    circle_tracking.main(
        "--ctrl pdsat --duration 2 --no-viewer --set pdsat.k=3".split()
    )
    circle_tracking.main(
        "--ctrl pdsat --duration 2 --no-viewer --set pdsat.phi=0.0009".split()
    )


if __name__ == "__main__":
    main()
