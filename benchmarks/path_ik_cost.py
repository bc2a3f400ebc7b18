"""Cost of the path IK per sample: each built-in path, position only and held.

Run: python benchmarks/path_ik_cost.py [--duration 2] [--dt 0.001] [--repeats 3]

For each arm (at its preset posture) and each built-in path placed at the
tracked frame (circle, lemniscate, line, waypoints), the wall time per
sample of :func:`toolkit.task.track_path` (q_d, q̇_d, q̈_d) with the
orientation free (3-D IK) and held (6-D IK, arms with >= 6 joints). The
numbers sit next to ``benchmarks/reference_cost.py``'s circle.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np

from toolkit.robot.presets import PRESETS
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.task import Circle, Lemniscate, Line, Waypoints, track_path
from toolkit.task.paths.placement import horizontal_axes


def paths_at(model, frame, q0) -> dict:
    """The built-in paths, 5 cm in size, starting at the frame's position."""
    c = model.frame_position(q0, frame)
    sigma = np.linalg.svd(model.frame_jacobian(q0, frame), compute_uv=False)
    if np.sum(sigma > 1e-3) == 2:  # a planar arm: its x-z plane
        u, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    else:
        axes = horizontal_axes(c - model.base_position(q0))
        u, w = np.array(axes[0]), np.array(axes[1])
    corners = [c, c + 0.05 * u, c + 0.05 * u - 0.05 * w, c - 0.05 * w, c]
    return {
        "circle": Circle(c - 0.05 * u, 0.05, 0.5, u, w),
        "lemniscate": Lemniscate(c, u, w, 0.05, 2.0),
        "line": Line(c, c + 0.05 * u - 0.05 * w, 2.0),
        "waypoints": Waypoints(corners, speed=0.1, accel=0.5),
    }


def best_of(repeats: int, work) -> float:
    """Best wall time [s] of ``repeats`` calls of ``work()``."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="[s] of path")
    parser.add_argument("--dt", type=float, default=1e-3, help="[s] sample step")
    parser.add_argument("--repeats", type=int, default=3, help="timings, best kept")
    parser.add_argument(
        "--robots", nargs="+", default=["planar_2dof", "ur5", "panda"], help="arms"
    )
    args = parser.parse_args()
    times = np.arange(0.0, args.duration + args.dt / 2, args.dt)
    print(f"{'arm':<12}{'path':<12}{'free us/sample':>16}{'hold us/sample':>16}")
    for robot in args.robots:
        source = resolve_robot(robot)
        model = load_robot(source)
        preset = PRESETS.get(robot)
        q0 = np.array(preset.posture) if preset and preset.posture else None
        if q0 is None:
            q0 = (
                np.array([1.2292, -1.1714])
                if robot == "planar_2dof"
                else model.neutral()
            )
        for name, path in paths_at(model, source.frame, q0).items():
            cost = {}
            for orientation in ("free", "hold"):
                if orientation == "hold" and model.nv < 6:
                    cost[orientation] = "-"
                    continue
                work = partial(
                    track_path,
                    model,
                    source.frame,
                    path,
                    times,
                    q0,
                    orientation=orientation,
                )
                seconds = best_of(args.repeats, work)
                cost[orientation] = f"{seconds / len(times) * 1e6:.0f}"
            print(f"{robot:<12}{name:<12}{cost['free']:>16}{cost['hold']:>16}")


if __name__ == "__main__":
    main()
