"""Sweep controllers over a grid of gains and scenario parameters.

The documented entry point: ``python examples/sweep.py --ctrl smc --vary
"smc.k2=5;10"`` (see ``--help``). The program itself is
:mod:`toolkit.cli.sweep`.
"""

from toolkit.cli.sweep import entry_point

if __name__ == "__main__":
    entry_point()
