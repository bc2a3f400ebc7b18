"""Track the paper's circle with SMC, FTSMC or PPSMC and report Table 3.

The documented entry point: ``python examples/circle_tracking.py --ctrl ppsmc``
(see ``--help``). The program itself is :mod:`toolkit.cli.circle_tracking`.
"""

import signal
import sys


class _Terminated(KeyboardInterrupt):
    """SIGTERM while the toolkit is imported (its own handler comes later)."""


def _stop(signum, frame):
    raise _Terminated


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, _stop)
    try:
        from toolkit.cli.circle_tracking import entry_point
    except KeyboardInterrupt as stop:  # Ctrl+C or SIGTERM during the imports
        print("interrupted before the simulation", file=sys.stderr)
        sys.exit(143 if isinstance(stop, _Terminated) else 130)
    entry_point()
