"""The robustness study: controllers × conditions on the paper scenario.

Conditions (all on the paper's 2-DoF arm and circle, 1 ms control period):

- ``nominal``: the paper's experiment;
- ``disturbance``: the ``paper`` torque disturbance (our reading of Fig. 10:
  d1 = 2 sin(πt) + 1 N m, d2 = sin(πt) N m);
- ``mismatch``: plant links 20 % heavier and a 0.5 kg payload at the end
  effector, the controller keeping the nominal model;
- ``noise``: Gaussian measurement noise, 1e-4 rad on q and 1e-3 rad/s on q̇
  (seed 0);
- ``saturation``: actuators limited to 50 N m (SMC's nominal peak is 35 N m);
- ``combined``: all four at once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scenario import (
    ALL_CONTROLLERS,
    Run,
    Scenario,
    desired_trajectory,
    initial_state,
    load_robot,
    make_controller,
    paper_scenario,
    run,
    run_conditions,
)


@dataclass(frozen=True)
class Condition:
    """Scenario fields of one condition (see :class:`~toolkit.scenario.Scenario`)."""

    disturbance: str = "none"
    mass_scale: float = 1.0
    payload: float = 0.0
    noise_q: float = 0.0
    noise_v: float = 0.0
    torque_limit: tuple[float, ...] = ()


CONDITIONS = {
    "nominal": Condition(),
    "disturbance": Condition(disturbance="paper"),
    "mismatch": Condition(mass_scale=1.2, payload=0.5),
    "noise": Condition(noise_q=1e-4, noise_v=1e-3),
    "saturation": Condition(torque_limit=(50.0,)),
    "combined": Condition("paper", 1.2, 0.5, 1e-4, 1e-3, (50.0,)),
}

STUDY_CONTROLLERS = ("smc", "ftsmc", "ppsmc", "nftsmc", "rppsmc", "ct")


def study(
    controllers: Iterable[str] = STUDY_CONTROLLERS,
    conditions: Iterable[str] = tuple(CONDITIONS),
    duration: float = 10.0,
    progress: Callable[[int, int, str, str], None] | None = None,
) -> tuple[Scenario, dict[str, dict[str, Run]]]:
    """Run every controller under every condition; runs[condition][controller]."""
    base = dataclasses.replace(paper_scenario(), duration=duration)
    model = load_robot(base)
    reference = desired_trajectory(model, base)
    q0, v0 = initial_state(model, base, reference)
    controllers, conditions = list(controllers), list(conditions)
    total, i = len(controllers) * len(conditions), 0
    runs: dict[str, dict[str, Run]] = {}
    for cond in conditions:
        scenario = dataclasses.replace(base, **dataclasses.asdict(CONDITIONS[cond]))
        extra = run_conditions(model, scenario, q0)
        runs[cond] = {}
        for name in controllers:
            i += 1
            if progress:
                progress(i, total, cond, name)
            runs[cond][name] = run(
                model,
                make_controller(name, model),
                scenario,
                reference,
                q0=q0,
                v0=v0,
                conditions=extra,
            )
    return base, runs


def _late(t: np.ndarray) -> float:
    """Start of the "late" window: 2 s, or half of a shorter run."""
    return min(2.0, 0.5 * float(t[-1]))


def _fmt(x: float | None, spec: str = ".2e") -> str:
    return "–" if x is None else format(x, spec)


def markdown_table(runs: dict[str, dict[str, Run]]) -> str:
    """One row per (condition, controller).

    "After 2 s" means the second half for runs shorter than 4 s.
    """
    lines = [
        "| condition | controller | RMSE X, Y [m] | max error X, Y [m] | "
        "max error after 2 s X, Y [m] | settling [s] | peak τ1, τ2 [N m] | "
        "chattering τ1, τ2 [N m/s] | bound violations | diverged |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cond, by_ctrl in runs.items():
        for name, r in by_ctrl.items():
            m, res = r.metrics, r.result
            if m is None:
                lines.append(
                    f"| {cond} | {name} | – | – | – | – | – | – | – | "
                    f"at {res.divergence.time:.3f} s |"
                )
                continue
            err = (res.ee_position - res.ee_desired)[:, [0, 2]]
            late = np.abs(err[res.t >= _late(res.t)]).max(axis=0)
            lines.append(
                f"| {cond} | {name} | {m.rmse['x']:.2e}, {m.rmse['y']:.2e} "
                f"| {m.max_error['x']:.2e}, {m.max_error['y']:.2e} "
                f"| {late[0]:.1e}, {late[1]:.1e} "
                f"| {_fmt(m.settling_time_s, '.3f')} "
                f"| {m.peak_torque['q1']:.1f}, {m.peak_torque['q2']:.1f} "
                f"| {m.chattering_index['q1']:.0f}, {m.chattering_index['q2']:.0f} "
                f"| {m.bound_violations} | no |"
            )
    return "\n".join(lines)


def switching_comparison(duration: float = 10.0) -> dict[str, Run]:
    """SMC and robust PPSMC with sign, sat and tanh switching, nominal run."""
    from .controllers import RobustPPSMCGains, SMCGains

    base = dataclasses.replace(paper_scenario(), duration=duration)
    model = load_robot(base)
    reference = desired_trajectory(model, base)
    variants = {
        "smc sign": ("smc", SMCGains()),
        "smc sat φ=0.05": ("smc", SMCGains(switching="sat", phi=0.05)),
        "smc tanh φ=0.05": ("smc", SMCGains(switching="tanh", phi=0.05)),
        "rppsmc sign": ("rppsmc", RobustPPSMCGains(switching="sign")),
        "rppsmc sat φ=10": ("rppsmc", RobustPPSMCGains()),
    }
    return {
        label: run(model, ALL_CONTROLLERS[n][0](model, g), base, reference)
        for label, (n, g) in variants.items()
    }


def save_study_figures(
    scenario: Scenario,
    runs: dict[str, dict[str, Run]],
    folder: Path,
    duration: float = 10.0,
) -> list[Path]:
    """Figs 10-12 analogues and the chattering comparison; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .disturbances import paper_disturbance
    from .plotting import COLORS

    colors = {
        **COLORS,
        "nftsmc": "tab:purple",
        "rppsmc": "tab:orange",
        "ct": "tab:gray",
    }
    written = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        written.append(folder / name)

    t = scenario.times
    d = np.array([paper_disturbance()(x) for x in t])
    fig, axes = plt.subplots(2, 1, figsize=(8, 4), sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(t, d[:, j], "k")
        ax.set_ylabel(f"d{j + 1} [N m]")
    axes[0].set_title("Disturbance (our reading of the paper's Fig. 10)")
    axes[-1].set_xlabel("t [s]")
    save(fig, "fig10_disturbance.png")

    disturbed = runs.get("disturbance", {})
    if disturbed:
        fig, ax = plt.subplots(figsize=(5.5, 5))
        desired = scenario.circle.position(t)
        ax.plot(desired[:, 0], desired[:, 2], "k--", lw=1, label="desired")
        for name, r in disturbed.items():
            p = r.result.ee_position
            label = name + (" (diverged)" if r.result.diverged else "")
            ax.plot(p[:, 0], p[:, 2], color=colors.get(name), lw=1, label=label)
        ax.set_aspect("equal")
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.legend(fontsize=8)
        ax.set_title("End effector under the disturbance")
        save(fig, "fig11_path_disturbed.png")

        fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
        for j, ax in enumerate(axes):
            for name, r in disturbed.items():
                res = r.result
                e = np.abs(res.q[:, j] - res.q_d[:, j])
                ax.semilogy(
                    res.t,
                    np.maximum(e, 1e-12),
                    color=colors.get(name),
                    lw=0.8,
                    label=name,
                )
                if res.bound is not None:
                    ax.semilogy(res.t, res.bound[:, j], ":", color=colors.get(name))
            ax.set_ylabel(f"|e{j + 1}| [rad]")
            ax.set_ylim(1e-9, 1)
        axes[0].legend(fontsize=7, ncol=3)
        axes[0].set_title("Joint errors under the disturbance; dotted: δψ(t)")
        axes[-1].set_xlabel("t [s]")
        save(fig, "fig12_joint_errors_disturbed.png")

    comparison = switching_comparison(min(duration, 3.0))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for label, r in comparison.items():
        res = r.result
        window = (res.t >= 1.0) & (res.t <= 1.2)
        ax = axes[0] if label.startswith("smc") else axes[1]
        ax.plot(res.t[window], res.tau[window, 0], lw=0.8, label=label)
    for ax in axes:
        ax.set_ylabel("τ1 [N m]")
        ax.legend(fontsize=8)
    axes[0].set_title("Chattering: sign vs boundary layers (t = 1.0-1.2 s)")
    axes[-1].set_xlabel("t [s]")
    save(fig, "chattering.png")
    return written


def switching_table(duration: float = 10.0) -> str:
    """Markdown rows of the chattering comparison."""
    rows = [
        "| variant | chattering τ1, τ2 [N m/s] | max error after 2 s X, Y [m] |",
        "|---|---|---|",
    ]
    for label, r in switching_comparison(duration).items():
        res, m = r.result, r.metrics
        err = np.abs(
            (res.ee_position - res.ee_desired)[:, [0, 2]][res.t >= _late(res.t)]
        )
        late = err.max(axis=0)
        rows.append(
            f"| {label} | {m.chattering_index['q1']:.0f}, "
            f"{m.chattering_index['q2']:.0f} | {late[0]:.1e}, {late[1]:.1e} |"
        )
    return "\n".join(rows)
