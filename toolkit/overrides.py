"""``--set GROUP.FIELD=VALUE`` overrides of gains and scenario parameters.

Groups are frozen dataclasses (gains, the circle, the scenario); an override
builds a new instance with :func:`dataclasses.replace`, so the group's own
validation runs on the new value.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

import numpy as np

from .exceptions import InvalidParameter
from .scenario import CONDITION_FIELDS

#: Scenario fields that ``--set scenario.FIELD`` may change.
SCENARIO_FIELDS = (
    "q0",
    "v0",
    "duration",
    "dt",
    "substeps",
    "posture",
    "start_offset",
    *CONDITION_FIELDS,
)


def valid_keys(groups: Mapping[str, object]) -> list[str]:
    """Every ``group.field`` key accepted by :func:`apply_overrides`."""
    keys = []
    for group, value in groups.items():
        names = [f.name for f in dataclasses.fields(value)]
        if group == "scenario":
            names = [n for n in names if n in SCENARIO_FIELDS]
        keys += [f"{group}.{name}" for name in names]
        if group == "circle":
            keys.append("circle.normal")
    return keys


def _parse(text: str, current, key: str):
    """Parse text as the type of the field's current value."""
    try:
        if isinstance(current, bool):
            raise ValueError
        if isinstance(current, str):
            return text
        if isinstance(current, int):
            return int(text)
        if isinstance(current, float):
            return float(text)
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        kind = (
            "an integer"
            if isinstance(current, int)
            else "a number"
            if isinstance(current, float)
            else "numbers separated by commas"
        )
        raise InvalidParameter(f"--set {key}={text}: expected {kind}") from None


def apply_overrides(
    groups: Mapping[str, object], assignments: Iterable[str]
) -> dict[str, object]:
    """Return a copy of ``groups`` with each ``KEY=VALUE`` applied in order.

    A circle center may be given on the reported axes of the scenario (two
    values for the planar arm: the paper's X, Y) or in world coordinates.

    Raises:
        InvalidParameter: for a malformed assignment, an unknown key, a value
            that does not parse, or one its group rejects.
    """
    groups = dict(groups)
    keys = valid_keys(groups)
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        if not sep or not text.strip():
            raise InvalidParameter(f"--set expects KEY=VALUE, got '{assignment}'")
        if key not in keys:
            raise InvalidParameter(
                f"unknown --set key '{key}'; valid keys: {', '.join(keys)}"
            )
        group, name = key.split(".", 1)
        if key == "circle.normal":
            value = _parse(text.strip(), (), key)
            try:
                groups["circle"] = groups["circle"].with_normal(value)
            except InvalidParameter as err:
                raise InvalidParameter(f"--set {key}={text}: {err}") from None
            continue
        current = getattr(groups[group], name)
        value = _parse(text.strip(), current, key)
        if key == "circle.center" and "scenario" in groups:
            axes = groups["scenario"].axes
            if len(value) == len(axes) != 3:
                value = tuple(np.array(list(axes.values())).T @ np.array(value))
        try:
            groups[group] = dataclasses.replace(groups[group], **{name: value})
        except InvalidParameter as err:
            raise InvalidParameter(f"--set {key}={text}: {err}") from None
    return groups
