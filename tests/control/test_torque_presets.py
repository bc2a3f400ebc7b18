"""The UR5 and Panda presets keep a default run within the URDF effort limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from toolkit.control.presets import gain_presets
from toolkit.study import make_controller, prepare, robot_scenario, run
from toolkit.task import Timing

ARMS = ["ur5", "panda"]


def peaks_and_metrics(robot: str, name: str, duration: float | None = None):
    scenario = robot_scenario(robot)
    if duration is not None:
        scenario = dataclasses.replace(scenario, timing=Timing(duration=duration))
    experiment = prepare(scenario)
    done = run(experiment, make_controller(experiment, name))
    assert done.metrics is not None, f"{name} on {robot} diverged"
    peaks = np.abs(done.result.tau).max(axis=0)
    axes = list(scenario.axes)
    ee_rmse = float(np.sqrt(sum(done.metrics.rmse[a] ** 2 for a in axes)))
    return peaks, experiment.model.effort_limits, done.metrics, ee_rmse


@pytest.mark.parametrize("robot", ARMS)
def test_ppsmc_preset_within_limits_at_the_start(robot):
    """PPSMC's peak is at the start: 1 s of the default circle stays within the
    URDF limits with the preset (Table 2 asks 370 and 316 N m there)."""
    assert "ppsmc" in gain_presets(robot)
    peaks, limits, _, _ = peaks_and_metrics(robot, "ppsmc", duration=1.0)
    assert np.all(peaks <= limits), (peaks, limits)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ARMS)
@pytest.mark.parametrize("name", ["smc", "ftsmc", "ppsmc"])
def test_default_run_within_limits_and_converges(robot, name):
    """10 s default runs: peak |tau| per joint within the URDF effort limits, no
    divergence, settled (1 mm) within 0.5 s, EE RMSE (the transient from the
    5 cm start) under 7 mm; PPSMC's preset 4.38 mm (UR5) and 4.69 mm (Panda)."""
    peaks, limits, metrics, ee_rmse = peaks_and_metrics(robot, name)
    assert np.all(peaks <= limits), (peaks, limits)
    assert metrics.settling_time_s is not None and metrics.settling_time_s < 0.5
    assert metrics.bound_violations == 0
    assert ee_rmse < 7e-3
    if name == "ppsmc":
        expected = {"ur5": 4.377e-3, "panda": 4.694e-3}[robot]
        assert ee_rmse == pytest.approx(expected, abs=5e-6)
