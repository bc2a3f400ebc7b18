"""Command-line text to typed values: ``--set`` keys, disturbances, number lists.

Strings are parsed here, at the boundary, and nowhere else: what leaves this
module is a typed, validated value (gains, a :class:`~toolkit.study.Scenario`),
and every failure is an :class:`~toolkit.exceptions.InvalidParameter` whose
one-line message names the option, the text and the expected form.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..control.gains import Gains
from ..control.registry import ALIASES, CONTROLLERS
from ..exceptions import InvalidParameter, ToolkitError
from ..sim.conditions import Conditions
from ..sim.disturbances import DisturbanceSpec, PaperDisturbance, Sinusoid, Step, Sum
from ..study.scenario import Scenario

#: ``scenario.KEY`` -> (part of the scenario, kind of value).
SCENARIO_KEYS: Mapping[str, tuple[str, str]] = {
    "q0": ("start", "vector"),
    "v0": ("start", "vector"),
    "posture": ("start", "vector"),
    "start_offset": ("start", "vector"),
    "duration": ("timing", "number"),
    "dt": ("timing", "number"),
    "substeps": ("timing", "integer"),
    "disturbance": ("conditions", "disturbance"),
    "mass_scale": ("conditions", "number"),
    "payload": ("conditions", "number"),
    "noise_q": ("conditions", "number"),
    "noise_v": ("conditions", "number"),
    "seed": ("conditions", "integer"),
    "torque_limit": ("conditions", "vector"),
    "saturate": ("conditions", "boolean"),
    "friction_viscous": ("conditions", "number"),
    "friction_coulomb": ("conditions", "number"),
}

#: ``circle.KEY`` -> kind of value (``normal`` rotates the circle's plane).
CIRCLE_KEYS: Mapping[str, str] = {
    "center": "vector",
    "radius": "number",
    "frequency": "number",
    "axis_u": "vector",
    "axis_w": "vector",
    "phase": "number",
    "normal": "vector",
}

_GAIN_KINDS = {
    "positive": "vector",
    "fraction": "vector",
    "odd": "integer",
    "number": "number",
    "law": "string",
}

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
    """Parse ``text`` as a value of ``kind`` (see :data:`SCENARIO_KEYS`).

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
    keys = {}
    names = {**{n: n for n in CONTROLLERS}, **ALIASES}
    for name, target in names.items():
        for f in dataclasses.fields(CONTROLLERS[target].gains_type):
            keys[f"{name}.{f.name}"] = _GAIN_KINDS[f.metadata["kind"]]
    return keys


def valid_keys() -> list[str]:
    """Every key ``--set`` accepts."""
    return [
        *gain_keys(),
        *(f"circle.{k}" for k in CIRCLE_KEYS),
        *(f"scenario.{k}" for k in SCENARIO_KEYS),
    ]


def _replace(value: Any, key: str, text: str, **changes: Any) -> Any:
    try:
        return dataclasses.replace(value, **changes)
    except ToolkitError as err:
        raise InvalidParameter(f"--set {key}={text}: {err}") from None


def apply_overrides(scenario: Scenario, assignments: Iterable[str]) -> Scenario:
    """The scenario with each ``KEY=VALUE`` of ``--set`` applied in order.

    Gains keys (``ppsmc.psi0``) change the scenario's gains of that
    controller (starting from its per-robot or default gains). A circle center
    may be given on the reported axes (two values for the planar arm: the
    paper's X, Y) or in world coordinates.

    Raises:
        InvalidParameter: for a malformed assignment, an unknown key, a value
            that does not parse, or one its object rejects; one line that
            names the key and the value.
    """
    gains_kinds = gain_keys()
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        if not sep or not text.strip():
            raise InvalidParameter(
                f"--set expects KEY=VALUE, got '{_shown(assignment)}'"
            )
        text = text.strip()
        shown = _shown(text)
        group, _, name = key.partition(".")
        if key in gains_kinds:
            kind = gains_kinds[key]
        elif group == "circle" and name in CIRCLE_KEYS:
            kind = CIRCLE_KEYS[name]
        elif group == "scenario" and name in SCENARIO_KEYS:
            kind = SCENARIO_KEYS[name][1]
        else:
            raise InvalidParameter(
                f"unknown --set key '{_shown(key)}'; valid keys: "
                f"{', '.join(valid_keys())} (see --list-keys)"
            )
        try:
            value = parse_value(text, kind)
        except ValueError:
            raise InvalidParameter(
                f"--set {key}={shown}: expected {_EXPECTED[kind]} (finite)"
            ) from None
        except InvalidParameter as err:
            raise InvalidParameter(f"--set {key}={shown}: {err}") from None
        scenario = _assign(scenario, key, group, name, value, shown)
    return scenario


def _assign(
    scenario: Scenario, key: str, group: str, name: str, value: Any, text: str
) -> Scenario:
    if group == "circle":
        circle = scenario.circle
        if name == "normal":
            try:
                circle = circle.with_normal(value)
            except ToolkitError as err:
                raise InvalidParameter(f"--set {key}={text}: {err}") from None
        else:
            if name == "center" and len(value) == len(scenario.axes) != 3:
                value = tuple(scenario.projection.T @ np.array(value))
            circle = _replace(circle, key, text, **{name: value})
        return dataclasses.replace(scenario, circle=circle)
    if group == "scenario":
        part = SCENARIO_KEYS[name][0]
        changed = _replace(getattr(scenario, part), key, text, **{name: value})
        return dataclasses.replace(scenario, **{part: changed})
    target = ALIASES.get(group, group)
    gains: Gains = scenario.gains_for(target)
    gains = _replace(gains, key, text, **{name: value})
    return dataclasses.replace(scenario, gains={**scenario.gains, target: gains})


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


def parse_disturbance(spec: str) -> DisturbanceSpec | None:
    """Disturbance from a command-line spec.

    ``none``; ``paper``; ``sin:A/F[/OFFSET[/PHASE]]`` (amplitudes [N m],
    frequencies [Hz], offsets [N m], phases [rad]); ``step:TIME/VALUE``
    (time [s], values [N m]); several joined by ``+``. A field of one value
    applies to every joint.

    Raises:
        InvalidParameter: naming the term and the expected form.
    """
    spec = spec.strip()
    if spec in ("", "none"):
        return None
    parts: list[Sinusoid | Step | PaperDisturbance] = []
    for term in spec.split("+"):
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
        disturbance: A spec (see :func:`parse_disturbance`).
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
