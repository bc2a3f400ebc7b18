"""Derived numbers of docs/theory.md, from the code's defaults.

Run: python docs/checks/theory.py

The FTSMC guard's figures at Table 2's gains and Ts = 1 ms (the defect per
crossing 2β(1 − a/b)ε^(a/b), the band k₄Ts, the capped slope β(a/b)ε^(a/b−1)
and Ts times it at ε = 1e-6 and 1e-12, the ε at which the defect reaches
k₄Ts), then each law's least boundary layer φ* from its
``layer_condition`` (``LayerCondition.min_width``) at Ts = 1 ms, and
PPSMC's two ends (the envelope's 2μ(1 − ψ∞/ψ0) term at t₀, the φ* at t₀ and
once the envelope has closed) to the page's digits.
"""

from __future__ import annotations

import numpy as np

from toolkit.control import CONTROLLERS
from toolkit.control.ftsmc import FTSMCGains
from toolkit.control.ppsmc import PPSMCGains

TS = 1e-3


def guard() -> None:
    """The FTSMC guard's figures."""
    g = FTSMCGains()
    beta, k4, p = float(g.beta[0]), float(g.k4[0]), g.a / g.b
    eps = g.guard
    print(f"FTSMC guard default {eps:g} rad")
    print(f"defect per crossing {2 * beta * (1 - p) * eps**p:.2g}")
    print(f"band k4 Ts {k4 * TS:g}")
    for e in (eps, 1e-12):
        slope = beta * p * e ** (p - 1)
        print(f"capped slope at {e:g}: {slope:.0f} 1/s, Ts times it {TS * slope:.2g}")
    limit = (k4 * TS / (2 * beta * (1 - p))) ** (1 / p)
    print(f"defect reaches k4 Ts at eps = {limit:.2g} rad")


def layers() -> None:
    """φ* of every law that states its layer condition."""
    for name, law in sorted(CONTROLLERS.items()):
        gains = law.gains_type()
        condition = law.layer_condition(gains)
        if condition is None:
            continue
        width = np.max(condition.min_width(TS))
        print(f"{name}: phi* = {width:.4g} at Ts = {TS:g} s")


def ppsmc_ends() -> None:
    """PPSMC's φ* at t₀ (the worst instant) and once the envelope has closed."""
    g = PPSMCGains()
    c, k5, k6, mu = (float(np.ravel(getattr(g, n))[0]) for n in ("c", "k5", "k6", "mu"))
    psi0, psi_inf = float(np.ravel(g.psi0)[0]), float(np.ravel(g.psi_inf)[0])
    envelope = 2.0 * mu * (1.0 - psi_inf / psi0)
    print(f"ppsmc: 2 mu (1 - psi_inf/psi0) = {envelope:.4g} 1/s")
    for label, k in (("t0", k5 + envelope), ("closed envelope", k5)):
        print(f"ppsmc: phi* at {label} = {k6 / (2.0 / TS - c - k):.5g}")


if __name__ == "__main__":
    guard()
    layers()
    ppsmc_ends()
