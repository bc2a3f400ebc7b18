"""Command-line text to typed values: ``--set`` values, disturbances, number lists.

Strings are parsed here, at the boundary, and nowhere else: what leaves this
module is a typed, validated value (a key's value as the schema of
:mod:`toolkit.study.parameters` types it, a
:class:`~toolkit.study.Scenario`), and every failure is an
:class:`~toolkit.exceptions.InvalidParameter` whose one-line message names
the option, the text and the expected form.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..exceptions import InvalidParameter
from ..sim.conditions import Conditions
from ..sim.disturbances import DisturbanceValue, PaperDisturbance, Sinusoid, Step, Sum
from ..study.parameters import (
    ParameterError,
    parameters,
    valid_keys,
    with_parameters,
)
from ..study.parameters import shown as shown_value
from ..study.scenario import Scenario

__all__ = [
    "apply_overrides",
    "apply_values",
    "format_assignment",
    "format_value",
    "gain_keys",
    "parse_assignment",
    "parse_disturbance",
    "parse_numbers",
    "parse_text",
    "parse_value",
    "valid_keys",
    "with_condition_options",
]


_EXPECTED = {
    "vector": "numbers separated by commas",
    "number": "a number",
    "integer": "an integer",
    "boolean": "0, 1, true or false",
    "string": "a name",
    "disturbance": "a disturbance (none, paper, sin:..., step:...)",
}


def _shown(text: str) -> str:
    """User text as it may appear in a one-line message."""
    return text if text.isprintable() else repr(text)


def _float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def parse_value(text: str, kind: str) -> Any:
    """Parse ``text`` as a value of ``kind`` (a :data:`~.parameters.KINDS` name).

    Raises:
        ValueError: if it does not parse (NaN and inf never do).
        InvalidParameter: for a malformed disturbance.
    """
    text = text.strip()
    if kind == "vector":
        return tuple(_float(x) for x in text.split(","))
    if kind == "number":
        return _float(text)
    if kind == "integer":
        return int(text)
    if kind == "boolean":
        lowered = text.lower()
        if lowered not in ("0", "1", "true", "false"):
            raise ValueError(text)
        return lowered in ("1", "true")
    if kind == "disturbance":
        return parse_disturbance(text)
    if kind == "string":
        if not text:
            raise ValueError(text)
        return text
    raise AssertionError(f"unknown kind {kind!r}")  # a programming error


def gain_keys() -> dict[str, str]:
    """``controller.field`` -> kind, for every controller and alias."""
    return {k: p.kind for k, p in parameters().items() if p.part == "gains"}


def unknown_key(key: str, option: str = "--set") -> InvalidParameter:
    """The error of an unknown key, as the command line shows it."""
    if option != "--set":
        return InvalidParameter(
            f"{option} {_shown(key)}: unknown --set key '{_shown(key)}' "
            "(see --list-keys)"
        )
    return InvalidParameter(
        f"unknown --set key '{_shown(key)}'; valid keys: "
        f"{', '.join(valid_keys())} (see --list-keys)"
    )


def parse_text(key: str, text: str, option: str = "--set") -> Any:
    """The typed value of ``key`` that ``text`` spells (as ``--set`` takes it).

    Raises:
        InvalidParameter: an unknown key, or text that does not parse; one
            line naming the option, the key and the text.
    """
    found = parameters().get(key)
    if found is None:
        raise unknown_key(key, option)
    shown = _shown(text.strip())
    try:
        value = parse_value(text, found.kind)
    except InvalidParameter as err:  # a malformed disturbance says why
        raise InvalidParameter(f"{option} {key}={shown}: {err}") from None
    except ValueError:
        raise InvalidParameter(
            f"{option} {key}={shown}: expected {_EXPECTED[found.kind]} (finite)"
        ) from None
    try:
        return found.check(value)
    except ParameterError as err:
        raise InvalidParameter(f"{option} {key}={shown}: {err.reason}") from None


def parse_assignment(assignment: str, option: str = "--set") -> tuple[str, Any]:
    """``KEY=VALUE`` as ``(key, typed value)``.

    Raises:
        InvalidParameter: a malformed assignment, an unknown key, a value
            that does not parse.
    """
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not text.strip():
        raise InvalidParameter(
            f"{option} expects KEY=VALUE, got '{_shown(assignment)}'"
        )
    return key, parse_text(key, text, option)


def format_value(value: Any) -> str:
    """A typed value as ``--set`` text that parses back to it exactly."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple):
        return ",".join(format_value(v) for v in value)
    if value is None:
        return "none"
    if isinstance(value, (Sinusoid, Step, PaperDisturbance, Sum)):
        return format_disturbance(value, exact=True)
    return str(value)


