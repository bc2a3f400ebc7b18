"""Command-line shorthands for the robustness conditions of a scenario.

Each maps onto :class:`~toolkit.scenario.Scenario` fields that ``--set
scenario.FIELD=...`` reaches too; all are off by default.
"""

from __future__ import annotations

import dataclasses

from .exceptions import InvalidParameter
from .scenario import Scenario


def _numbers(text: str, option: str, count: tuple[int, ...]) -> list[float]:
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in count:
        raise InvalidParameter(
            f"{option} {text}: expected {' or '.join(map(str, count))} "
            "comma-separated numbers"
        )
    return values


def with_conditions(
    scenario: Scenario,
    disturbance: str | None = None,
    mismatch: str | None = None,
    noise: str | None = None,
    saturate: bool = False,
    torque_limit: str | None = None,
    seed: int | None = None,
) -> Scenario:
    """Scenario with the ``--disturbance/--mismatch/--noise/...`` options applied.

    Args:
        scenario: The scenario to change (left untouched).
        disturbance: ``none``, ``paper`` or a spec (see
            :func:`toolkit.disturbances.parse_disturbance`).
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
    changes: dict = {}
    if disturbance is not None:
        changes["disturbance"] = disturbance
    if mismatch is not None:
        values = _numbers(mismatch, "--mismatch", (1, 2))
        changes["mass_scale"] = values[0]
        changes["payload"] = values[1] if len(values) == 2 else 0.0
    if noise is not None:
        values = _numbers(noise, "--noise", (1, 2))
        changes["noise_q"], changes["noise_v"] = values[0], values[-1]
    if saturate:
        changes["saturate"] = 1
    if torque_limit is not None:
        changes["torque_limit"] = tuple(
            _numbers(torque_limit, "--torque-limit", tuple(range(1, 65)))
        )
    if seed is not None:
        changes["seed"] = seed
    return dataclasses.replace(scenario, **changes)
