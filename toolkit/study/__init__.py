"""Experiments on top of the closed loop: scenarios, metrics, reports."""

from .experiment import (
    PLANTS,
    Experiment,
    Run,
    desired_trajectory,
    initial_state,
    make_controller,
    make_plant,
    prepare,
    run,
)
from .logs import entry_from_logs, run_from_logs
from .metrics import TrackingMetrics, evaluate, tracking_metrics
from .scenario import Scenario, Start, paper_scenario, robot_scenario

__all__ = [
    "PLANTS",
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
    "make_plant",
    "paper_scenario",
    "prepare",
    "robot_scenario",
    "run",
    "run_from_logs",
    "tracking_metrics",
]
