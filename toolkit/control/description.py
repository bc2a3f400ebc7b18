"""How a control law presents itself: name, colour, surface, units, layer.

Figures, the viewer and the experiment read a law's :class:`ControllerInfo`
(``Controller.info``) instead of tables keyed by controller name, so a new
law brings its own presentation, and a law without one gets
:func:`resolved` defaults.

:class:`Presentation` holds the class-level methods every
:class:`~toolkit.control.Controller` inherits to describe itself (every one
has a default, so a new law works with none of them):

- :meth:`Presentation.description`: the law's :attr:`Presentation.info` with
  its defaults filled in (upper-case name, a spare colour): display name,
  colour (one ``#rrggbb`` for matplotlib and the viewer), the sliding
  variable's formula and unit, whether it has prescribed bounds, whether
  overlays draw it last.
- :meth:`Presentation.sliding_curve`: ė on s = 0 as a function of e, for the
  phase portrait (default None: not drawn).
- :meth:`Presentation.boundary_layer`: the switching law and φ when it is
  ``sat``/``tanh`` (default: read from the gains' ``switching``/``phi``).
- :meth:`Presentation.bound_fraction`: δ of prescribed bounds δψ(t)
  (default None); the bounds themselves are ``ControlOutput.bound``.
- :meth:`Presentation.layer_condition`: the linearised loop inside the layer
  (:class:`~toolkit.control.sampled_layer.LayerCondition`, derived per law;
  default None, no check) and :meth:`Presentation.sampled_layer_warning`,
  the check of that loop under zero-order hold at the control period.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace
from typing import ClassVar, NamedTuple

import numpy as np

from .gains import Gains
from .sampled_layer import LayerCondition, round_up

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


class BoundaryLayer(NamedTuple):
    """A continuous switching law and its layer."""

    switching: str
    """``sat`` or ``tanh``."""
    phi: np.ndarray
    """Layer width φ in units of s, shape (1,) or (nv,) as the gains give it."""


class Presentation:
    """What a law's class says about itself, for figures, the viewer, warnings.

    :class:`~toolkit.control.Controller` inherits it; a law overrides the
    methods its figures need (see the module docstring for each default).
    """

    #: Short name used in tables and on the command line (the law's own:
    #: :attr:`~toolkit.control.controller.Controller.name`).
    name: ClassVar[str]
    #: How the law presents itself; see :meth:`description` for the defaults.
    info: ClassVar[ControllerInfo] = ControllerInfo()

    @classmethod
    def description(cls) -> ControllerInfo:
        """:attr:`info` with its defaults filled in from :attr:`name`.

        A subclass that sets no ``info`` of its own keeps its parent's
        surface, unit and bounds but not its label, colour or ``drawn_last``
        (it is another law on the same figures).
        """
        info = cls.info
        if "info" not in cls.__dict__:
            info = replace(info, label="", color="", drawn_last=False)
        return resolved(info, cls.name)

    @classmethod
    def sliding_curve(
        cls, gains: Gains, joint: int, nv: int, e: np.ndarray
    ) -> np.ndarray | None:
        """ė [rad/s] on the surface s = 0 at errors ``e`` [rad] of one joint.

        For the phase portrait; None (the default) when the law has no fixed
        curve in the (e, ė) plane.

        Args:
            gains: The law's gains.
            joint: Joint index.
            nv: Number of joints the gains are bound to.
            e: Position errors, shape (K,).
        """
        return None

    @classmethod
    def boundary_layer(cls, gains: Gains) -> BoundaryLayer | None:
        """The gains' ``sat``/``tanh`` law and φ; None for ``sign`` or none."""
        kind = getattr(gains, "switching", None)
        if kind is None or kind == "sign":
            return None
        phi = gains.phi  # type: ignore[attr-defined]
        return BoundaryLayer(kind, np.atleast_1d(np.asarray(phi, dtype=float)))

    @classmethod
    def bound_fraction(cls, gains: Gains, nv: int) -> np.ndarray | None:
        """δ per joint, shape (nv,), of prescribed bounds δψ(t); else None."""
        return None

    @classmethod
    def layer_condition(cls, gains: Gains) -> LayerCondition | None:
        """The law's loop inside its boundary layer, linearised at e = 0.

        None (the default) when not derived: no sampled-layer check.
        """
        return None

    @classmethod
    def sampled_layer_warning(cls, gains: Gains, dt: float) -> str | None:
        """Why the boundary layer chatters at period ``dt`` [s], or None.

        The layer's zero-order-hold loop is stable iff Ts (λ + k + g/φ) < 2
        on every joint (:mod:`toolkit.control.sampled_layer`); the message
        names the φ that is needed.
        """
        layer = cls.boundary_layer(gains)
        condition = cls.layer_condition(gains)
        if layer is None or condition is None:
            return None
        need = condition.min_width(dt)
        if np.all(layer.phi > need):
            return None
        loop_gain = float(np.max(condition.loop_gain(dt, layer.phi)))
        fix = (
            "no phi is enough at this period; shorten Ts"
            if not np.all(np.isfinite(need))
            else f"use phi > {round_up(float(np.max(need)))}"
        )
        return (
            f"the {layer.switching} boundary layer's sampled loop gain "
            f"Ts (λ + k + g/φ) is {loop_gain:.3f} >= 2 at Ts = {dt:g} s, so s "
            f"will chatter like sign(s); {fix} (docs/robustness.md)"
        )
