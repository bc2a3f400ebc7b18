"""Run ``circle_tracking`` once per argument string, in one process.

Run: python docs/checks/cli_runs.py "--ctrl ppsmc --no-viewer" "--ctrl smc --no-viewer"

Each argument is one command line of ``examples/circle_tracking.py``; the
tables print one after the other, each after a line naming its arguments
(one interpreter, so a page's many short runs cost one start-up).
"""

from __future__ import annotations

import sys

from toolkit.cli import circle_tracking

if __name__ == "__main__":
    for line in sys.argv[1:]:
        print(f"== circle_tracking.py {line}", flush=True)
        circle_tracking.main(line.split())
