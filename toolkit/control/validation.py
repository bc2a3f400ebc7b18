"""The checks at a controller's boundary: its gains, its clock and its inputs.

:class:`~toolkit.control.Controller` calls these where a caller's values come
in: the gains it is built with (:func:`check_gains`), the start of its clock
(:func:`start_time`) and the arguments of the checked ``compute``
(:func:`checked_inputs`). A loop that has checked its states already calls
the unchecked ``compute_unchecked`` and pays for none of them. Each error
names the argument, the rule and the value received.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..exceptions import DimensionMismatch, InvalidGains, InvalidParameter
from ..robot.model import RobotModel
from .gains import Gains

#: The names of ``compute``'s arrays, in order.
INPUT_NAMES = ("q", "v", "q_d", "v_d", "a_d")


def check_gains(law: str, gains_type: type[Gains], gains: Sequence[Gains]) -> None:
    """Refuse gains of another type than the law's, or a batch that disagrees.

    Args:
        law: The controller class's name, for the message.
        gains_type: The gains class the law takes.
        gains: One gains per run (one for a serial controller).

    Raises:
        InvalidGains: gains of the wrong type.
        InvalidParameter: runs of a batch whose gains differ in a field that
            cannot vary per joint (exponents, switching law).
    """
    for g in gains:
        if not isinstance(g, gains_type):
            raise InvalidGains(
                f"{law} takes {gains_type.__name__}, got {type(g).__name__}"
            )
    first = gains[0]
    for g in gains[1:]:
        name = first.first_shared_difference(g)
        if name is not None:
            raise InvalidParameter(
                f"the runs of a batch must share {type(first).__name__}.{name}: "
                f"{getattr(first, name)!r} vs {getattr(g, name)!r}"
            )


def start_time(t0: Any) -> float:
    """``t0`` [s] as a finite float, for ``Controller.start``.

    Raises:
        InvalidParameter: not a number, or not finite.
    """
    try:
        t0 = float(t0)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"start time must be a number of seconds, got {t0!r}"
        ) from None
    if not math.isfinite(t0):
        raise InvalidParameter(
            f"start time must be finite, got {t0}", fix=("t0", "0.0")
        )
    return t0


def before_start(t: Any, t0: float) -> InvalidParameter:
    """The error of a time t [s] before the law's start t0 (or not a time)."""
    if isinstance(t, (int, float, np.floating, np.integer)) and math.isfinite(t):
        return InvalidParameter(
            f"t = {t:g} s is before the controller's start t0 = {t0:g} s "
            "(times are the loop's; start(t0) sets the law's origin)",
            fix=("t0", f"{t:g}"),
        )
    return InvalidParameter(
        f"t must be a finite time in seconds, got {t!r}", fix=("t", "0.0")
    )


def checked_inputs(
    t: Any,
    t0: float,
    arrays: tuple[Any, ...],
    shapes: tuple[tuple[int, ...], ...],
    model: RobotModel,
) -> tuple[np.ndarray, ...]:
    """``compute``'s (q, v, q_d, v_d, a_d) as arrays, checked.

    The contract (:mod:`toolkit.control.controller`): every array has its
    shape, t, ``q`` and ``v`` are finite and t >= t0; lists are converted.

    Args:
        t: The loop's time [s].
        t0: The law's start [s].
        arrays: (q, v, q_d, v_d, a_d) as given.
        shapes: The shapes they must have.
        model: The controller's model (its nv, for the message).

    Raises:
        DimensionMismatch: an argument of the wrong shape.
        InvalidParameter: a non-finite t, q or v, a time before t0, or an
            argument that is not numbers.
    """
    try:
        given = tuple(x.shape for x in arrays)
    except AttributeError:  # lists (or junk): convert, naming the bad one
        arrays = tuple(as_array(name, x) for name, x in zip(INPUT_NAMES, arrays))
        given = tuple(x.shape for x in arrays)
    if given != shapes:
        for name, shape, need in zip(INPUT_NAMES, given, shapes):
            if shape != need:
                raise DimensionMismatch(
                    f"{name} has shape {shape}; this {model.nv}-joint model "
                    f"needs {need}",
                    fix=(name, f"an array of shape {need}"),
                )
    q, v = arrays[0], arrays[1]
    try:
        finite = math.isfinite(q.dot(q) + v.dot(v))
    except (TypeError, ValueError):  # not numbers
        arrays = tuple(as_array(name, x) for name, x in zip(INPUT_NAMES, arrays))
        q, v = arrays[0], arrays[1]
        finite = math.isfinite(q.dot(q) + v.dot(v))
    if not finite:  # NaN, inf, or |q| beyond 1e154 (then it is fine)
        for name, x in zip(INPUT_NAMES[:2], arrays[:2]):
            if not np.isfinite(x).all():
                raise InvalidParameter(
                    f"{name} is not finite: {np.asarray(x).tolist()}",
                    fix=(name, "a finite measurement"),
                )
    try:
        on_time = t >= t0 and math.isfinite(t)
    except (TypeError, ValueError):  # not a number, or an array of times
        on_time = False
    if not on_time:
        raise before_start(t, t0)
    return arrays


def as_array(name: str, x: Any) -> np.ndarray:
    """``x`` as a float array, or the error naming argument ``name``."""
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{name} must be an array of numbers, got {x!r:.60}",
            fix=(name, "a numpy array of floats"),
        ) from None
