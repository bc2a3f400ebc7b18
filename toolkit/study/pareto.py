"""Pareto fronts with a tie rule: differences below a stated precision are equal.

Every objective is minimised. Two values *tie* on an objective when they
differ by less than its :class:`Tie` (an absolute part plus a part relative
to the larger magnitude): below the precision a table prints, or below the
spread of repeated runs, a difference is not evidence. Under the rule, a
point dominates another when it is no worse on every objective (better,
equal or tied) and better, beyond a tie, on at least one.

:func:`pareto_front` returns each point's :class:`Membership`: on the front
or off it under the tie rule, and whether that depends on a tie, that is,
whether exact comparison (every difference counts) says otherwise:

- ``FRONT``: on the front by both rules;
- ``FRONT_BY_TIE``: on the front only because what beats it exactly does so
  by a tie;
- ``OFF_BY_TIE``: off the front, though exactly no point beats it: what
  beats it under the rule is worse on some objective, but only by a tie;
- ``OFF``: off by both rules.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..exceptions import InvalidParameter


@dataclass(frozen=True)
class Tie:
    """When two values of one objective count as equal.

    a and b tie when |a - b| < absolute + relative * max(|a|, |b|).

    Attributes:
        absolute: Absolute part, in the objective's units (>= 0).
        relative: Part relative to the larger magnitude (>= 0).
    """

    absolute: float = 0.0
    relative: float = 0.0

    def __post_init__(self):
        """Both parts finite and >= 0."""
        for name in ("absolute", "relative"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InvalidParameter(f"Tie.{name} must be >= 0, got {value!r}")

    def ties(self, a: float, b: float) -> bool:
        """True if a and b differ by less than the tolerance."""
        return abs(a - b) < self.absolute + self.relative * max(abs(a), abs(b))


class Membership(enum.Enum):
    """A point's place with respect to the front (see the module docstring)."""

    FRONT = "front"
    FRONT_BY_TIE = "front by a tie"
    OFF_BY_TIE = "off by a tie"
    OFF = "off"

    @property
    def on_front(self) -> bool:
        """On the front under the tie rule."""
        return self in (Membership.FRONT, Membership.FRONT_BY_TIE)


def _dominates(a, b, ties: Sequence[Tie] | None) -> bool:
    """True if a dominates b: no worse everywhere, better somewhere (beyond a tie)."""
    if ties is None:
        return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))
    no_worse = all(x <= y or t.ties(x, y) for x, y, t in zip(a, b, ties))
    better = any(x < y and not t.ties(x, y) for x, y, t in zip(a, b, ties))
    return no_worse and better


def pareto_front(
    points: Sequence[Sequence[float]], ties: Sequence[Tie]
) -> list[Membership]:
    """Each point's membership of the front (all objectives minimised).

    Args:
        points: One tuple of objective values per point, all the same
            length, finite.
        ties: One :class:`Tie` per objective.

    Returns:
        The membership of each point, in the order of ``points``.

    Raises:
        InvalidParameter: points of another length than ``ties``, or a
            value that is not finite.
    """
    rows = [tuple(float(x) for x in p) for p in points]
    for p in rows:
        if len(p) != len(ties):
            raise InvalidParameter(
                f"every point needs {len(ties)} objective values, got {len(p)}"
            )
        if not all(math.isfinite(x) for x in p):
            raise InvalidParameter(f"objective values must be finite, got {p}")
    out = []
    for i, p in enumerate(rows):
        others = [q for j, q in enumerate(rows) if j != i]
        tied = not any(_dominates(q, p, ties) for q in others)
        exact = not any(_dominates(q, p, None) for q in others)
        if tied:
            out.append(Membership.FRONT if exact else Membership.FRONT_BY_TIE)
        else:
            out.append(Membership.OFF_BY_TIE if exact else Membership.OFF)
    return out
