"""PNG figures of a sweep, from its results table (nothing is re-run).

For each numeric axis, ``<metric>_vs_<key>.png``: the metric against the
axis per controller, the median over the other axes with their min-max
band. For the first two numeric axes, ``<metric>_<key1>_<key2>.png``: one
heat map per controller of the best (lowest) metric over the other axes.
Runs without the metric (diverged, failed) are left out.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..study.plotting import COLORS, save_figure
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
            color = COLORS.get(name)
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
