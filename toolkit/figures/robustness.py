"""Figures of the robustness study (Figs 10-12 analogues, chattering, heat map)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..control.registry import describe
from ..exceptions import BoundViolation
from ..sim.disturbances import PaperDisturbance
from ..study.experiment import Run
from ..study.robustness import SWITCHING_VARIANTS, StudyResult, late_error
from .style import (
    DIVERGENCE_GID,
    LOG_FLOOR,
    color_of,
    display_name,
    figure_legend,
    mark_stop,
    new_figure,
    run_label,
    save_figure,
    switching_width,
)
from .tracking import in_plane


def _on_top(name: str) -> bool:
    """Drawn last (the paper's PPSMC, not hidden under RobustPPSMC)."""
    return describe(name).drawn_last


def _order(names) -> list[str]:
    return sorted(names, key=_on_top)


def disturbance_figure(result: StudyResult):
    """Fig. 10: the paper disturbance per joint."""
    t = result.scenario.timing.times
    first = next(r for by in result.runs.values() for r in by.values())
    nv = first.result.tau.shape[1]
    disturbance = PaperDisturbance().for_joints(nv)
    d = np.array([disturbance(x) for x in t])
    fig = new_figure((8, 2 * nv))
    axes = fig.subplots(nv, 1, sharex=True, squeeze=False)[:, 0]
    for j, ax in enumerate(axes):
        ax.plot(t, d[:, j], "k")
        ax.set_ylabel(f"d{j + 1} [N m]")
    axes[0].set_title("Disturbance (our reading of the paper's Fig. 10)")
    axes[-1].set_xlabel("t [s]")
    return fig


def disturbed_path_figure(result: StudyResult, disturbed: dict[str, Run]):
    """Fig. 11: end-effector paths under the disturbance, in the circle's plane."""
    scenario = result.scenario
    labels = [a.upper() for a in scenario.axes]
    desired = in_plane(scenario.path.position(scenario.timing.times), scenario)
    fig = new_figure((6, 6.4))
    ax = fig.subplots()
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=1, label="desired")
    for name in _order(disturbed):
        r = disturbed[name]
        if r.result.ee_position is None:
            continue
        c = color_of(name)
        p = in_plane(r.result.ee_position, scenario)
        ax.plot(p[:, 0], p[:, 1], color=c, lw=1, label=run_label(name, r))
        if r.result.diverged:
            ax.plot(p[-1, 0], p[-1, 1], "x", color=c, ms=9, mew=2, gid=DIVERGENCE_GID)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"{labels[0]} [m]")
    ax.set_ylabel(f"{labels[1]} [m]")
    ax.set_title("End effector under the disturbance (×: where a run stopped)")
    figure_legend(fig, ncol=2)
    return fig


def disturbed_errors_figure(disturbed: dict[str, Run]):
    """Fig. 12: |e_i(t)| under the disturbance (log), with each PPSMC bound."""
    nv = next(iter(disturbed.values())).result.tau.shape[1]
    fig = new_figure((9, 2.75 * nv + 0.8))
    axes = fig.subplots(nv, 1, sharex=True, squeeze=False)[:, 0]
    for name in _order(disturbed):
        r = disturbed[name]
        res, c = r.result, color_of(name)
        top = 3 if _on_top(name) else 2
        for j, ax in enumerate(axes):
            e = np.abs(r.error[:, j])
            label = run_label(name, r) if j == 0 else None
            ax.semilogy(
                res.t,
                np.maximum(e, LOG_FLOOR),
                color=c,
                lw=0.8,
                label=label,
                zorder=top,
            )
            if res.bound is not None:
                ax.semilogy(res.t, res.bound[:, j], ":", color=c, lw=1.6, zorder=top)
            div = res.divergence
            y = float(max(e[-1], LOG_FLOOR))
            if isinstance(div, BoundViolation) and div.joint == j:
                y = abs(div.bound)
            mark_stop(ax, r, c, y)
    for j, ax in enumerate(axes):
        ax.set_ylabel(f"|e{j + 1}| [rad]")
        ax.set_ylim(1e-9, 1)
    axes[0].set_title("Joint errors under the disturbance; dotted: δψ(t); ×: stop")
    axes[-1].set_xlabel("t [s]")
    figure_legend(fig, ncol=3)
    return fig


