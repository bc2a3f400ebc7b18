"""Frozen, validated gain objects: one base does the checking for every law.

A gains class is a frozen dataclass whose fields are declared with
:func:`positive`, :func:`fraction`, :func:`odd_integer`, :func:`positive_number`
or :func:`switching_law`; :class:`Gains` validates each field by its kind,
turns array gains into read-only float arrays, and runs the class's own
cross-field :meth:`Gains.validate`. Error messages name ``Class.field``, the
rule and the value received.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..exceptions import DimensionMismatch, InvalidGains
from ..values import ArrayValue
from .sliding_surfaces import SWITCHING_LAWS


def positive(default: float, unit: str = "") -> Any:
    """A positive finite gain, scalar or per joint (read-only float array)."""
    return field(default=default, metadata={"kind": "positive", "unit": unit})


def fraction(default: float, unit: str = "") -> Any:
    """A gain in the open interval (0, 1), scalar or per joint."""
    return field(default=default, metadata={"kind": "fraction", "unit": unit})


def odd_integer(default: int) -> Any:
    """A positive odd integer (exponent numerators and denominators)."""
    return field(default=default, metadata={"kind": "odd"})


def positive_number(default: float, unit: str = "") -> Any:
    """A positive finite scalar (a float, not per joint)."""
    return field(default=default, metadata={"kind": "number", "unit": unit})


def switching_law(default: str = "sign") -> Any:
    """Name of the switching law: ``sign``, ``sat`` or ``tanh`` (keyword only)."""
    return field(default=default, metadata={"kind": "law"}, kw_only=True)


def layer_width(default: float = 0.05) -> Any:
    """Boundary-layer width φ of ``sat``/``tanh`` (keyword only), in units of s."""
    return field(
        default=default, metadata={"kind": "positive", "unit": "s"}, kw_only=True
    )


def _array(value: Any, owner: str, name: str, rule: str, ok) -> np.ndarray:
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidGains(f"{owner}.{name} must be {rule}, got {value!r}") from None
    if array.size == 0 or not np.all(np.isfinite(array)) or not np.all(ok(array)):
        shown = array.tolist() if array.size else value
        raise InvalidGains(f"{owner}.{name} must be {rule}, got {shown}")
    array.setflags(write=False)
    return array


def _check(kind: str, value: Any, owner: str, name: str) -> Any:
    if kind == "positive":
        return _array(value, owner, name, "positive and finite", lambda x: x > 0)
    if kind == "fraction":
        return _array(value, owner, name, "in (0, 1)", lambda x: (x > 0) & (x < 1))
    if kind == "odd":
        whole = isinstance(value, (int, np.integer)) or (
            isinstance(value, (float, np.floating))
            and math.isfinite(value)
            and float(value).is_integer()
        )
        if isinstance(value, bool) or not whole or value <= 0 or int(value) % 2 == 0:
            raise InvalidGains(
                f"{owner}.{name} must be a positive odd integer, got {value}"
            )
        return int(value)
    if kind == "number":
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise InvalidGains(
                f"{owner}.{name} must be a positive number, got {value!r}"
            ) from None
        if not (math.isfinite(number) and number > 0.0):
            raise InvalidGains(
                f"{owner}.{name} must be positive and finite, got {value}"
            )
        return number
    if kind == "law":
        if value not in SWITCHING_LAWS:
            raise InvalidGains(
                f"{owner}.{name} must be one of {', '.join(SWITCHING_LAWS)}, got "
                f"{value!r}"
            )
        return value
    raise AssertionError(f"unknown field kind {kind!r}")  # a programming error


@dataclass(frozen=True, eq=False)
class Gains(ArrayValue):
    """Base of every controller's gains: validates and freezes the fields."""

    def __post_init__(self):
        """Validate each field by its kind, then the cross-field rules."""
        owner = type(self).__name__
        for f in fields(self):
            kind = f.metadata.get("kind")
            if kind is not None:
                object.__setattr__(
                    self, f.name, _check(kind, getattr(self, f.name), owner, f.name)
                )
        self.validate()

    def validate(self) -> None:
        """Cross-field rules of a concrete class (default: none)."""

    def per_joint(self, name: str, nv: int) -> np.ndarray:
        """Gain ``name`` broadcast to shape (nv,) (a fresh, writable copy).

        Raises:
            DimensionMismatch: if it has neither 1 nor nv values.
        """
        gain = np.asarray(getattr(self, name), dtype=float)
        if gain.size == 1:
            return np.full(nv, float(gain.reshape(-1)[0]))
        if gain.size != nv:
            raise DimensionMismatch(
                f"{type(self).__name__}.{name} has {gain.size} values but the robot "
                f"has nv = {nv} joints; give 1 or {nv} values"
            )
        return gain.astype(float).reshape(nv)

    def first_shared_difference(self, other: Gains) -> str | None:
        """First field that must be shared across a batch and differs, or None.

        Per-joint gains (``positive``/``fraction`` fields) may differ between
        runs of a batch; exponents, scalars and the switching law may not.
        """
        for f in fields(self):
            if f.metadata.get("kind") in ("positive", "fraction"):
                continue
            if getattr(self, f.name) != getattr(other, f.name):
                return f.name
        return None
