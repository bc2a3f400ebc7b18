"""Text in the 3-D scene: labels, legend entries and animated numbers.

meshcat's browser side draws ``_text`` textures on a 256×256 canvas, so the
HTML carries only the strings. Text is drawn on square planes facing the
camera, with depth testing off so the arms never hide it. A number that
changes during the animation is a row of digit glyphs (ten per place)
whose visibility is animated, keyed only when a digit changes.
"""

from __future__ import annotations

from typing import Any

import meshcat.geometry as mg
import numpy as np

#: Digit places of a readout: hundreds, tens, ones, tenths.
_PLACES = (100.0, 10.0, 1.0, 0.1)
_GLYPH_ADVANCE = 0.42  # [glyph sizes] between digit centres


def _texture(text: str, font_size: int) -> mg.GenericTexture:
    return mg.GenericTexture(
        {
            "type": "_text",
            "text": text,
            "font_size": font_size,
            "font_face": "sans-serif",
        }
    )


def text_object(text: str, size: float, font_size: int = 64) -> mg.Mesh:
    """A square of side ``size`` [m] with ``text`` centred on it, drawn on top."""
    return mg.Mesh(
        mg.Box([size, size, 1e-4]),
        mg.MeshBasicMaterial(
            map=_texture(text, font_size), transparent=True, depthTest=False, side=0
        ),
    )


def plate(width: float, height: float, color: int, opacity: float = 1.0) -> mg.Mesh:
    """A flat coloured rectangle [m], drawn on top of the scene."""
    return mg.Mesh(
        mg.Box([width, height, 1e-4]),
        mg.MeshBasicMaterial(
            color=color, transparent=True, opacity=opacity, depthTest=False, side=0
        ),
    )


def digits(value: float) -> list[int | None]:
    """Digits of ``value`` at each place of :data:`_PLACES` (None: blank).

    Values are clipped to [0, 999.9]; leading zeros are blank, the ones
    digit always shows.
    """
    scaled = int(round(min(max(value, 0.0), 999.9) * 10))
    places: list[int | None] = [scaled // 1000, scaled // 100 % 10, scaled // 10 % 10]
    places.append(scaled % 10)
    if places[0] == 0:
        places[0] = None
        if places[1] == 0:
            places[1] = None
    return places


class Readout:
    """A number shown by digit glyphs below ``node``, animated over frames.

    Args:
        node: meshcat visualizer node that holds the glyphs.
        size: Glyph square side [m].
    """

    def __init__(self, node: Any, size: float):
        self.node = node
        self.size = size
        self._shown: list[int | None] = [-1] * len(_PLACES)  # nothing yet
        for place in range(len(_PLACES)):
            x = (place - 1.5 + (0.35 if place == 3 else 0.0)) * _GLYPH_ADVANCE * size
            for digit in range(10):
                glyph = node[f"d{place}_{digit}"]
                glyph.set_object(text_object(str(digit), size, font_size=200))
                glyph.set_transform(_translation(x, 0.0))
        point = node["point"]
        point.set_object(text_object(".", size, font_size=200))
        point.set_transform(_translation(1.2 * _GLYPH_ADVANCE * size, 0.0))

    def key(self, frame: Any, value: float) -> None:
        """Show ``value`` from this animation frame on (keys changes only)."""
        for place, digit in enumerate(digits(value)):
            before = self._shown[place]
            if digit == before:
                continue
            for d in range(10):
                if before == -1 or d in (digit, before):
                    frame[f"d{place}_{d}"].set_property(
                        "visible", "boolean", d == digit
                    )
            self._shown[place] = digit


def _translation(x: float, y: float) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:2, 3] = [x, y]
    return matrix
