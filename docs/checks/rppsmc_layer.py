"""RobustPPSMC's τ₁ variation over 2–3 s and 9–10 s for φ about φ* = 6.624.

Run: python docs/checks/rppsmc_layer.py

The command of docs/robustness.md ("Sampling sets a lower bound on φ"),
as a script: ten 10 s paper runs, one per φ; prints φ, then the total
variation of τ (per joint, N m) over 2–3 s and over 9–10 s.
"""

from __future__ import annotations

import numpy as np

from toolkit import RobustPPSMC, RobustPPSMCGains, paper_scenario, prepare, run


def variation(t: np.ndarray, tau: np.ndarray, a: float, b: float) -> np.ndarray:
    """Total variation of τ per joint over a ≤ t < b [N m], to 0.1."""
    window = tau[(t >= a) & (t < b)]
    return np.abs(np.diff(window, axis=0)).sum(axis=0).round(1)


def main() -> None:
    """Print φ and the two variations."""
    ex = prepare(paper_scenario())
    for phi in (6.0, 6.5, 6.58, 6.6, 6.615, 6.62, 6.63, 6.65, 7.0, 10.0):
        res = run(ex, RobustPPSMC(ex.model, RobustPPSMCGains(phi=phi))).result
        print(phi, variation(res.t, res.tau, 2, 3), variation(res.t, res.tau, 9, 10))


if __name__ == "__main__":
    main()
