"""How a control law presents itself: name, colour, surface, units.

Figures, the viewer and the experiment read a law's :class:`ControllerInfo`
(``Controller.info``) instead of tables keyed by controller name, so a new
law brings its own presentation, and a law without one gets
:func:`resolved` defaults.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace

#: Colours for laws that name none: matplotlib's tab10 colours no built-in
#: law uses (brown, pink, olive, cyan), picked by a hash of the law's name.
SPARE_COLORS = ("#8c564b", "#e377c2", "#bcbd22", "#17becf")


@dataclass(frozen=True)
class ControllerInfo:
    """A law's presentation in figures, the viewer and warnings.

    Attributes:
        label: Display name ("SMC"); empty: the law's name in upper case.
        color: Colour as ``#rrggbb``, the one source of both the figures'
            and the viewer's colour; empty: a spare colour (see
            :data:`SPARE_COLORS`).
        surface: Formula of the sliding variable ("s = ė + λe"); empty when
            the law has none worth naming.
        surface_unit: Unit of s ("rad/s").
        prescribed: The law reports prescribed error bounds (its
            ``Acceleration.bound``, ±δψ(t)) and gives their fraction δ of the
            envelope through ``Controller.bound_fraction``.
        drawn_last: Overlays draw this law above the others (so it is not
            hidden under a variant).
    """

    label: str = ""
    color: str = ""
    surface: str = ""
    surface_unit: str = ""
    prescribed: bool = False
    drawn_last: bool = False

    @property
    def rgb(self) -> tuple[float, float, float]:
        """:attr:`color` as RGB in [0, 1] (for the viewer)."""
        value = self.color.lstrip("#")
        red, green, blue = (int(value[i : i + 2], 16) / 255.0 for i in (0, 2, 4))
        return (red, green, blue)

    @property
    def surface_text(self) -> str:
        """Formula and unit, "s = ė + λe, rad/s" (either may be empty)."""
        return ", ".join(part for part in (self.surface, self.surface_unit) if part)


def spare_color(name: str) -> str:
    """A colour for a law that names none, the same for the same name."""
    return SPARE_COLORS[zlib.crc32(name.encode()) % len(SPARE_COLORS)]


def resolved(info: ControllerInfo, name: str) -> ControllerInfo:
    """``info`` with the defaults filled in for the law called ``name``."""
    return replace(
        info,
        label=info.label or name.upper(),
        color=info.color or spare_color(name),
    )
