"""PNG figures of a circle-tracking study, after the paper's Figs 4-9."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..outputs import atomic_open
from .experiment import Run
from .scenario import Scenario

COLORS = {
    "smc": "tab:blue",
    "ftsmc": "tab:green",
    "ppsmc": "tab:red",
    "ntsmc": "tab:purple",
    "nftsmc": "tab:purple",
    "rppsmc": "tab:orange",
    "ct": "tab:gray",
}


def _figure(figsize: tuple[float, float]):
    """A matplotlib Figure not managed by pyplot (the user's backend untouched)."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def save_figure(fig, path: Path) -> Path:
    """Lay out and write ``fig`` as PNG to ``path`` atomically."""
    fig.tight_layout()
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)
    return path


def save_figures(
    runs: Mapping[str, Run], scenario: Scenario, folder: str | Path
) -> list[Path]:
    """Write path, Cartesian, joint, error and torque figures; return paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    labels = list(scenario.axes)
    proj = scenario.projection
    first = next(iter(runs.values()))
    t_ref = scenario.timing.times
    desired = scenario.circle.position(t_ref) @ proj.T
    written = []

    def save(fig, name):
        written.append(save_figure(fig, folder / name))

    # Fig. 4: end-effector path.
    fig = _figure((5.5, 5))
    ax = fig.subplots()
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=1, label="desired")
    for name, r in runs.items():
        p = r.result.ee_position @ proj.T
        ax.plot(p[:, 0], p[:, 1], color=COLORS.get(name), lw=1.2, label=name.upper())
    ax.set_xlabel(f"{labels[0].upper()} [m]")
    ax.set_ylabel(f"{labels[1].upper()} [m]")
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title("End-effector trajectory")
    save(fig, "ee_path.png")

    # Figs. 5-6: Cartesian tracking and error.
    fig = _figure((10, 2.6 * len(labels)))
    axes = fig.subplots(len(labels), 2, squeeze=False)
    for i, label in enumerate(labels):
        axes[i, 0].plot(t_ref, desired[:, i], "k--", lw=1, label="desired")
        for name, r in runs.items():
            p = r.result.ee_position @ proj.T
            d = r.result.ee_desired @ proj.T
            c = COLORS.get(name)
            axes[i, 0].plot(r.result.t, p[:, i], color=c, lw=1, label=name.upper())
            axes[i, 1].plot(r.result.t, p[:, i] - d[:, i], color=c, lw=1)
        axes[i, 0].set_ylabel(f"{label.upper()} [m]")
        axes[i, 1].set_ylabel(f"error {label.upper()} [m]")
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    save(fig, "cartesian_tracking.png")

    # Figs. 7-8: joint tracking and errors with the PPSMC bounds.
    nv = first.result.q.shape[1]
    fig = _figure((13, 2.6 * nv))
    axes = fig.subplots(nv, 3, squeeze=False)
    for j in range(nv):
        axes[j, 0].plot(
            first.result.t, first.result.q_d[:, j], "k--", lw=1, label="desired"
        )
        for name, r in runs.items():
            res, c = r.result, COLORS.get(name)
            e = res.q[:, j] - res.q_d[:, j]
            axes[j, 0].plot(res.t, res.q[:, j], color=c, lw=1, label=name.upper())
            for ax in axes[j, 1:]:
                ax.plot(res.t, e, color=c, lw=1)
                if res.bound is not None:
                    ax.plot(res.t, res.bound[:, j], "k:", lw=1)
                    ax.plot(res.t, -res.bound[:, j], "k:", lw=1)
        axes[j, 0].set_ylabel(f"q{j + 1} [rad]")
        axes[j, 1].set_ylabel(f"e{j + 1} [rad]")
        axes[j, 2].set_xlim(0, min(1.0, scenario.timing.duration))
        axes[j, 2].set_title("first second; dotted: ±δψ(t)", fontsize=8)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    save(fig, "joint_tracking.png")

    # Fig. 9: control torques.
    fig = _figure((9, 2.6 * nv))
    axes = fig.subplots(nv, 1, squeeze=False)
    for j in range(nv):
        for name, r in runs.items():
            axes[j, 0].plot(
                r.result.t,
                r.result.tau[:, j],
                color=COLORS.get(name),
                lw=0.8,
                label=name.upper(),
            )
        axes[j, 0].set_ylabel(f"tau{j + 1} [N m]")
        lim = np.percentile(
            np.abs(np.concatenate([r.result.tau[:, j] for r in runs.values()])), 99.5
        )
        axes[j, 0].set_ylim(-1.3 * lim, 1.3 * lim)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title("Control torques (y range: 99.5th percentile)")
    save(fig, "torques.png")
    return written
