"""The constants docs/paths.md states, computed from the code (not measured).

Run: python docs/checks/paths.py

Prints, one per line: the parameter defaults of each built-in path (read
from the dataclasses), the minimum-jerk blend's peak rate and acceleration
(sampled), and the placement cap (a figure eight asked far too large for
the UR5, over its distance from the base).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from toolkit.robot.presets import PRESETS
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.task import Circle, Lemniscate, Line, Waypoints, place_lemniscate
from toolkit.task.paths.placement import path_plane


def defaults(kind) -> str:
    """``name=value`` of each field with a default."""
    shown = []
    for f in dataclasses.fields(kind):
        if f.default is not dataclasses.MISSING:
            shown.append(f"{f.name}={f.default}")
    return " ".join(shown)


def main() -> None:
    """Print the constants."""
    for kind in (Circle, Lemniscate, Line, Waypoints):
        print(f"{kind.__name__} defaults: {defaults(kind)}")
    line = Line()
    print(f"Line start={line.start.tolist()} goal={line.goal.tolist()}")
    print(f"Circle center={Circle().center.tolist()}")
    print(f"Lemniscate center={Lemniscate().center.tolist()}")
    x = np.linspace(0.0, 1.0, 200001)
    rate = 30 * x**2 - 60 * x**3 + 30 * x**4  # sigma'(x)
    accel = 60 * x - 180 * x**2 + 120 * x**3  # sigma''(x)
    print(f"minimum jerk: peak rate {rate.max():.4f} at x = {x[rate.argmax()]:.3f}")
    print(f"minimum jerk: peak acceleration {np.abs(accel).max():.4f}")
    source = resolve_robot("ur5")
    model = load_robot(source)
    posture = np.asarray(PRESETS["ur5"].posture, dtype=float)
    _, _, _, distance = path_plane(model, source.frame, posture)
    eight = place_lemniscate(model, source.frame, posture, size=10.0)
    print(f"placement cap: size / distance from the base = {eight.size / distance:.4f}")


if __name__ == "__main__":
    main()