def _numbers_text(array: Any) -> str:
    return ",".join(repr(float(x)) for x in np.asarray(array, dtype=float).reshape(-1))


def _short_text(array: Any) -> str:
    return ",".join(f"{x:g}" for x in np.asarray(array, dtype=float).reshape(-1))


def format_disturbance(value: DisturbanceValue, exact: bool = False) -> str:
    """A disturbance value as ``--disturbance`` text (:func:`parse_disturbance`'s).

    ``sin:A/F/OFFSET/PHASE`` for a :class:`~toolkit.sim.disturbances.Sinusoid`,
    ``step:TIME/VALUE`` for a :class:`~toolkit.sim.disturbances.Step`,
    ``paper`` and the parts of a sum joined by ``+``. Numbers are written
    short (``%g``: the ``--json`` document and ``results.csv`` show this), or
    with ``exact`` with every digit, so that the text gives back the same
    value (``--set`` and the tuner's check command).
    """
    numbers = _numbers_text if exact else _short_text
    if isinstance(value, Sum):
        return "+".join(format_disturbance(p, exact) for p in value.parts)
    if isinstance(value, Sinusoid):
        fields = (value.amplitude, value.frequency, value.offset, value.phase)
        return "sin:" + "/".join(numbers(f) for f in fields)
    if isinstance(value, Step):
        time = repr(value.time) if exact else f"{value.time:g}"
        return f"step:{time}/{numbers(value.value)}"
    return "paper"


def format_assignment(key: str, value: Any) -> str:
    """``KEY=VALUE`` text of a typed value (``--set`` parses it back)."""
    return f"{key}={format_value(value)}"


def apply_overrides(scenario: Scenario, assignments: Iterable[str]) -> Scenario:
    """The scenario with every ``KEY=VALUE`` of ``--set`` applied.

    Every text is parsed first; :func:`~toolkit.study.parameters.with_parameters`
    then applies the typed values together (see it for the keys and the
    order), so ``--set asmc.k_min=15 --set asmc.k_max=20`` is checked as a
    pair, not one key at a time.

    Raises:
        InvalidParameter: for a malformed assignment, an unknown key, a value
            that does not parse, or one its object rejects; one line that
            names the key and the value.
    """
    values, texts = [], {}
    for assignment in assignments:
        key, value = parse_assignment(assignment)
        values.append((key, value))
        texts[key] = assignment
    if not values:
        return scenario
    return apply_values(scenario, values, texts)


def apply_values(
    scenario: Scenario,
    values: Iterable[tuple[str, Any]],
    texts: Mapping[str, str] | None = None,
    option: str = "--set",
) -> Scenario:
    """:func:`~toolkit.study.parameters.with_parameters`, errors with the option.

    Args:
        scenario: The scenario to change.
        values: ``(key, typed value)`` pairs.
        texts: The assignment text of a key, shown in its error.
        option: The option the values came from.

    Raises:
        InvalidParameter: ``--set KEY=TEXT: reason``.
    """
    try:
        return with_parameters(scenario, values)
    except ParameterError as err:
        text = (texts or {}).get(err.key)
        if text is not None:
            shown = _shown(text.partition("=")[2].strip())
        else:
            shown = shown_value(err.value)
        raise InvalidParameter(f"{option} {err.key}={shown}: {err.reason}") from None


