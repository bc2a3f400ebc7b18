"""A law defined outside the toolkit (tests/support/own_law.py), registered with one
call, runs through the command line, a sweep and the figures with its own
name, colour and label (docs/own_law.md)."""

import csv
import json

import numpy as np
import pytest
from matplotlib.image import imread

from tests.support.own_law import PDSat, PDSatGains
from toolkit.cli import circle_tracking, sweep
from toolkit.control import CONTROLLERS, describe, register, unregister
from toolkit.exceptions import InvalidParameter

RGB = (0xBC / 255, 0x3C / 255, 0x9F / 255)


@pytest.fixture
def own_law():
    """PDSat registered for one test, then removed."""
    register(PDSat)
    try:
        yield PDSat
    finally:
        unregister(PDSat.name)
    assert "pdsat" not in CONTROLLERS


def colour_pixels(path, rgb, tolerance=0.02) -> int:
    """Number of pixels of a PNG within ``tolerance`` of ``rgb``."""
    image = imread(path)[..., :3]
    return int((np.abs(image - np.asarray(rgb)).max(axis=-1) < tolerance).sum())


def test_register_rules(own_law):
    """Registering is idempotent; a taken name, an alias, a non-law or a
    built-in's removal are refused with the name in the message."""
    assert register(PDSat) is PDSat and CONTROLLERS["pdsat"] is PDSat
    clash = type("Clash", (PDSat,), {"name": "smc"})
    with pytest.raises(InvalidParameter, match="'smc' is taken"):
        register(clash)
    alias = type("Alias", (PDSat,), {"name": "nftsmc"})
    with pytest.raises(InvalidParameter, match="'nftsmc' is taken"):
        register(alias)
    with pytest.raises(InvalidParameter, match="Controller subclass"):
        register(int)
    with pytest.raises(InvalidParameter, match="'smc' is not a registered user"):
        unregister("smc")


def test_description_and_defaults(own_law):
    """The law's description is read by name; a law with none gets the
    upper-case name and a spare colour, and no sliding curve or layer check."""
    info = describe("pdsat sat φ=0.05")
    assert (info.label, info.color, info.rgb) == (
        "PD-sat",
        "#bc3c9f",
        pytest.approx(RGB),
    )
    bare = type("Bare", (PDSat,), {"name": "bare", "info": PDSat.info.__class__()})
    assert bare.description().label == "BARE"
    assert bare.description().color.startswith("#")
    variant = type("Variant", (PDSat,), {"name": "variant"}).description()
    assert (variant.label, variant.surface) == ("VARIANT", PDSat.info.surface)
    assert variant.color != PDSat.info.color
    need = PDSat.layer_condition(PDSatGains()).min_width(1e-3)
    assert float(need[0]) == pytest.approx(2.0 / (2000.0 - 20.0))


def test_command_line_and_figures(own_law, tmp_path, capsys):
    """--ctrl pdsat runs in-process: it converges (RMSE below 1 mm after the
    transient, settles), the figures exist and draw the law in its colour
    with its label; a layer too thin for Ts warns naming the φ needed."""
    out, plots = tmp_path / "run.json", tmp_path / "plots"
    code = circle_tracking.main(
        [
            "--ctrl",
            "pdsat",
            "--duration",
            "2",
            "--no-viewer",
            "--json",
            str(out),
            "--plots",
            str(plots),
            "--set",
            "pdsat.k=3",
        ]
    )
    assert code == 0
    result = json.loads(out.read_text())
    metrics = result["results"]["pdsat"]
    assert not metrics["diverged"]
    assert metrics["settling_time_s"] is not None and metrics["settling_time_s"] < 1.5
    assert metrics["rmse"]["x"] < 0.02 and metrics["max_error"]["x"] < 0.06
    assert result["gains"]["pdsat"]["k"] == [3.0]
    for name in ("ee_path.png", "joint_tracking.png", "phase_portrait.png"):
        assert colour_pixels(plots / name, RGB) > 200, name
    assert not (plots / "normalised_error.png").exists()  # no prescribed bounds
    capsys.readouterr()
    circle_tracking.main(
        ["--ctrl", "pdsat", "--duration", "0.05", "--no-viewer"]
        + ["--set", "pdsat.phi=0.0009"]
    )
    err = capsys.readouterr().err
    assert "warning: pdsat: the sat boundary layer" in err
    assert "use phi > 0.00102 " in err


def test_figure_labels(own_law):
    """The figures' legends and titles use the law's display name."""
    import dataclasses

    from toolkit import paper_scenario, prepare, run
    from toolkit.figures.tracking import phase_figure, sliding_figure
    from toolkit.task import Timing

    scenario = dataclasses.replace(paper_scenario(), timing=Timing(0.2))
    experiment = prepare(scenario)
    runs = {"pdsat": run(experiment, PDSat(experiment.model))}
    titles = [ax.get_title() for ax in sliding_figure(runs, scenario).axes]
    assert titles[0] == "PD-sat\n[s = ė + (kp/kd)e, rad/s]"
    phase = phase_figure(runs, scenario)
    lines = [
        ln
        for ax in phase.axes
        for ln in ax.lines
        if ln.get_label() == "sliding line s = 0"
    ]
    assert len(lines) == 2  # drawn from the law's sliding_curve, one per joint
    e = lines[0].get_xdata()
    np.testing.assert_allclose(lines[0].get_ydata(), -5.0 * e)


def test_sweep(own_law, tmp_path):
    """A two-point sweep of pdsat.k in this process writes one CSV row per
    run, both converged, and its figures in the law's colour."""
    out = tmp_path / "sweep"
    code = sweep.main(
        [
            "--ctrl",
            "pdsat",
            "--grid",
            "pdsat.k=1,4",
            "--duration",
            "1",
            "--workers",
            "0",
            "--out",
            str(out),
            "--plots",
            "--metric",
            "rmse.x",
        ]
    )
    assert code == 0
    with open(out / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert sorted(float(r["pdsat.k"]) for r in rows) == [1.0, 4.0]
    assert all(r["controller"] == "pdsat" for r in rows)
    assert all(float(r["rmse.x"]) < 0.03 for r in rows)
    figures = sorted((out / "figures").glob("*.png"))
    assert figures
    assert colour_pixels(figures[0], RGB) > 50


def test_docs_show_this_module():
    """docs/own_law.md shows tests/support/own_law.py's law verbatim."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    law = (root / "tests" / "support" / "own_law.py").read_text()
    body = law.split("from __future__ import annotations\n\n", 1)[1]
    assert f"```python\n{body}```" in (root / "docs" / "own_law.md").read_text()
