import subprocess
import sys

import toolkit
from toolkit.overrides import apply_overrides
from toolkit.scenario import paper_scenario
from toolkit.trajectory import Circle


class TestPublicAPI:
    def test_star_import(self):
        """Every name in __all__ exists, and __all__ is sorted."""
        namespace = {}
        exec("from toolkit import *", namespace)
        assert set(toolkit.__all__) <= set(namespace)
        assert toolkit.__all__ == sorted(toolkit.__all__)

    def test_core_imports_without_meshcat(self):
        """The numerical core never imports meshcat or matplotlib."""
        code = (
            "import sys, toolkit, toolkit.scenario, toolkit.report; "
            "print(any(m.split('.')[0] in ('meshcat', 'matplotlib') "
            "for m in sys.modules))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        assert out.stdout.strip() == "False"


class TestOverrides:
    def test_center_on_reported_axes(self):
        """circle.center=X,Y for the planar arm means world (X, 0, Y)."""
        scenario = paper_scenario()
        groups = apply_overrides(
            {"circle": Circle(), "scenario": scenario}, ["circle.center=0.25,0.35"]
        )
        assert groups["circle"].center.tolist() == [0.25, 0.0, 0.35]

    def test_later_assignment_wins(self):
        """Assignments apply in order."""
        groups = apply_overrides(
            {"circle": Circle()}, ["circle.radius=0.05", "circle.radius=0.07"]
        )
        assert groups["circle"].radius == 0.07
