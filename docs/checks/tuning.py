"""Computed numbers of docs/tuning.md (the page's python -c commands, runnable).

Run: python docs/checks/tuning.py model-error [ROBOT]
     python docs/checks/tuning.py layer
     python docs/checks/tuning.py phi-table

``model-error``: the largest joint-acceleration error [rad/s²] of the model
against the study's plant (+20 % masses, 0.5 kg payload) along the
reference, per joint (the paper arm without ROBOT). ``layer``: RobustPPSMC's
sampled loop gain at φ = 6, 6.624 and 10, its least φ and the φ the warning
names, at Ts = 1 ms. ``phi-table``: SMC with sat(s/φ) for four φ, nominal
and under the paper disturbance: φ, the chattering index of τ₁ and the
largest Cartesian error after 2 s.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from toolkit import SMC, SMCGains, paper_scenario, prepare, robot_scenario, run
from toolkit.control.robust_ppsmc import RobustPPSMC, RobustPPSMCGains, layer_loop_gain
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.study.robustness import late_error


def model_error(robot: str | None) -> None:
    """The page's model-error command."""
    base = robot_scenario(robot) if robot else paper_scenario()
    conditions = Conditions(mass_scale=1.2, payload=0.5)
    ex = prepare(dataclasses.replace(base, conditions=conditions))
    m, plant, ref = ex.model, ex.plant_conditions.model, ex.reference
    err = [
        plant.forward_dynamics(q, v, m.inverse_dynamics(q, v, a)) - a
        for q, v, a in zip(ref.q, ref.v, ref.a)
    ]
    print(robot or "paper", np.abs(err).max(axis=0).round(2))


def layer() -> None:
    """The loop gain and the least φ."""
    for phi in (6.0, 6.624, 10.0):
        gain = layer_loop_gain(RobustPPSMCGains(phi=phi), 1e-3)
        print(f"phi {phi}: loop gain {np.max(gain):.3f}")
    g = RobustPPSMCGains()
    r_inf = 1 / (g.delta[0] * g.psi_inf[0])
    least = (g.k6[0] + g.eta[0] * r_inf) / (2 / 1e-3 - g.c[0] - g.k5[0])
    print(f"least phi {least:.4g}; 2/Ts - c - k5 = {2 / 1e-3 - g.c[0] - g.k5[0]:g}")
    thin = RobustPPSMCGains(phi=6.0)
    print(f"warning at phi 6: {RobustPPSMC.sampled_layer_warning(thin, 1e-3)}")


def phi_table() -> None:
    """The page's φ table."""
    for cond in (Conditions(), Conditions(disturbance=PaperDisturbance())):
        sc = dataclasses.replace(paper_scenario(), conditions=cond)
        ex = prepare(sc)
        for phi in (0.002, 0.01, 0.05, 0.2):
            r = run(ex, SMC(ex.model, SMCGains(switching="sat", phi=phi)))
            chattering = r.metrics.chattering_index["q1"]
            print(phi, round(chattering, 1), late_error(r, sc.projection).max())


if __name__ == "__main__":
    what, *rest = sys.argv[1:]
    if what == "model-error":
        model_error(rest[0] if rest else None)
    elif what == "layer":
        layer()
    else:
        phi_table()
