"""One typed parameter schema; the library applies typed values and parses no text."""

import ast
import math
import subprocess
import sys
from pathlib import Path

import grimp
import numpy as np
import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.sim.disturbances import PaperDisturbance, Sinusoid, Step, Sum
from toolkit.study.parameters import (
    ParameterError,
    UnknownParameter,
    canonical,
    from_canonical,
    parameter,
    parameters,
    valid_keys,
    with_parameters,
)
from toolkit.study.scenario import paper_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = paper_scenario()

#: Every key --set took before the schema was derived (none may be lost).
SCENARIO_KEYS = (
    "q0 v0 posture start_offset duration dt substeps disturbance mass_scale payload "
    "noise_q noise_v seed torque_limit saturate friction_viscous friction_coulomb"
).split()
CIRCLE_KEYS = "center radius frequency axis_u axis_w phase normal".split()
#: The path keys (issue 20), between the circle's and the scenario's.
PATH_KEYS = (
    "kind orientation rpy center axis_u axis_w size period curve start goal "
    "duration speed accel radius frequency phase"
).split()


class TestSchema:
    def test_keys_are_todays(self):
        """Gains of every controller and alias, then circle, path, scenario keys."""
        keys = valid_keys()
        assert keys[-len(SCENARIO_KEYS) :] == [f"scenario.{k}" for k in SCENARIO_KEYS]
        end = len(keys) - len(SCENARIO_KEYS)
        assert keys[end - len(PATH_KEYS) : end] == [f"path.{k}" for k in PATH_KEYS]
        end -= len(PATH_KEYS)
        circle = keys[end - len(CIRCLE_KEYS) : end]
        assert circle == [f"circle.{k}" for k in CIRCLE_KEYS]
        for key in ("smc.k2", "ftsmc.a", "ppsmc.psi0", "ppsmc.c", "smc.switching"):
            assert key in keys
        assert len(keys) == len(set(keys))

    def test_list_keys_prints_the_schema(self):
        """--list-keys of circle_tracking and sweep print every key, one a line."""
        for script in ("circle_tracking.py", "sweep.py"):
            proc = subprocess.run(
                [sys.executable, str(ROOT / "examples" / script), "--list-keys"],
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert proc.returncode == 0, proc.stderr
            assert proc.stdout.splitlines() == valid_keys()

    def test_kinds_and_units(self):
        """Kinds come from the fields' types, units from metadata or the table."""
        expected = {
            "smc.k2": ("vector", "gains"),
            "ftsmc.a": ("integer", "gains"),
            "smc.switching": ("string", "gains"),
            "circle.radius": ("number", "circle"),
            "circle.center": ("vector", "circle"),
            "scenario.substeps": ("integer", "timing"),
            "scenario.disturbance": ("disturbance", "conditions"),
            "scenario.saturate": ("boolean", "conditions"),
            "scenario.q0": ("vector", "start"),
        }
        for key, (kind, part) in expected.items():
            assert (parameter(key).kind, parameter(key).part) == (kind, part)
        assert parameter("circle.radius").unit == "m"
        assert parameter("scenario.payload").unit == "kg"
        assert parameter("smc.phi").unit == "s"
        assert all(p.key == k for k, p in parameters().items())

    def test_unknown_key(self):
        """An unknown key names itself and lists the valid ones, no option."""
        with pytest.raises(UnknownParameter) as err:
            parameter("smc.nope")
        assert str(err.value).startswith("unknown key 'smc.nope'; valid keys: smc.lam")
        assert "--" not in str(err.value)


class TestWithParameters:
    def test_applies_typed_values(self):
        """Gains, circle and scenario parts change; the input is left untouched."""
        changed = with_parameters(
            SCENARIO,
            {
                "smc.k2": (5.0, 8.0),
                "circle.radius": 0.08,
                "scenario.payload": 0.5,
                "scenario.disturbance": Sinusoid(1.0, 0.5),
                "ftsmc.switching": "tanh",
                "scenario.substeps": 2,
            },
        )
        assert changed.gains["smc"].k2.tolist() == [5.0, 8.0]
        assert changed.path.radius == 0.08
        assert changed.conditions.payload == 0.5
        assert changed.conditions.disturbance == Sinusoid(1.0, 0.5)
        assert changed.gains["ftsmc"].switching == "tanh"
        assert changed.timing.substeps == 2
        assert SCENARIO.path.radius == 0.1 and not SCENARIO.gains

    def test_pairs_apply_in_order_and_center_on_reported_axes(self):
        """Pairs apply in order (the last wins); a 2-value center is on (X, Y)."""
        changed = with_parameters(
            SCENARIO,
            [("smc.k2", 3.0), ("smc.k2", 4.0), ("circle.center", (0.25, 0.35))],
        )
        assert changed.gains["smc"].k2.tolist() == [4.0]
        assert changed.path.center.tolist() == [0.25, 0.0, 0.35]

    @pytest.mark.parametrize(
        "values, message",
        [
            ({"smc.k2": -1.0},
             "smc.k2=[-1.0]: SMCGains.k2 must be positive and finite, got [-1.0]"),
            ({"circle.radius": "big"}, "circle.radius=big: expected a finite number"),
            ({"circle.radius": math.inf},
             "circle.radius=inf: expected a finite number"),
            ({"scenario.substeps": 1.5}, "scenario.substeps=1.5: expected an integer"),
            ({"scenario.saturate": 1}, "scenario.saturate=1: expected true or false"),
            ({"scenario.disturbance": "paper"},
             "scenario.disturbance=paper: expected a disturbance value or none"),
            ({"circle.normal": (0.0, 0.0, 0.0)},
             "circle.normal=[0.0,0.0,0.0]: Circle normal must be 3 finite numbers, "
             "not all zero, got [0.0, 0.0, 0.0]"),
        ],
    )  # fmt: skip
    def test_errors_name_the_key_never_a_flag(self, values, message):
        """A rejected value: ParameterError naming the key and the value."""
        with pytest.raises(ParameterError) as err:
            with_parameters(SCENARIO, values)
        assert str(err.value) == message
        assert err.value.key == next(iter(values))
        assert "--" not in str(err.value)
        assert isinstance(err.value, InvalidParameter)


class TestCanonical:
    @pytest.mark.parametrize(
        "key, value",
        [
            ("smc.k2", (5.0, 0.1 + 0.2)),
            ("circle.radius", 1 / 3),
            ("scenario.seed", 7),
            ("scenario.saturate", True),
            ("smc.switching", "sat"),
            ("scenario.disturbance", None),
            ("scenario.disturbance", PaperDisturbance()),
            ("scenario.disturbance", Sum((Sinusoid([1.0, 2.0], 0.5), Step(0.1, 2.0)))),
        ],
    )
    def test_round_trips_exactly(self, key, value):
        """from_canonical(canonical(v)) is v, floats to the last bit."""
        back = from_canonical(key, canonical(value))
        assert canonical(back) == canonical(value)
        if isinstance(value, tuple):
            assert back == value

    def test_arrays_become_lists(self):
        """A numpy array's canonical form is a list of floats."""
        assert canonical(np.array([1.0, 2.5])) == [1.0, 2.5]


def _string_literals(path: Path):
    """(line, text) of every string constant that is not a docstring."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            if isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            if id(node) not in docstrings:
                yield node.lineno, node.value


class TestLayers:
    def test_library_never_imports_the_cli(self):
        """toolkit.sweep and toolkit.study import nothing from toolkit.cli."""
        graph = grimp.build_graph("toolkit")
        for package in ("toolkit.sweep", "toolkit.study"):
            assert not graph.chain_exists(package, "toolkit.cli", as_packages=True), (
                graph.find_shortest_chain(package, "toolkit.cli")
            )

    def test_library_messages_name_no_flag(self):
        """No string of toolkit/sweep or toolkit/study (docstrings aside) is a flag."""
        found = []
        for folder in ("sweep", "study"):
            for path in sorted((ROOT / "toolkit" / folder).glob("*.py")):
                for line, text in _string_literals(path):
                    if any(
                        w.startswith("--") and w[2:3].isalpha() for w in text.split()
                    ):
                        found.append(f"{path.name}:{line}: {text}")
        assert found == []
