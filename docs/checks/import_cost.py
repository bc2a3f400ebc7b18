"""What ``import toolkit`` costs against ``import pinocchio``, best of N each.

Run: python docs/checks/import_cost.py [--repeats 5]

Times ``python -c "import X"`` in fresh interpreters, the two modules
interleaved, and prints the best wall time of each and their ratio (the
ratio is what docs/performance.md states: the times depend on the load).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time


def once(module: str) -> float:
    """Seconds of one fresh interpreter importing ``module``."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", f"import {module}"], check=True)
    return time.perf_counter() - start


def main() -> None:
    """Print the best times and the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    best = {"pinocchio": float("inf"), "toolkit": float("inf")}
    for _ in range(args.repeats):
        for module in best:
            best[module] = min(best[module], once(module))
    for module, seconds in best.items():
        print(f"import {module}: {seconds:.3f} s (best of {args.repeats})")
    print(
        f"import toolkit / import pinocchio: {best['toolkit'] / best['pinocchio']:.2f}x"
    )


if __name__ == "__main__":
    main()
