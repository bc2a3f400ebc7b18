"""What every figure shares: its making, saving, colours, names and marks.

A figure outside pyplot, PNG saving, the laws' colours and display names,
the marks of a run that stopped early, one legend, plain ticks, axis labels
with units, a law's boundary-layer width.

Nothing here touches pyplot or the user's backend: a figure is a
:class:`matplotlib.figure.Figure` of its own (:func:`new_figure`), written
atomically by :func:`save_figure`. Colours and display names come from each
law's description (:func:`~toolkit.control.registry.describe`), so no figure
switches on a law's name.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Literal

from ..control.gains import Gains
from ..control.registry import colors, controller_class, describe
from ..exceptions import BoundViolation
from ..outputs import atomic_open
from ..study.experiment import Run

#: Colour of each built-in law (and alias), from its description: a
#: snapshot for users of the table; the figures call :func:`color_of`.
COLORS: Mapping[str, str] = MappingProxyType(colors())

#: Gid of the artists that mark where a run stopped (for tests and tools).
DIVERGENCE_GID = "divergence"

#: Smallest value shown on a log axis (exact zeros are drawn there).
LOG_FLOOR = 1e-12


def new_figure(
    figsize: tuple[float, float], layout: Literal["constrained"] | None = "constrained"
):
    """A matplotlib Figure not managed by pyplot (the user's backend untouched).

    Constrained layout (the default) keeps labels, titles and the figure
    legend inside; ``layout=None`` leaves it to :func:`save_figure`'s
    ``tight_layout``.
    """
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout=layout)


def save_figure(fig, path: Path) -> Path:
    """Lay out and write ``fig`` as PNG to ``path`` atomically."""
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)
    return path


def color_of(name: str) -> str:
    """The colour of the law a run's name or label starts with (its description)."""
    return describe(name).color


def display_name(label: str) -> str:
    """A law's display name, then the rest: "smc sat" -> "SMC sat"."""
    _, _, tail = label.partition(" ")
    return describe(label).label + (" " + tail if tail else "")


def stop_note(run: Run) -> str | None:
    """Why and when a run stopped early ("stopped at 0.652 s: ..."), or None."""
    div = run.result.divergence
    if div is None:
        return None
    if isinstance(div, BoundViolation):
        why = f"|e{div.joint + 1}| reached its bound δψ"
    else:
        why = div.reason
    return f"stopped at {div.time:.3f} s: {why}"


def run_label(name: str, run: Run) -> str:
    """Legend label: the controller's name, and why it stopped if it did."""
    note = stop_note(run)
    return display_name(name) + ("" if note is None else f" ({note})")


def mark_stop(ax, run: Run, color, y: float | None = None) -> None:
    """Mark a diverged run on a time axis: a vertical line, a cross at ``y``."""
    div = run.result.divergence
    if div is None:
        return
    ax.axvline(div.time, color=color, ls=":", lw=1.2, gid=DIVERGENCE_GID)
    if y is not None:
        ax.plot([div.time], [y], "x", color=color, ms=9, mew=2, gid=DIVERGENCE_GID)


def figure_legend(fig, ncol: int | None = None) -> None:
    """One legend for the whole figure, below the panels (never on data)."""
    handles, labels, seen = [], [], set()
    for ax in fig.axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in seen and not lab.startswith("_"):
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncol=ncol or min(len(labels), 4),
            fontsize=8,
            frameon=False,
        )


def plain_ticks(ax) -> None:
    """No offset text on y; scientific notation for very small or large."""
    from matplotlib.ticker import ScalarFormatter

    formatter = ScalarFormatter(useOffset=False)
    formatter.set_powerlimits((-3, 4))
    ax.yaxis.set_major_formatter(formatter)


def labelled(name: str, unit: str) -> str:
    """An axis label with its unit: ``rmse.x [m]`` (no unit: the name)."""
    return f"{name} [{unit}]" if unit else name


def switching_width(name: str, gains: Gains) -> float | None:
    """The boundary-layer width φ of law ``name``'s sat/tanh (first joint), or None."""
    layer = controller_class(name).boundary_layer(gains)
    return None if layer is None else float(layer.phi[0])