def parse_numbers(text: str, option: str, counts: Iterable[int]) -> list[float]:
    """Comma-separated finite numbers, as many as one of ``counts``.

    Raises:
        InvalidParameter: naming the option and the expected form.
    """
    counts = tuple(counts)
    try:
        values = [_float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in counts:
        many = (
            f"{counts[0]} to {counts[-1]}"
            if len(counts) > 2
            else " or ".join(map(str, counts))
        )
        raise InvalidParameter(
            f"{option} {_shown(text)}: expected {many} comma-separated finite numbers"
        )
    return values


_DISTURBANCE_FORM = (
    "use none, paper, sin:A/F[/OFFSET[/PHASE]] or step:TIME/VALUE (each field 1 "
    "or nv comma-separated finite numbers), joined by +"
)


def parse_disturbance(text: str) -> DisturbanceValue | None:
    """Disturbance from its command-line text.

    ``none``; ``paper``; ``sin:A/F[/OFFSET[/PHASE]]`` (amplitudes [N m],
    frequencies [Hz], offsets [N m], phases [rad]); ``step:TIME/VALUE``
    (time [s], values [N m]); several joined by ``+``. A field of one value
    applies to every joint.

    Raises:
        InvalidParameter: naming the term and the expected form.
    """
    text = text.strip()
    if text in ("", "none"):
        return None
    parts: list[Sinusoid | Step | PaperDisturbance] = []
    for term in text.split("+"):
        term = term.strip()
        if term == "paper":
            parts.append(PaperDisturbance())
            continue
        kind, _, body = term.partition(":")
        try:
            fields = [[_float(x) for x in f.split(",")] for f in body.split("/")]
            if kind == "sin" and 2 <= len(fields) <= 4:
                parts.append(Sinusoid(*fields))
            elif kind == "step" and len(fields) == 2 and len(fields[0]) == 1:
                parts.append(Step(fields[0][0], fields[1]))
            else:
                raise ValueError(term)
        except (ValueError, InvalidParameter):
            raise InvalidParameter(
                f"bad disturbance term '{_shown(term)}': {_DISTURBANCE_FORM}"
            ) from None
    return parts[0] if len(parts) == 1 else Sum(tuple(parts))


def with_condition_options(
    conditions: Conditions,
    disturbance: str | None = None,
    mismatch: str | None = None,
    noise: str | None = None,
    saturate: bool = False,
    torque_limit: str | None = None,
    seed: int | None = None,
) -> Conditions:
    """Conditions with ``--disturbance/--mismatch/--noise/...`` applied.

    Args:
        conditions: The conditions to change (left untouched).
        disturbance: Its text (see :func:`parse_disturbance`).
        mismatch: ``SCALE[,PAYLOAD]``: plant link masses times SCALE, plus a
            PAYLOAD [kg] at the tracked frame.
        noise: ``STD_Q[,STD_V]`` [rad, rad/s] of the measurement noise (one
            value: the same for both).
        saturate: Saturate at the URDF effort limits.
        torque_limit: ``LIMIT`` or one per joint [N m]; implies saturation.
        seed: Seed of the measurement noise.

    Raises:
        InvalidParameter: naming the option and the expected form.
    """
    changes: dict[str, Any] = {}
    if disturbance is not None:
        if not disturbance.strip():  # not "none" silently: say none
            form = _DISTURBANCE_FORM.replace("use ", "give ", 1)
            raise InvalidParameter(f"--disturbance is empty; {form}")
        try:
            changes["disturbance"] = parse_disturbance(disturbance)
        except InvalidParameter as err:
            raise InvalidParameter(
                f"--disturbance {_shown(disturbance)}: {err}"
            ) from None
    if mismatch is not None:
        values = parse_numbers(mismatch, "--mismatch", (1, 2))
        changes["mass_scale"] = values[0]
        changes["payload"] = values[1] if len(values) == 2 else 0.0
    if noise is not None:
        values = parse_numbers(noise, "--noise", (1, 2))
        changes["noise_q"], changes["noise_v"] = values[0], values[-1]
    if saturate:
        changes["saturate"] = True
    if torque_limit is not None:
        changes["torque_limit"] = tuple(
            parse_numbers(torque_limit, "--torque-limit", range(1, 65))
        )
    if seed is not None:
        changes["seed"] = seed
    option = {
        "mass_scale": "--mismatch",
        "payload": "--mismatch",
        "noise_q": "--noise",
        "noise_v": "--noise",
        "torque_limit": "--torque-limit",
        "seed": "--seed",
    }
    try:
        return dataclasses.replace(conditions, **changes)
    except InvalidParameter as err:
        flags = sorted({option[k] for k in changes if k in option})
        raise InvalidParameter(f"{' / '.join(flags) or 'conditions'}: {err}") from None
