"""smc-sweep and smc-tune on a URDF file parse it once in their process."""

from __future__ import annotations

import json

import pytest

from toolkit.robot.make_urdf import main as make_urdf
from toolkit.robot.model import PinocchioModel

pytest.importorskip("pyarrow")


@pytest.fixture
def parsed(monkeypatch):
    """Every path PinocchioModel.from_urdf parses from now on, in order."""
    seen: list[str] = []
    original = PinocchioModel.from_urdf.__func__

    def counting(cls, path, *rest, **options):
        seen.append(str(path))
        return original(cls, path, *rest, **options)

    monkeypatch.setattr(PinocchioModel, "from_urdf", classmethod(counting))
    return seen


@pytest.fixture
def urdf(tmp_path):
    """A 3-joint arm of its own (a new file: no model of it is cached yet)."""
    path = tmp_path / "arm3.urdf"
    args = [str(path), "--lengths", "0.25", "0.2", "0.15", "--masses", "2", "1.5", "1"]
    assert make_urdf(args) == 0
    return path


def test_a_sweep_parses_its_urdf_once(urdf, parsed, tmp_path, capsys):
    """Checks, the base scenario, the table's columns and both runs (in this
    process with --workers 0) share one parse of --robot FILE.urdf."""
    from toolkit.cli.sweep import main

    out = tmp_path / "sweep"
    argv = ["--robot", str(urdf), "--ctrl", "smc", "--duration", "0.05"]
    code = main([*argv, "--grid", "smc.k2=5;8", "--workers", "0", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    assert (out / "results.csv").read_text().count("\n") == 3  # header, 2 runs
    assert parsed == [str(urdf)]


def test_tuning_parses_its_urdf_once(urdf, parsed, tmp_path, capsys):
    """The metric check, the budget, the evaluator, the search and the
    before/after check runs (in this process) share one parse of the URDF."""
    from toolkit.cli.tune import main

    result = tmp_path / "tuned.json"
    argv = ["--robot", str(urdf), "--ctrl", "smc", "--duration", "0.05"]
    search = ["--tune", "smc.k2=1:20", "--popsize", "2", "--maxiter", "1"]
    code = main([*argv, *search, "--workers", "0", "--json", str(result)])
    assert code == 0, capsys.readouterr().err
    assert "smc.k2" in json.loads(result.read_text())["best"]
    assert parsed == [str(urdf)]
