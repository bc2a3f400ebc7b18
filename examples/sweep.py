"""Sweep controllers over a grid of gains and scenario parameters.

The documented entry point: ``python examples/sweep.py --ctrl smc --grid
smc.k2=5,10`` (see ``--help``; ``--sample KEY=uniform:LO:HI --samples N``
for Monte Carlo). The program itself is
:mod:`toolkit.cli.sweep`.
"""

import os
import signal

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line

    def _stop(signum, frame):
        os.write(2, b"interrupted before the run\n")
        os._exit(128 + signum)

    for _sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(_sig) is not signal.SIG_IGN:
            signal.signal(_sig, _stop)

from toolkit.cli.sweep import entry_point

if __name__ == "__main__":
    entry_point()
