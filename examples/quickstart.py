"""Track the paper's circle with PPSMC through the Python API, in a few lines.

Run: python examples/quickstart.py [--duration 10]
"""

from __future__ import annotations

import argparse

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import numpy as np

from toolkit import PPSMC, PPSMCGains, paper_scenario, prepare, simulate
from toolkit.cli.terminal import run_program


def main(argv: list[str] | None = None) -> int:
    """Simulate PPSMC on the paper arm; print the final Cartesian error [m]."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--duration", type=float, default=10.0, help="simulated time [s]"
    )
    args = parser.parse_args(argv)
    if not 0 < args.duration <= 10.0:  # one line, exit 2, before anything runs
        parser.error(f"--duration must be in (0, 10] s, got {args.duration:g}")

    scenario = paper_scenario()  # Table 1 arm, eq. (66) circle, Table 2 gains
    experiment = prepare(scenario)  # URDF -> Pinocchio model, IK reference
    model, reference = experiment.model, experiment.reference

    gains = PPSMCGains(
        psi0=0.3,  # [rad] envelope at t = 0
        psi_inf=0.002,  # [rad] envelope as t -> infinity
        mu=10.0,  # [1/s] envelope decay
        c=100.0,  # [1/s] surface slope
    )
    controller = PPSMC(model, gains)  # works on any URDF arm

    steps = round(args.duration / scenario.timing.dt) + 1
    result = simulate(
        model, controller, reference.head(steps), experiment.q0, experiment.v0
    )
    assert result.ee_position is not None and result.ee_desired is not None
    error = np.linalg.norm(result.ee_position[-1] - result.ee_desired[-1])
    print(f"diverged: {result.diverged}")
    print(f"final |e| = {error:.2e} m (should be < 1e-6 after 2 s)")
    return 0


if __name__ == "__main__":
    run_program(main, "during the run")
