"""Effect of the velocity estimate on tracking: exact v, Levant, filtered FD.

Run: python benchmarks/velocity_estimators.py [--robots planar_2dof panda]
     [--ctrl ppsmc] [--noise 0 1e-4] [--duration 10]

The own loop of docs/own_loop.md against MuJoCo (``InProcessArm``, not paced:
simulated time), with q measured with Gaussian noise of the given standard
deviation [rad] and v either the plant's (exact) or estimated from the noisy
q by ``VelocityFromPosition`` (Levant, the filtered difference, or the
plain difference a loop would write by hand); prints the Cartesian RMSE [m] and the
chattering index [N m/s] (largest joint) of each run, or when and on which
joint the law's bound was left.
"""

from __future__ import annotations

import argparse

import numpy as np

from toolkit.exceptions import ToolkitError
from toolkit.mujoco import MuJoCoPlant
from toolkit.realtime import InProcessArm, VelocityFromPosition
from toolkit.sim.differentiators import FilteredDifference, LevantDifferentiator
from toolkit.study import (
    entry_from_logs,
    make_controller,
    paper_scenario,
    prepare,
    robot_scenario,
)


class NoisyArm(InProcessArm):
    """The in-process arm with Gaussian noise on the q it reports."""

    def __init__(self, plant, q0, v0, dt, noise, seed=0):
        """Noise of standard deviation ``noise`` [rad]."""
        super().__init__(plant, q0, v0, dt)
        self.noise, self.rng = noise, np.random.default_rng(seed)

    def read(self):
        """(t, q + noise, v)."""
        t, q, v = super().read()
        return t, q + self.noise * self.rng.standard_normal(q.shape), v


def run(experiment, controller, arm, steps):
    """The own loop for ``steps`` periods; the metrics entry and the error."""
    reference = experiment.reference
    log: dict[str, list] = {"t": [], "q": [], "v": [], "tau": []}
    divergence = None
    for _ in range(steps):
        t, q, v = arm.read()
        try:
            out = controller.compute(t, q, v, *reference.at(t))
        except ToolkitError as err:
            divergence = err
            break
        for name, value in zip(log, (t, q, v, out.tau)):
            log[name].append(value)
        arm.write(out.tau)
    arrays = {name: np.array(values) for name, values in log.items()}
    entry = entry_from_logs(
        experiment.model,
        reference,
        **arrays,
        axes=experiment.scenario.axes,
        divergence=divergence,
    )
    return entry, divergence


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["planar_2dof", "panda"])
    parser.add_argument("--ctrl", default="ppsmc")
    parser.add_argument("--noise", nargs="+", type=float, default=[0.0, 1e-4])
    parser.add_argument("--duration", type=float, default=10.0, help="[s]")
    parser.add_argument("--lipschitz", type=float, default=2000.0, help="L [rad/s^3]")
    parser.add_argument("--cutoff", type=float, default=50.0, help="f_c [Hz]")
    parser.add_argument("--order", type=int, default=2, help="Levant order, 1 or 2")
    args = parser.parse_args()
    print(
        f"{'arm':<12}{'noise':>8}  {'velocity':<10}{'RMSE max [m]':>14}{'chatter':>10}"
    )
    chatters: dict[tuple[str, float], dict[str, float]] = {}
    for robot in args.robots:
        scenario = paper_scenario() if robot == "planar_2dof" else robot_scenario(robot)
        experiment = prepare(scenario)
        dt = scenario.timing.dt
        steps = round(args.duration / dt)
        for noise in args.noise:
            estimators = {
                "exact": None,
                "levant": LevantDifferentiator(dt, args.lipschitz, order=args.order),
                "fd": FilteredDifference(dt, args.cutoff),
                "difference": FilteredDifference(dt, 1e9),  # α = 1: (q_k - q_k-1)/dt
            }
            for name, estimator in estimators.items():
                plant = MuJoCoPlant(experiment.model)
                arm = NoisyArm(plant, experiment.q0, experiment.v0, dt, noise)
                loop_arm = (
                    arm if estimator is None else VelocityFromPosition(arm, estimator)
                )
                controller = make_controller(experiment, args.ctrl)
                entry, error = run(experiment, controller, loop_arm, steps)
                if entry["diverged"]:
                    joint = getattr(error, "joint", None)
                    where = "" if joint is None else f" (q{joint + 1})"
                    result = f"  bound left at {entry['diverged_at_s']:.3f} s{where}"
                else:
                    cartesian = [
                        v for k, v in entry["rmse"].items() if not k.startswith("q")
                    ]
                    chatter = max(entry["chattering_index"].values())
                    chatters.setdefault((robot, noise), {})[name] = chatter
                    result = f"{max(cartesian):14.3e}{chatter:10.1f}"
                print(f"{robot:<12}{noise:8.0e}  {name:<10}{result}")
    for (robot, noise), chatter in chatters.items():
        if "difference" in chatter:
            ratios = ", ".join(
                f"{name} {chatter['difference'] / chatter[name]:.2f}x"
                for name in ("levant", "fd")
                if name in chatter
            )
            print(f"{robot} noise {noise:.0e}: plain difference / {ratios}")


if __name__ == "__main__":
    main()
