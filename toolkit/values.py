"""Equality of frozen parameter objects whose fields may hold numpy arrays.

A dataclass's generated ``__eq__`` compares fields with ``==``, which is
ambiguous for arrays; :class:`ArrayValue` compares them element by element.
"""

from __future__ import annotations

import dataclasses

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
