"""Every law's gain defaults and the circle's, read from the code.

Run: python docs/checks/defaults.py

One ``law.field = value`` line per gain of each registered law (Table 2's
where the paper has one), then the paper circle's radius and frequency.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from toolkit.control import CONTROLLERS
from toolkit.task import Circle


def shown(value) -> str:
    """A default as text: one number for a uniform array."""
    if isinstance(value, np.ndarray):
        values = np.unique(value)
        return " ".join(f"{v:g}" for v in values)
    return str(value)


def main() -> None:
    """Print the defaults."""
    for name, law in sorted(CONTROLLERS.items()):
        gains = law.gains_type()
        for f in dataclasses.fields(gains):
            print(f"{name}.{f.name} = {shown(getattr(gains, f.name))}")
    circle = Circle()
    print(f"circle.radius = {circle.radius:g}, circle.frequency = {circle.frequency:g}")


if __name__ == "__main__":
    main()
