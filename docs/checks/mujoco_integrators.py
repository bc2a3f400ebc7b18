"""docs/own_loop.md's integrator table: the paper's circle on each MuJoCo integrator.

Run: python docs/checks/mujoco_integrators.py   (needs the mujoco extra)

What ``examples/mujoco_plant.py --ctrl C --integrator I`` runs, for every
controller of the table and every integrator, printing the X RMSE [m], the
settling time [s] and the chattering index of q1 [N m/s] of each run.
"""

from __future__ import annotations

import toolkit
from toolkit.mujoco import INTEGRATORS, MuJoCoPlant
from toolkit.study import evaluate


def main() -> None:
    """Print one row per integrator, the three controllers side by side."""
    experiment = toolkit.prepare(toolkit.paper_scenario(), plant="mujoco")
    ex = experiment
    for integrator in INTEGRATORS:
        cells = []
        for name in ("smc", "ftsmc", "ppsmc"):
            controller = toolkit.make_controller(experiment, name)
            plant = MuJoCoPlant(ex.model, integrator=integrator)
            result = toolkit.simulate(
                plant, controller, ex.reference, ex.q0, ex.v0, ex.loop_conditions
            )
            m = evaluate(result, ex.model, ex.scenario.axes)
            cells.append(
                f"{name} X RMSE {m.rmse['x']:.2e} settling {m.settling_time_s:.3f}"
                f" chattering q1 {m.chattering_index['q1']:.1f}"
            )
        print(f"{integrator}: " + "; ".join(cells))


if __name__ == "__main__":
    main()
