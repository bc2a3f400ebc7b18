"""PNG figures of a sweep, from its results table (nothing is re-run).

For each numeric axis, ``<metric>_vs_<key>.png``: the metric against the
axis per controller, the median over the other axes with their min-max
band. For the first two numeric axes, ``<metric>_<key1>_<key2>.png``: one
heat map per controller of the best (lowest) metric over the other axes.
Runs without the metric (diverged, failed) have no point there; the
titles say how many runs each figure leaves out.

For a Monte Carlo sweep, :func:`save_monte_carlo_figures` adds
``mc_<metric>.png`` (per controller, the distribution of the metric over
its completed runs, a box plot over a violin, and under it a strip that
counts every run: completed, bound left, diverged otherwise, failed to
start, so a controller that diverged in most draws does not look best)
and ``mc_failure_rate.png`` (per controller, the share of runs of each
reason of :func:`~toolkit.sweep.results.failure_reason`, which partition the non-``ok``
statuses, and the completed runs that touched the bound).

Every axis carries its unit: a parameter's from its schema
(:func:`~toolkit.study.parameters.parameter`), a metric's from
:func:`metric_unit`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..study.parameters import parameter
from ..sweep.results import (
    EE_RMSE,
    FAILURES,
    failure_rates,
    failure_reason,
    numeric_keys,
)
from ..sweep.spec import SweepSpec
from .style import color_of, labelled, new_figure, save_figure

#: Units of the metric columns, by the column's first part (a joint's
#: rmse/max_error is in rad, a Cartesian axis's in m: see :func:`metric_unit`).
_METRIC_UNITS = {
    "settling_time_s": "s",
    "peak_torque": "N m",
    "chattering_index": "N m/s",
    "bound_violations": "samples",
    "diverged_at_s": "s",
    EE_RMSE: "m",
}


def metric_unit(metric: str) -> str:
    """The unit of a metric column (``rmse.x``: m, ``rmse.q1``: rad, ...)."""
    if metric in _METRIC_UNITS:
        return _METRIC_UNITS[metric]
    head, _, label = metric.partition(".")
    if head in _METRIC_UNITS:
        return _METRIC_UNITS[head]
    if head in ("rmse", "max_error"):
        return "rad" if label.startswith("q") and label[1:].isdigit() else "m"
    return ""


def _key_label(key: str) -> str:
    return labelled(key, parameter(key).unit)


def _metric_label(metric: str) -> str:
    return labelled(metric, metric_unit(metric))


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
        fig = new_figure((6, 4), layout=None)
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
        ax.set_xlabel(_key_label(key))
        ax.set_ylabel(_metric_label(metric))
        ax.set_yscale("log")
        ax.legend()
        missing = sum(r.get(metric) is None for r in rows)
        ax.set_title(f"{metric} against {key}" + _left_out(missing))
        path = folder / f"{_safe(metric)}_vs_{_safe(key)}.png"
        written.append(save_figure(fig, path))
    if len(numeric) >= 2:
        kx, ky = numeric[:2]
        names = [
            n for n in spec.controllers if {kx, ky} <= {a.key for a in spec.axes_for(n)}
        ]
        if names:
            fig = new_figure((4.5 * len(names), 4), layout=None)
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
                ax.set_xlabel(_key_label(kx))
                ax.set_ylabel(_key_label(ky))
                ax.set_title(f"{name.upper()}: {metric} (blank: no value)")
                fig.colorbar(image, ax=ax, label=_metric_label(metric))
            path = folder / f"{_safe(metric)}_{_safe(kx)}_{_safe(ky)}.png"
            written.append(save_figure(fig, path))
    return written


def _left_out(count: int) -> str:
    return f"\n({count} runs without a value left out)" if count else ""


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
        fig = new_figure((1.6 * len(names) + 2.5, 5.5), layout=None)
        ax, strip = fig.subplots(2, 1, height_ratios=(3, 1), sharex=True)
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
            [f"{n.upper()}\n{len(d)} with a value" for n, d in zip(names, data)],
        )
        ax.set_ylabel(_metric_label(metric))
        if present and min(min(d) for d in present) > 0:
            ax.set_yscale("log")
        ax.set_title(f"{metric}: {spec.samples} draws per point{pooled}")
        _count_strip(strip, rows, names)
        path = folder / f"mc_{_safe(metric)}.png"
        written.append(save_figure(fig, path))
    rates = failure_rates(rows, spec)
    fig = new_figure((1.6 * len(names) + 2.5, 4), layout=None)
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
    touched = ", ".join(
        f"{n.upper()} {100 * rates[n]['bound touched']:.0f}%" for n in names
    )
    ax.set_title(
        f"runs without metrics, by reason, over {spec.samples} draws per point"
        f"{pooled}\ncompleted but touched the bound: {touched}"
    )
    path = folder / "mc_failure_rate.png"
    written.append(save_figure(fig, path))
    return written


#: Colours of the count strip, by outcome (completed, then FAILURES).
_OUTCOME_COLOURS = ("#4c9a4c", "#c44e52", "#dd8452", "#8c8c8c")


def _count_strip(ax: Any, rows: Sequence[dict[str, Any]], names: list[str]) -> None:
    """Stacked bars of every run per controller: completed, then each reason."""
    outcomes = ("completed", *FAILURES)
    bottoms = np.zeros(len(names))
    for outcome, colour in zip(outcomes, _OUTCOME_COLOURS):
        counts = np.array(
            [
                sum(
                    r["controller"] == n
                    and (failure_reason(r) or "completed") == outcome
                    for r in rows
                )
                for n in names
            ],
            dtype=float,
        )
        bars = ax.bar(
            range(1, len(names) + 1), counts, 0.5, bottom=bottoms, color=colour,
            label=outcome,
        )  # fmt: skip
        ax.bar_label(
            bars,
            [f"{c:.0f}" if c else "" for c in counts],
            label_type="center",
            fontsize=7,
        )
        bottoms += counts
    ax.set_ylabel("runs")
    ax.legend(fontsize=7, ncols=2, loc="upper right")
