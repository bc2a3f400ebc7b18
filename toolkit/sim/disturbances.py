"""Additive joint-torque disturbances d(t) for M q̈ + C q̇ + G = τ + d.

A disturbance is any callable ``d(t) -> (nv,)`` in [N m]. This module has
the common ones as frozen, validated values: sums of sinusoids with offsets,
steps, and :class:`PaperDisturbance` (the paper's Figure 10 is missing from
its text, so the built-in choice is ours: d1 = 2 sin(πt) + 1 N m, d2 = sin(πt)
N m on the 2-DoF arm, scaled per joint for other arms). Their command-line
text is the programs' (``toolkit.cli.parsing``: ``parse_disturbance`` reads
it, ``format_disturbance`` writes it).
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter
from ..values import ArrayValue

#: Additive joint-torque disturbance d(t) in [N m], shape (nv,).
Disturbance = Callable[[float], np.ndarray]


def _values(value: npt.ArrayLike, owner: str, name: str, minimum=None) -> np.ndarray:
    try:
        array = np.array(value, dtype=float).reshape(-1)
        numbers = np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):
        array, numbers = np.empty(0), False
    if not numbers or array.size == 0 or not np.all(np.isfinite(array)):
        raise InvalidParameter(
            f"{owner}.{name} must be finite numbers (one or a list of "
            f"them), got {reprlib.repr(value)}"
        )
    if minimum is not None and np.any(array < minimum):
        raise InvalidParameter(
            f"{owner}.{name} must be >= {minimum:g}, got {array.tolist()}"
        )
    array.setflags(write=False)
    return array


def _for_joints(array: np.ndarray, nv: int, what: str) -> np.ndarray:
    if array.size not in (1, nv):
        raise InvalidParameter(
            f"disturbance {what} has {array.size} values for a {nv}-joint arm; "
            f"give 1 or {nv}"
        )
    return np.broadcast_to(array, (nv,)).copy()


@dataclass(frozen=True, eq=False)
class Sinusoid(ArrayValue):
    """d_i(t) = offset_i + amplitude_i sin(2π frequency_i t + phase_i).

    Each field has 1 value (every joint) or nv values.

    Attributes:
        amplitude: [N m].
        frequency: [Hz], >= 0.
        offset: [N m].
        phase: [rad].
    """

    amplitude: npt.ArrayLike
    frequency: npt.ArrayLike
    offset: npt.ArrayLike = 0.0
    phase: npt.ArrayLike = 0.0

    def __post_init__(self):
        """Validate: finite values, non-negative frequencies."""
        for name in ("amplitude", "frequency", "offset", "phase"):
            minimum = 0.0 if name == "frequency" else None
            value = _values(getattr(self, name), "Sinusoid", name, minimum)
            object.__setattr__(self, name, value)

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        amplitude, frequency = np.asarray(self.amplitude), np.asarray(self.frequency)
        angle = 2.0 * math.pi * frequency * t + np.asarray(self.phase)
        return np.asarray(self.offset) + amplitude * np.sin(angle)

    def for_joints(self, nv: int) -> Sinusoid:
        """The same sinusoid with every field of shape (nv,).

        Raises:
            InvalidParameter: a field with neither 1 nor nv values.
        """
        names = ("amplitude", "frequency", "offset", "phase")
        return Sinusoid(*(_for_joints(getattr(self, n), nv, n) for n in names))


@dataclass(frozen=True, eq=False)
class Step(ArrayValue):
    """d(t) = value for t >= time [s], else 0 (value in [N m], 1 or nv values)."""

    time: float
    value: npt.ArrayLike

    def __post_init__(self):
        """Validate: finite time and values."""
        time = self.time
        if (
            isinstance(time, (bool, np.bool_))
            or not isinstance(time, (int, float, np.integer, np.floating))
            or not math.isfinite(time)
        ):
            raise InvalidParameter(f"Step.time must be a finite time [s], got {time!r}")
        object.__setattr__(self, "time", float(self.time))
        object.__setattr__(self, "value", _values(self.value, "Step", "value"))

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        value = np.asarray(self.value)
        return value if t >= self.time else np.zeros_like(value)

    def for_joints(self, nv: int) -> Step:
        """The same step with a value of shape (nv,)."""
        return Step(self.time, _for_joints(np.asarray(self.value), nv, "value"))


@dataclass(frozen=True, eq=False)
class PaperDisturbance(ArrayValue):
    """Our choice for the paper's §4.2 disturbance, per joint times ``scale``.

    Joint 1 gets 2 sin(πt) + 1 N m and every other joint sin(πt) N m. For an
    arm other than the paper's, the experiment scales joint i by
    M_ii(q0) / M_jj of the paper arm (:func:`paper_scale`), so that it feels
    the paper's acceleration-level disturbance.
    """

    def for_joints(self, nv: int, scale: npt.ArrayLike | None = None) -> Sinusoid:
        """The sinusoid on an nv-joint arm, joint i scaled by ``scale[i]``."""
        factor = np.ones(nv) if scale is None else np.asarray(scale, dtype=float)
        first = np.arange(nv) == 0
        return Sinusoid(
            np.where(first, 2.0, 1.0) * factor,
            np.full(nv, 0.5),
            np.where(first, 1.0, 0.0) * factor,
            np.zeros(nv),
        )


@dataclass(frozen=True, eq=False)
class Sum(ArrayValue):
    """The sum of several disturbances."""

    parts: tuple[Sinusoid | Step | PaperDisturbance, ...]

    def __post_init__(self):
        """Validate: at least one part, each a disturbance."""
        parts = self.parts
        if not isinstance(parts, (tuple, list)) or not parts:
            raise InvalidParameter(
                "a disturbance sum needs a sequence of at least one part, got "
                f"{parts!r}"
            )
        for part in parts:
            if not isinstance(part, (Sinusoid, Step, PaperDisturbance)):
                raise InvalidParameter(
                    "a disturbance sum's parts must be Sinusoid, Step or "
                    f"PaperDisturbance, got {part!r}"
                )
        object.__setattr__(self, "parts", tuple(parts))

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        total = self.parts[0](t)  # type: ignore[operator]
        for part in self.parts[1:]:
            total = total + part(t)  # type: ignore[operator]
        return total


#: A disturbance as a value: what a scenario holds.
DisturbanceValue = Sinusoid | Step | PaperDisturbance | Sum
#: The old name of :data:`DisturbanceValue` (for one release; "spec" names
#: the sweep's plan).
DisturbanceSpec = DisturbanceValue


def resolve_disturbance(
    spec: DisturbanceValue | None, nv: int, paper_scale: npt.ArrayLike | None = None
) -> Disturbance | None:
    """The callable d(t) of a disturbance value on an nv-joint arm.

    Raises:
        InvalidParameter: a part with neither 1 nor nv values.
    """
    if spec is None:
        return None
    if isinstance(spec, PaperDisturbance):
        return spec.for_joints(nv, paper_scale)
    if isinstance(spec, Sum):
        parts = [resolve_disturbance(p, nv, paper_scale) for p in spec.parts]
        return Sum(tuple(parts))  # type: ignore[arg-type]
    return spec.for_joints(nv)


def paper_scale(model_diagonal: np.ndarray, paper_diagonal: np.ndarray) -> np.ndarray:
    """Per-joint scale M_ii / M_jj(paper) (j = 1 for i = 1, else j = 2).

    Args:
        model_diagonal: diag M(q0) of the arm, shape (nv,).
        paper_diagonal: diag M(q0) of the paper arm, shape (2,).
    """
    nv = len(model_diagonal)
    return model_diagonal / np.where(
        np.arange(nv) == 0, paper_diagonal[0], paper_diagonal[1]
    )
