"""Derived numbers of docs/robustness.md, from the code's defaults.

Run: python docs/checks/robustness.py

PPSMC's quasi-static margin at ψ∞ (r∞, k₆ δψ∞, the threshold and its z),
RobustPPSMC's sampled boundary layer (r∞η, Ts r∞η, the first-order and the
exact φ*, the flip pole's growth near φ*, the φ* at t₀ and c r∞), and the
paths of measurement noise along a settled 3 s RobustPPSMC run (the standard
deviations of s and of the commanded acceleration per joint, for the study's
σ_q and σ_q̇, and the paper PPSMC's acceleration under the same noise; as in
``tests/docs/test_derivations.py::test_noise_paths``), and the error after 2 s
of SMC with sat(s/0.05) on the 10 s nominal run, and RobustPPSMC's
chattering index with a bare sign over the one with its sat layer.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from toolkit.control import (
    PPSMC,
    SMC,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from toolkit.control.sampled_layer import layer_matrix
from toolkit.study import paper_scenario, prepare, run

TS = 1e-3
NOISE_Q, NOISE_V = 1e-4, 1e-3  # the study's noise levels [rad], [rad/s]


def first(gains: object, name: str) -> float:
    """Joint 1's value of a gain."""
    return float(np.ravel(getattr(gains, name))[0])


def margin() -> None:
    """PPSMC's quasi-static balance at ψ∞."""
    g = PPSMCGains()
    k5, c, k6, delta, psi_inf = (
        first(g, n) for n in ("k5", "c", "k6", "delta", "psi_inf")
    )
    r_inf = 1 / (delta * psi_inf)
    print(f"psi_inf = {psi_inf:g} rad, r_inf = 1/(delta psi_inf) = {r_inf:g} 1/rad")
    print(f"k6 delta psi_inf = {k6 * delta * psi_inf:.3g} rad/s^2")
    z = np.linspace(0.0, 3.0, 300001)
    f = (k5 * c * z + k6) * delta * psi_inf / np.cosh(z) ** 2
    print(f"threshold at psi_inf = {f.max():.4f} rad/s^2 at z = {z[f.argmax()]:.3f}")


def layer() -> None:
    """RobustPPSMC's sampled layer."""
    g = RobustPPSMCGains()
    c, k5, k6, eta, delta, psi_inf, psi0, mu = (
        first(g, n) for n in ("c", "k5", "k6", "eta", "delta", "psi_inf", "psi0", "mu")
    )
    r_inf = 1.0 / (delta * psi_inf)
    gain = k6 + eta * r_inf
    print(f"r_inf eta = {r_inf * eta:g} 1/s^2, Ts r_inf eta = {TS * r_inf * eta:g}")
    print(f"first order: Ts r eta / phi < 2 needs phi > {TS * r_inf * eta / 2:g}")
    exact = gain / (2.0 / TS - c - k5)
    print(f"exact phi* = {exact:.4f}")
    old = gain / (2.0 / (TS * (1 + c * TS / 2)) - k5)
    print(f"former Ts (1 + c Ts/2)(k5 + (k6 + r eta)/phi) < 2: phi > {old:.4f}")
    for phi in (6.615,):
        rho = np.abs(np.linalg.eigvals(layer_matrix(TS, c, k5 + gain / phi))).max()
        print(f"rho - 1 at phi = {phi:g}: {rho - 1:.3e}")
    at_t0 = (k6 + eta / (delta * psi0)) / (
        2.0 / TS - c - k5 - 2.0 * mu * (1 - psi_inf / psi0)
    )
    print(f"phi* at t0 = {at_t0:.3f} (at psi_inf {exact:.3f})")
    phi = first(g, "phi")
    print(f"|s| <= phi bounds |z| by about phi/c = {phi / c:g}")
    print(f"c r_inf = {c * r_inf:.3g} 1/(rad s), r_inf = {r_inf:g} 1/rad")
    on_q, on_v = c * r_inf * NOISE_Q, r_inf * NOISE_V
    print(f"noise on s: c r sigma_q = {on_q:.3g}, r sigma_v = {on_v:.3g}")


def noise() -> None:
    """How the study's noise reaches s and the acceleration, after 2 s of 3."""
    scenario = paper_scenario()
    scenario = dataclasses.replace(
        scenario, timing=dataclasses.replace(scenario.timing, duration=3.0)
    )
    experiment = prepare(scenario)
    robust = RobustPPSMC(experiment.model, RobustPPSMCGains())
    res = run(experiment, robust).result
    rows = np.flatnonzero(res.t >= 2.0)
    rng = np.random.default_rng(0)
    noise_q = rng.normal(0.0, NOISE_Q, (len(rows), 2))
    noise_v = rng.normal(0.0, NOISE_V, (len(rows), 2))

    def spread(ctrl, dq, dv):
        da, ds = [], []
        for j, k in enumerate(rows):
            e, de = res.q[k] - res.q_d[k], res.v[k] - res.v_d[k]
            a0, s0, _ = ctrl.acceleration(res.t[k], e, de, np.zeros(2))
            a1, s1, _ = ctrl.acceleration(res.t[k], e + dq[j], de + dv[j], np.zeros(2))
            da.append(a1 - a0)
            ds.append(s1 - s0)
        return np.std(da, axis=0), np.std(ds, axis=0)

    paper = PPSMC(experiment.model, PPSMCGains())
    for label, dq, dv in (("q", noise_q, 0 * noise_v), ("v", 0 * noise_q, noise_v)):
        acc, s = spread(robust, dq, dv)
        print(
            f"rppsmc {label} noise: std s {s[0]:.4g}, {s[1]:.4g}; "
            f"std acceleration {acc[0]:.3g}, {acc[1]:.3g} rad/s^2"
        )
        acc, _ = spread(paper, dq, dv)
        print(f"ppsmc {label} noise: std acceleration {acc[0]:.3f}, {acc[1]:.3f}")


def boundary_layer_smc() -> None:
    """SMC with sat(s/0.05) on the 10 s nominal run: its error after 2 s."""
    experiment = prepare(paper_scenario())
    gains = SMCGains(switching="sat", phi=0.05)
    res = run(experiment, SMC(experiment.model, gains)).result
    err = (res.ee_position - res.ee_desired)[:, [0, 2]]
    late = np.abs(err[res.t >= 2.0]).max(axis=0)
    print(f"smc sat phi=0.05, 10 s: max error after 2 s {late[0]:.2e}, {late[1]:.2e} m")


def bare_sign() -> None:
    """RobustPPSMC's chattering with a bare sign over its default sat layer."""
    experiment = prepare(paper_scenario())
    index = {}
    for switching in ("sat", "sign"):
        gains = RobustPPSMCGains(switching=switching)
        outcome = run(experiment, RobustPPSMC(experiment.model, gains))
        index[switching] = outcome.metrics.chattering_index["q1"]
    print(
        f"rppsmc chattering q1, 10 s: sat {index['sat']:.1f}, sign "
        f"{index['sign']:.0f}, ratio {index['sign'] / index['sat']:.2g}"
    )


if __name__ == "__main__":
    margin()
    layer()
    noise()
    boundary_layer_smc()
    bare_sign()
