"""Figures of the robustness study (Figs 10-12 analogues, chattering)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..sim.disturbances import PaperDisturbance
from .plotting import COLORS, _figure, save_figure
from .robustness import StudyResult


def save_robustness_figures(result: StudyResult, folder: Path) -> list[Path]:
    """Write the disturbance, disturbed path, joint errors and chattering figures."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    scenario = result.scenario
    proj = scenario.projection
    labels = [a.upper() for a in scenario.axes]
    written = []
    t = scenario.timing.times
    first = next(r for by in result.runs.values() for r in by.values())
    nv = first.result.tau.shape[1]
    disturbance = PaperDisturbance().for_joints(nv)
    d = np.array([disturbance(x) for x in t])
    fig = _figure((8, 2 * nv))
    axes = fig.subplots(nv, 1, sharex=True, squeeze=False)[:, 0]
    for j, ax in enumerate(axes):
        ax.plot(t, d[:, j], "k")
        ax.set_ylabel(f"d{j + 1} [N m]")
    axes[0].set_title("Disturbance (our reading of the paper's Fig. 10)")
    axes[-1].set_xlabel("t [s]")
    written.append(save_figure(fig, folder / "fig10_disturbance.png"))

    disturbed = result.runs.get("disturbance", {})
    if disturbed:
        fig = _figure((5.5, 5))
        ax = fig.subplots()
        desired = scenario.circle.position(t) @ proj.T
        ax.plot(desired[:, 0], desired[:, 1], "k--", lw=1, label="desired")
        for name, r in disturbed.items():
            p = r.result.ee_position @ proj.T
            label = name.upper() + (" (diverged)" if r.result.diverged else "")
            ax.plot(p[:, 0], p[:, 1], color=COLORS.get(name), lw=1, label=label)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{labels[0]} [m]")
        ax.set_ylabel(f"{labels[1]} [m]")
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
        ax.set_title("End effector under the disturbance")
        written.append(save_figure(fig, folder / "fig11_path_disturbed.png"))

        fig = _figure((9, 2.75 * nv))
        axes = fig.subplots(nv, 1, sharex=True, squeeze=False)[:, 0]
        for j, ax in enumerate(axes):
            for name, r in disturbed.items():
                res = r.result
                e = np.abs(res.q[:, j] - res.q_d[:, j])
                ax.semilogy(
                    res.t,
                    np.maximum(e, 1e-12),
                    color=COLORS.get(name),
                    lw=0.8,
                    label=name.upper(),
                )
                if res.bound is not None:
                    ax.semilogy(res.t, res.bound[:, j], ":", color=COLORS.get(name))
            ax.set_ylabel(f"|e{j + 1}| [rad]")
            ax.set_ylim(1e-9, 1)
        axes[0].legend(fontsize=7, ncol=3)
        axes[0].set_title("Joint errors under the disturbance; dotted: δψ(t)")
        axes[-1].set_xlabel("t [s]")
        written.append(save_figure(fig, folder / "fig12_joint_errors_disturbed.png"))

    if result.switching:
        fig = _figure((9, 5))
        axes = fig.subplots(2, 1, sharex=True)
        for label, r in result.switching.items():
            res = r.result
            window = (res.t >= 1.0) & (res.t <= 1.2)
            ax = axes[0] if label.startswith("smc") else axes[1]
            ax.plot(res.t[window], res.tau[window, 0], lw=0.8, label=label)
        for ax in axes:
            ax.set_ylabel("τ1 [N m]")
            ax.legend(fontsize=8)
        axes[0].set_title("Chattering: sign vs boundary layers (t = 1.0-1.2 s)")
        axes[-1].set_xlabel("t [s]")
        written.append(save_figure(fig, folder / "chattering.png"))
    return written
