"""Tune a controller's gains by differential evolution on the batched simulator.

The documented entry point: ``python examples/tune_gains.py --ctrl smc
--tune smc.k2=1:40 --torque-limit 50`` (see ``--help``). The program itself is
:mod:`toolkit.cli.tune`.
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

from toolkit.cli.tune import entry_point

if __name__ == "__main__":
    entry_point()
