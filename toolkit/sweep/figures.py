"""PNG figures of a sweep, from its results table (nothing is re-run).

For each numeric axis, ``<metric>_vs_<key>.png``: the metric against the
axis per controller, the median over the other axes with their min-max
band. For the first two numeric axes, ``<metric>_<key1>_<key2>.png``: one
heat map per controller of the best (lowest) metric over the other axes.
Runs without the metric (diverged, failed) are left out.

For a Monte Carlo sweep, :func:`save_monte_carlo_figures` adds
``mc_<metric>.png`` (per controller, the distribution of the metric over
its completed runs: a box plot over a violin) and ``mc_failure_rate.png``
(per controller, the share of runs that diverged, that left the PPSMC
bound, and that could not start).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..study.plotting import color_of, save_figure
from .results import numeric_keys
from .spec import SweepSpec


def _figure(figsize: tuple[float, float]) -> Any:
    """A Figure outside pyplot: the user's backend is left untouched."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def _safe(name: str) -> str:
    return name.replace(".", "_").replace("/", "_")


def _values(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    return sorted({float(r[key]) for r in rows if r.get(key) is not None})


def save_sweep_figures(
    rows: Sequence[dict[str, Any]],
    spec: SweepSpec,
    metric: str,
    folder: str | Path,
) -> list[Path]:
    """Write the sweep's figures for ``metric`` into ``folder``; return paths.

    Args:
        rows: The sweep's table (:meth:`ResultStore.table`).
        spec: The sweep.
        metric: A metric column, e.g. ``rmse.x`` [m].
        folder: Output folder (created if missing).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    numeric = [k for k in spec.varied_keys if k in numeric_keys(spec)]
    written = []
    for key in numeric:
        fig = _figure((6, 4))
        ax = fig.subplots()
        for name in spec.controllers:
            mine = [
                r for r in rows if r["controller"] == name and r.get(key) is not None
            ]
            xs = _values(mine, key)
            if not xs:
                continue
            stats = []
            for x in xs:
                ys = [r[metric] for r in mine if r[key] == x and r[metric] is not None]
                stats.append((np.median(ys), min(ys), max(ys)) if ys else (np.nan,) * 3)
            mid, low, high = (np.array(s, dtype=float) for s in zip(*stats))
            color = color_of(name)
            ax.plot(xs, mid, "o-", color=color, label=name.upper())
            if len(spec.axes_for(name)) > 1:
                ax.fill_between(xs, low, high, color=color, alpha=0.2)
        ax.set_xlabel(key)
        ax.set_ylabel(metric)
        ax.set_yscale("log")
        ax.legend()
        ax.set_title(f"{metric} against {key}")
        path = folder / f"{_safe(metric)}_vs_{_safe(key)}.png"
        written.append(save_figure(fig, path))
    if len(numeric) >= 2:
        kx, ky = numeric[:2]
        names = [
            n for n in spec.controllers if {kx, ky} <= {a.key for a in spec.axes_for(n)}
        ]
        if names:
            fig = _figure((4.5 * len(names), 4))
            axes = fig.subplots(1, len(names), squeeze=False)[0]
            for ax, name in zip(axes, names):
                mine = [r for r in rows if r["controller"] == name]
                xs, ys = _values(mine, kx), _values(mine, ky)
                grid = np.full((len(ys), len(xs)), np.nan)
                for r in mine:
                    if r[metric] is None:
                        continue
                    i, j = ys.index(float(r[ky])), xs.index(float(r[kx]))
                    grid[i, j] = np.fmin(grid[i, j], r[metric])
                image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
                ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
                ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
                ax.set_xlabel(kx)
                ax.set_ylabel(ky)
                ax.set_title(f"{name.upper()}: {metric} (blank: no value)")
                fig.colorbar(image, ax=ax)
            path = folder / f"{_safe(metric)}_{_safe(kx)}_{_safe(ky)}.png"
            written.append(save_figure(fig, path))
    return written


#: Failure kinds of :func:`failure_rates`, in plotting order.
FAILURES = ("diverged", "bound violated", "failed")


def failure_rates(
    rows: Sequence[dict[str, Any]], spec: SweepSpec
) -> dict[str, dict[str, float]]:
    """Per controller, the share of its runs of each kind of :data:`FAILURES`.

    ``diverged``: the run diverged; ``bound violated``: it completed with
    ``bound_violations`` > 0; ``failed``: it could not start or run.
    """
    rates = {}
    for name in spec.controllers:
        mine = [r for r in rows if r["controller"] == name]
        count = max(len(mine), 1)
        rates[name] = {
            "diverged": sum(r["status"] == "diverged" for r in mine) / count,
            "bound violated": sum(
                r["status"] == "ok" and (r.get("bound_violations") or 0) > 0
                for r in mine
            )
            / count,
            "failed": sum(r["status"] == "failed" for r in mine) / count,
        }
    return rates


def save_monte_carlo_figures(
    rows: Sequence[dict[str, Any]],
    spec: SweepSpec,
    metrics: Sequence[str],
    folder: str | Path,
) -> list[Path]:
    """Distributions per controller and failure rates; return the paths.

    Args:
        rows: The sweep's table.
        spec: The sweep (a Monte Carlo one).
        metrics: Metric columns to draw, one figure each.
        folder: Output folder (created if missing).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = list(spec.controllers)
    pooled = " (pooled over the grid)" if spec.axes else ""
    written = []
    for metric in metrics:
        fig = _figure((1.6 * len(names) + 2.5, 4))
        ax = fig.subplots()
        data = [
            [
                float(r[metric])
                for r in rows
                if r["controller"] == n and r.get(metric) is not None
            ]
            for n in names
        ]
        positions = [i + 1 for i, d in enumerate(data) if d]
        present = [d for d in data if d]
        if present:
            parts = ax.violinplot(present, positions, showextrema=False)
            for body, i in zip(parts["bodies"], positions):
                body.set_facecolor(color_of(names[i - 1]))
                body.set_alpha(0.3)
            ax.boxplot(present, positions=positions, widths=0.25)
        ax.set_xticks(
            range(1, len(names) + 1),
            [f"{n.upper()}\n{len(d)} runs" for n, d in zip(names, data)],
        )
        ax.set_ylabel(metric)
        if present and min(min(d) for d in present) > 0:
            ax.set_yscale("log")
        ax.set_title(f"{metric}: {spec.samples} draws per point{pooled}")
        path = folder / f"mc_{_safe(metric)}.png"
        written.append(save_figure(fig, path))
    rates = failure_rates(rows, spec)
    fig = _figure((1.6 * len(names) + 2.5, 4))
    ax = fig.subplots()
    width = 0.8 / len(FAILURES)
    for k, kind in enumerate(FAILURES):
        xs = [i + (k - 1) * width for i in range(len(names))]
        heights = [100 * rates[n][kind] for n in names]
        bars = ax.bar(xs, heights, width, label=kind)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.set_xticks(range(len(names)), [n.upper() for n in names])
    ax.set_ylabel("runs [%]")
    ax.set_ylim(0, 105)
    ax.legend()
    ax.set_title(f"failure rate over {spec.samples} draws per point{pooled}")
    path = folder / "mc_failure_rate.png"
    written.append(save_figure(fig, path))
    return written
