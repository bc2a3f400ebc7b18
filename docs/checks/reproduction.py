"""Derived numbers of docs/reproduction.md, from the paper scenario's runs.

Run: python docs/checks/reproduction.py

Runs SMC, FTSMC and PPSMC on the paper scenario and prints: the end
effector at q(0), the circle's start and the initial offsets; q_d(0); each
law's least share of the sum of squared errors before 0.5 s [%] and its X
RMSE from 1 s on; the chattering ratios SMC/PPSMC and FTSMC/PPSMC per
joint; δψ∞ and k₆δψ∞; and the time constant τ = 2 RMSE² T / e₀² that the X
RMSE implies, for ours and for the paper's Table 3.
"""

from __future__ import annotations

import numpy as np

import toolkit
from toolkit.control import PPSMCGains
from toolkit.study.metrics import cartesian_error

PAPER_X_RMSE = {"smc": 6.2e-3, "ftsmc": 2.8e-3, "ppsmc": 7.8e-4}


def main() -> None:
    """Print the numbers."""
    experiment = toolkit.prepare(toolkit.paper_scenario())
    ref, model, axes = experiment.reference, experiment.model, experiment.scenario.axes
    frame = experiment.scenario.robot.frame
    start = model.frame_position(np.asarray(experiment.q0), frame)
    goal = model.frame_position(ref.q[0], frame)
    print(f"end effector at q(0): ({start[0]:.4f}, {start[2]:.4f}) m")
    print(f"circle start: ({goal[0]:.4f}, {goal[2]:.4f}) m")
    offset = np.abs(start - goal)
    print(f"initial offset: X {offset[0]:.4f} m, Y {offset[2]:.4f} m")
    print(f"q_d(0): ({ref.q[0][0]:.4f}, {ref.q[0][1]:.4f}) rad")
    chattering, rmse = {}, {}
    duration = float(ref.t[-1] - ref.t[0])
    for name in ("smc", "ftsmc", "ppsmc"):
        done = toolkit.run(experiment, toolkit.make_controller(experiment, name))
        e = cartesian_error(done.result, axes)  # (K, axes)
        t = np.asarray(done.result.t)
        squares = e**2
        share = squares[t < 0.5].sum(axis=0) / squares.sum(axis=0)
        late = np.sqrt(np.mean(squares[t >= 1.0], axis=0))
        print(f"{name}: least share before 0.5 s {100 * share.min():.2f} %")
        print(f"{name}: X RMSE from 1 s on {late[0]:.2g} m")
        chattering[name] = np.array(list(done.metrics.chattering_index.values()))
        rmse[name] = done.metrics.rmse["x"]
    for name in ("smc", "ftsmc"):
        ratio = chattering[name] / chattering["ppsmc"]
        print(f"{name} / ppsmc chattering: " + ", ".join(f"{r:.0f}" for r in ratio))
    g = PPSMCGains()
    band = g.delta[0] * g.psi_inf[0]
    print(f"delta psi_inf = {band:.2g} rad; k6 delta psi_inf = {g.k6[0] * band:.2g}")
    e0 = offset[0]
    for name, value in rmse.items():
        for label, x in (("ours", value), ("paper", PAPER_X_RMSE[name])):
            tau = 2 * x**2 * duration / e0**2
            print(f"{name} {label}: X RMSE {x:.3g} m, tau = {tau * 1e3:.2g} ms")


if __name__ == "__main__":
    main()
