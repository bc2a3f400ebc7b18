"""Experiments on top of the closed loop: scenarios, metrics, reports, figures."""

from .experiment import (
    Experiment,
    Run,
    desired_trajectory,
    initial_state,
    make_controller,
    prepare,
    run,
)
from .logs import entry_from_logs, run_from_logs
from .metrics import TrackingMetrics, evaluate, tracking_metrics
from .scenario import Scenario, Start, paper_scenario, robot_scenario

__all__ = [
    "Experiment",
    "Run",
    "Scenario",
    "Start",
    "TrackingMetrics",
    "desired_trajectory",
    "entry_from_logs",
    "evaluate",
    "initial_state",
    "make_controller",
    "paper_scenario",
    "prepare",
    "robot_scenario",
    "run",
    "run_from_logs",
    "tracking_metrics",
]
