"""One line, and exit 130 or 143, for Ctrl+C or SIGTERM while an example loads.

Each example imports this module first when it runs as a program: importing
the toolkit takes a few tenths of a second, and a signal then would end in a
traceback. The program's wrapper (``toolkit.cli.terminal.run_program``) takes
the signals over once it starts. A signal the program was started with
ignored (a background job's SIGINT) stays ignored.
"""

import os
import signal


def _stop(signum, frame):
    os.write(2, b"interrupted before the run\n")
    os._exit(128 + signum)


for _sig in (signal.SIGINT, signal.SIGTERM):
    if signal.getsignal(_sig) is not signal.SIG_IGN:
        signal.signal(_sig, _stop)
