"""How late ``time.sleep`` wakes up here (docs/deploy.md, "Absolute deadlines").

Run: python docs/checks/sleep_lateness.py

Sleeps 1 ms 300 times at normal priority and prints the lateness of the
wake-up (actual − requested) at p50/p99/max [µs]. A timing: it depends on
the machine and its load (the page states a range).
"""

from __future__ import annotations

import time

import numpy as np


def main() -> None:
    """Print the lateness percentiles."""
    late = np.empty(300)
    for k in range(len(late)):
        start = time.perf_counter()
        time.sleep(1e-3)
        late[k] = (time.perf_counter() - start - 1e-3) * 1e6
    p50, p99 = np.percentile(late, [50, 99])
    print(
        f"time.sleep(1 ms) wakes late by p50 {p50:.0f} / p99 {p99:.0f} / "
        f"max {late.max():.0f} µs"
    )


if __name__ == "__main__":
    main()
