"""Tune a controller's gains by differential evolution on the batched simulator.

The documented entry point: ``python examples/tune_gains.py --ctrl smc
--tune smc.k2=1:40 --torque-limit 50`` (see ``--help``). The program itself is
:mod:`toolkit.cli.tune`.
"""

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

from toolkit.cli.tune import entry_point

if __name__ == "__main__":
    entry_point()
