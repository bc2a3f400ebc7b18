"""Equality of frozen parameter objects whose fields may hold numpy arrays.

A dataclass's generated ``__eq__`` compares fields with ``==``, which is
ambiguous for arrays; :class:`ArrayValue` compares them element by element.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Hashable, Mapping
from pathlib import PurePath

import numpy as np


def values_equal(a: object, b: object) -> bool:
    """Equal values: same type, fields equal, arrays equal element by element."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return (
            type(a) is type(b)
            and len(a) == len(b)
            and all(values_equal(x, y) for x, y in zip(a, b))
        )
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return type(a) is type(b) and all(
            values_equal(getattr(a, f.name), getattr(b, f.name))
            for f in dataclasses.fields(a)
        )
    return bool(a == b)


class ArrayValue:
    """Mixin: ``==`` by :func:`values_equal` (use with ``dataclass(eq=False)``)."""

    def __eq__(self, other: object) -> bool:
        """Same type and equal fields, arrays compared element by element."""
        return values_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


def canonical(value: object) -> Hashable:
    """A hashable form of a parameter value, equal exactly when the values are.

    Floats keep every bit (numpy scalars and arrays become Python floats in
    nested tuples); dataclasses become their type name and fields, mappings
    their sorted items, paths their text.
    """
    if isinstance(value, np.ndarray):
        return ("array", value.shape, tuple(canonical(x) for x in value.ravel()))
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (tuple, list)):
        return (type(value).__name__, tuple(canonical(x) for x in value))
    if isinstance(value, Mapping):
        items = ((canonical(k), canonical(v)) for k, v in value.items())
        return ("mapping", tuple(sorted(items, key=repr)))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (
            type(value).__qualname__,
            tuple(
                (f.name, canonical(getattr(value, f.name)))
                for f in dataclasses.fields(value)
            ),
        )
    if isinstance(value, PurePath):
        return ("path", str(value))
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"no canonical form for {type(value).__name__}")
