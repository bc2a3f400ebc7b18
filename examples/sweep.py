"""Sweep controllers over a grid of gains and scenario parameters.

The documented entry point: ``python examples/sweep.py --ctrl smc --grid
smc.k2=5,10`` (see ``--help``; ``--sample KEY=uniform:LO:HI --samples N``
for Monte Carlo). The program itself is
:mod:`toolkit.cli.sweep`.
"""

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

from toolkit.cli.sweep import entry_point

if __name__ == "__main__":
    entry_point()
