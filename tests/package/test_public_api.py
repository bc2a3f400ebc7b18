import subprocess
import sys

import toolkit
from toolkit.cli.parsing import apply_overrides
from toolkit.study.scenario import paper_scenario

PUBLIC_API = [
    "FTSMC",
    "NTSMC",
    "PPSMC",
    "SMC",
    "Acceleration",
    "BatchRun",
    "BoundViolation",
    "Circle",
    "ComputedTorque",
    "ComputedTorqueGains",
    "Conditions",
    "ControlOutput",
    "Controller",
    "DimensionMismatch",
    "Experiment",
    "FTSMCGains",
    "FrameNotFound",
    "InitialConditionError",
    "InvalidGains",
    "InvalidParameter",
    "JointTrajectory",
    "LoopConditions",
    "MeasurementNoise",
    "NTSMCGains",
    "OnlineCircleIK",
    "PPSMCGains",
    "PinocchioModel",
    "PinocchioPlant",
    "Plant",
    "RobotModel",
    "RobotSource",
    "RobustPPSMC",
    "RobustPPSMCGains",
    "Run",
    "RunInputs",
    "SMCGains",
    "Scenario",
    "SimulationDiverged",
    "SimulationResult",
    "Timing",
    "ToolkitError",
    "TrackingMetrics",
    "URDFLoadError",
    "UnreachableTarget",
    "desired_trajectory",
    "entry_from_logs",
    "initial_state",
    "load_robot",
    "make_controller",
    "paper_scenario",
    "prepare",
    "resolve_robot",
    "robot_scenario",
    "run",
    "run_from_logs",
    "simulate",
    "simulate_batch",
    "solve_position_ik",
    "track_circle",
    "tracking_metrics",
]


def isort_key(name):
    """isort/ruff order of __all__: CONSTANTS, then Classes, then functions."""
    return (0 if name.isupper() else 1 if name[0].isupper() else 2, name)


class TestPublicAPI:
    def test_star_import(self):
        """Every name in __all__ exists, and __all__ is sorted (isort style)."""
        namespace = {}
        exec("from toolkit import *", namespace)
        assert set(toolkit.__all__) <= set(namespace)
        assert toolkit.__all__ == sorted(toolkit.__all__, key=isort_key)

    def test_all_is_the_documented_api(self):
        """The top level exports exactly the documented names."""
        assert toolkit.__all__ == PUBLIC_API

    def test_core_imports_without_meshcat(self):
        """The numerical core never imports meshcat or matplotlib."""
        code = (
            "import sys, toolkit, toolkit.study.scenario, toolkit.study.report, "
            "toolkit.study.robustness, toolkit.cli.parsing; "
            "print(any(m.split('.')[0] in ('meshcat', 'matplotlib') "
            "for m in sys.modules))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        assert out.stdout.strip() == "False"

    def test_import_toolkit_pulls_no_heavy_optional_module(self):
        """``import toolkit`` stays cheap: the interpolators, the optimiser, the
        plotting, the sweep and MuJoCo are imported where they are used."""
        heavy = (
            "scipy.interpolate",
            "scipy.optimize",
            "scipy.special",
            "matplotlib",
            "dask",
            "distributed",
            "mujoco",
            "meshcat",
        )
        code = (
            "import sys, toolkit; "
            f"print(sorted(m for m in {heavy!r} if m in sys.modules))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        assert out.stdout.strip() == "[]"


class TestOverrides:
    def test_center_on_reported_axes(self):
        """circle.center=X,Y for the planar arm means world (X, 0, Y)."""
        scenario = apply_overrides(paper_scenario(), ["circle.center=0.25,0.35"])
        assert scenario.path.center.tolist() == [0.25, 0.0, 0.35]

    def test_later_assignment_wins(self):
        """Assignments apply in order."""
        scenario = apply_overrides(
            paper_scenario(), ["circle.radius=0.05", "circle.radius=0.07"]
        )
        assert scenario.path.radius == 0.07

    def test_gains_override_leaves_input_untouched(self):
        """Overrides return a new scenario; the given one keeps its gains."""
        paper = paper_scenario()
        changed = apply_overrides(paper, ["ppsmc.psi0=0.4"])
        assert changed.gains_for("ppsmc").psi0.tolist() == [0.4]
        assert paper.gains_for("ppsmc").psi0.tolist() == [0.3]
