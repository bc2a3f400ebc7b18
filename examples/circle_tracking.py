"""Track the paper's circle with SMC, FTSMC or PPSMC and report Table 3.

The documented entry point: ``python examples/circle_tracking.py --ctrl ppsmc``
(see ``--help``). The program itself is :mod:`toolkit.cli.circle_tracking`.
"""

from toolkit.cli.circle_tracking import entry_point

if __name__ == "__main__":
    entry_point()