def _law_of(label: str) -> str:
    """The law of a switching variant's label ("smc sat φ=0.05" -> "smc")."""
    if label in SWITCHING_VARIANTS:
        return SWITCHING_VARIANTS[label][0]
    return label.partition(" ")[0]


def chattering_figure(result: StudyResult):
    """τ1 over t = 1.0-1.2 s: sign against boundary layers, SMC and RPPSMC.

    The first law's variants go on the upper panel, the others' below.
    """
    fig = new_figure((10, 5.4))
    axes = fig.subplots(2, 1, sharex=True)
    notes = []
    laws = {label: _law_of(label) for label in result.switching}
    first_law = next(iter(laws.values()), None)
    for label, r in result.switching.items():
        res = r.result
        window = (res.t >= 1.0) & (res.t <= 1.2)
        ax = axes[0] if laws[label] == first_law else axes[1]
        ax.plot(res.t[window], res.tau[window, 0], lw=0.8, label=display_name(label))
        gains = SWITCHING_VARIANTS[label][1] if label in SWITCHING_VARIANTS else None
        phi = None if gains is None else switching_width(laws[label], gains)
        if phi is not None and window.any():
            ratio = float(np.abs(res.s[window]).max()) / phi
            notes.append((ax, display_name(label), ratio))
    for ax in axes:
        ax.set_ylabel("τ1 [N m]")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        lines = [
            f"{name}:\nmax |s|/φ = {ratio:.1e}" for a, name, ratio in notes if a is ax
        ]
        if len(lines) > 1:
            lines.append("|s| ≪ φ, where\nsat(x) = x ≈ tanh(x):\nthe traces coincide")
        if lines:
            ax.text(
                1.01,
                0.0,
                "\n".join(lines),
                transform=ax.transAxes,
                fontsize=7,
                va="bottom",
            )
    axes[0].set_title("Chattering: sign vs boundary layers (t = 1.0-1.2 s)")
    axes[-1].set_xlabel("t [s]")
    return fig


def _ee_rmse(r: Run, labels: list[str]) -> float | None:
    """RMS of the end-effector error norm = sqrt of the sum of axis MSEs [m]."""
    if r.metrics is None:
        return None
    return float(np.sqrt(sum(r.metrics.rmse[a] ** 2 for a in labels)))


#: Heat-map panels: title, log colour scale, value of a run (None: no value).
def _heatmap_metrics(
    result: StudyResult,
) -> list[tuple[str, bool, Callable[[Run], float | None]]]:
    labels = list(result.scenario.axes)
    projection = result.scenario.projection

    def late(r: Run) -> float | None:
        return None if r.metrics is None else float(late_error(r, projection).max())

    def settling(r: Run) -> float | None:
        return None if r.metrics is None else r.metrics.settling_time_s

    def peak(r: Run) -> float | None:
        return None if r.metrics is None else max(r.metrics.peak_torque.values())

    def chattering(r: Run) -> float | None:
        if r.metrics is None:
            return None
        return sum(r.metrics.chattering_index.values())

    return [
        ("EE RMSE [m]", True, lambda r: _ee_rmse(r, labels)),
        ("max EE axis error after 2 s [m]", True, late),
        ("settling time (‖e‖ < 1 mm) [s]", False, settling),
        ("peak |τ| over joints [N m]", True, peak),
        ("chattering, sum over joints [N m/s]", True, chattering),
    ]


