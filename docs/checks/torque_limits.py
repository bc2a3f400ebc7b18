"""docs/deploy.md's "Torque limits" table: PPSMC on an arm, preset and Table 2.

Run: python docs/checks/torque_limits.py ROBOT   (ur5 or panda)

The default 10 s circle of ``circle_tracking.py --robot ROBOT --ctrl
ppsmc`` with the preset gains, with Table 2's (``--set ppsmc.mu=10 --set
ppsmc.c=100 --set ppsmc.k5=10``) and with Table 2's and ``--saturate``:
peak |tau| per joint, the URDF limits, EE RMSE (the norm of the x, y, z
RMSEs), settling time, the chattering index of q1 and q2, and, saturated,
how many samples hold a joint at its limit and the time of the last. Then
the peak |tau| of SMC and FTSMC with their defaults, and where it is.
"""

from __future__ import annotations

import math
import sys

import numpy as np

import toolkit
from toolkit.cli.parsing import apply_overrides
from toolkit.control.presets import GAIN_PRESETS

TABLE_2 = ["ppsmc.mu=10", "ppsmc.c=100", "ppsmc.k5=10"]
GAINS = ("mu", "c", "k5")


def run(robot: str, name: str, overrides: list[str]):
    """The run and its experiment."""
    scenario = apply_overrides(toolkit.robot_scenario(robot), overrides)
    experiment = toolkit.prepare(scenario)
    controller = toolkit.make_controller(experiment, name)
    return toolkit.run(experiment, controller), experiment


def main() -> None:
    """Print one line per variant, then the SMC and FTSMC peaks."""
    robot = sys.argv[1]
    preset = GAIN_PRESETS[robot]["ppsmc"]
    shown = {
        k: " ".join(f"{v:g}" for v in getattr(preset, k)) for k in ("mu", "c", "k5")
    }
    print(f"{robot} preset: " + ", ".join(f"{k} {v}" for k, v in shown.items()))
    variants = {
        "preset": [],
        "Table 2": TABLE_2,
        "Table 2 --saturate": [*TABLE_2, "scenario.saturate=true"],
    }
    ees, spare = {}, {}
    for label, overrides in variants.items():
        done, experiment = run(robot, "ppsmc", overrides)
        m = done.metrics
        limits = np.asarray(experiment.model.effort_limits, dtype=float)
        tau = np.asarray(done.result.tau)
        peaks = np.max(np.abs(tau), axis=0)
        ee = ees[label] = math.hypot(*(m.rmse[a] for a in ("x", "y", "z")))
        spare[label] = 100 * (1 - peaks / limits)
        print(
            f"{robot} {label}: peak "
            + " / ".join(f"{p:.1f}" for p in peaks)
            + " limits "
            + " / ".join(f"{v:g}" for v in limits)
            + f" EE RMSE {ee:.2e} settling {m.settling_time_s:.3f} chattering"
            f" {m.chattering_index['q1']:.1f} / {m.chattering_index['q2']:.1f}"
        )
        at_limit = np.any(np.abs(tau) >= limits - 1e-9, axis=1)
        if "--saturate" in label:
            times = np.asarray(done.result.t)[at_limit]
            print(
                f"{robot} {label}: {int(at_limit.sum())} samples at a limit,"
                f" the last at {times.max() * 1e3:.0f} ms"
            )
    cost = (ees["preset"] - ees["Table 2"]) * 1e3
    joint = int(np.argmin(spare["preset"]))
    print(f"{robot}: the preset costs {cost:.1f} mm of EE RMSE over Table 2")
    least = spare["preset"][joint]
    print(f"{robot}: the preset's least spare {least:.1f} % (q{joint + 1})")
    for name in ("smc", "ftsmc"):
        done, _ = run(robot, name, [])
        peaks = np.max(np.abs(np.asarray(done.result.tau)), axis=0)
        joint = int(np.argmax(peaks))
        print(f"{robot} {name}: peak {peaks[joint]:.1f} N m on q{joint + 1}")


if __name__ == "__main__":
    main()