def heatmap_figure(result: StudyResult):
    """Controllers × conditions, one metric per panel; stopped runs in grey."""
    from matplotlib import colormaps
    from matplotlib.colors import LogNorm, Normalize

    conditions = list(result.runs)
    controllers = list(dict.fromkeys(n for by in result.runs.values() for n in by))
    metrics = _heatmap_metrics(result)
    ncols = 3
    nrows = -(-len(metrics) // ncols)
    fig = new_figure((4.6 * ncols, 3.3 * nrows + 0.4))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, (title, log, value) in zip(axes, metrics):
        grid = np.full((len(controllers), len(conditions)), np.nan)
        text = np.full(grid.shape, "", dtype=object)
        for i, name in enumerate(controllers):
            for k, cond in enumerate(conditions):
                r = result.runs[cond].get(name)
                if r is None:
                    continue
                v = value(r)
                div = r.result.divergence
                if div is not None:
                    text[i, k] = f"stopped\n{div.time:.3f} s"
                elif v is None:
                    text[i, k] = "never"
                else:
                    grid[i, k] = v
                    text[i, k] = f"{v:.3g}" if log else f"{v:.3f}"
        finite = grid[np.isfinite(grid)]
        positive = finite[finite > 0]
        norm: Normalize
        if log and positive.size:
            norm = LogNorm(positive.min(), max(positive.max(), positive.min() * 1.01))
            shown = np.where(grid > 0, grid, np.nan)
        else:
            lo = float(finite.min()) if finite.size else 0.0
            hi = float(finite.max()) if finite.size else 1.0
            norm = Normalize(lo, max(hi, lo + 1e-9))
            shown = grid
        cmap = colormaps["viridis"].with_extremes(bad="0.85")
        image = ax.imshow(
            np.ma.masked_invalid(shown), cmap=cmap, norm=norm, aspect="auto"
        )
        fig.colorbar(image, ax=ax, shrink=0.9)
        for i in range(len(controllers)):
            for k in range(len(conditions)):
                v = shown[i, k]
                dark = np.isfinite(v) and norm(v) < 0.6
                ax.text(
                    k,
                    i,
                    text[i, k],
                    ha="center",
                    va="center",
                    fontsize=6.5,
                    color="white" if dark else "black",
                )
        ax.set_xticks(range(len(conditions)), conditions, rotation=30, fontsize=8)
        ax.set_yticks(
            range(len(controllers)), [display_name(n) for n in controllers], fontsize=8
        )
        ax.set_title(title, fontsize=9)
    for ax in axes[len(metrics) :]:
        ax.axis("off")
        ax.text(
            0.0,
            0.5,
            'Grey: no value. "stopped": the run left the valid\nstate space at '
            'that time (PPSMC: its bound);\n"never": ‖e_EE‖ did not stay below '
            "1 mm.\nDefinitions: docs/metrics.md",
            fontsize=8,
            va="center",
            transform=ax.transAxes,
        )
    fig.suptitle(
        f"Robustness study: {len(controllers)} controllers × {len(conditions)} "
        "conditions (colour: log scale except settling)",
        fontsize=10,
    )
    return fig


def save_robustness_figures(result: StudyResult, folder: Path) -> list[Path]:
    """Write the disturbance, disturbed path, joint errors, chattering, heat map."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = [
        save_figure(disturbance_figure(result), folder / "fig10_disturbance.png")
    ]
    disturbed = result.runs.get("disturbance", {})
    if disturbed:
        written.append(
            save_figure(
                disturbed_path_figure(result, disturbed),
                folder / "fig11_path_disturbed.png",
            )
        )
        written.append(
            save_figure(
                disturbed_errors_figure(disturbed),
                folder / "fig12_joint_errors_disturbed.png",
            )
        )
    if result.switching:
        written.append(
            save_figure(chattering_figure(result), folder / "chattering.png")
        )
    written.append(
        save_figure(heatmap_figure(result), folder / "robustness_heatmap.png")
    )
    return written
