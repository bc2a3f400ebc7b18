"""Figures of --plots: every file written, valid, in-plane, divergence marked."""

import dataclasses
import struct

import matplotlib
import numpy as np
import pytest

from toolkit.figures.style import DIVERGENCE_GID, display_name, stop_note
from toolkit.figures.tracking import FIGURES, in_plane, make_figures, save_figures
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.study.experiment import make_controller, prepare, run
from toolkit.study.scenario import paper_scenario, robot_scenario

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def short(scenario, duration, conditions=None):
    timing = dataclasses.replace(scenario.timing, duration=duration)
    changes = {"timing": timing}
    if conditions is not None:
        changes["conditions"] = conditions
    return dataclasses.replace(scenario, **changes)


def runs_of(scenario, names=("smc", "ftsmc", "ppsmc")):
    experiment = prepare(scenario, len(names))
    return {n: run(experiment, make_controller(experiment, n)) for n in names}


@pytest.fixture(scope="module")
def planar():
    scenario = short(paper_scenario(), 0.5)
    return scenario, runs_of(scenario)


@pytest.fixture(scope="module")
def ur5():
    scenario = short(robot_scenario("ur5"), 0.3)
    return scenario, runs_of(scenario)


@pytest.fixture(scope="module")
def diverged():
    """The paper's PPSMC under the paper disturbance leaves its bound at 0.652 s."""
    scenario = short(paper_scenario(), 0.8, Conditions(disturbance=PaperDisturbance()))
    return scenario, runs_of(scenario, ("smc", "ppsmc"))


def png_size(path):
    """(width, height) from a PNG's IHDR chunk; fails on a non-PNG."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("case", ["planar", "ur5"])
def test_every_figure_is_a_sensible_png(case, request, tmp_path):
    """Every figure is written as a valid PNG of sensible size, for both arms."""
    scenario, runs = request.getfixturevalue(case)
    backend = matplotlib.get_backend()
    paths = save_figures(runs, scenario, tmp_path)
    stateless = set(FIGURES) - {"law_state.png"}  # no law with state here
    assert sorted(p.name for p in paths) == sorted(stateless)
    for path in paths:
        width, height = png_size(path)
        assert 400 <= width <= 3000 and 300 <= height <= 3000, path.name
        assert 10_000 < path.stat().st_size < 2_000_000, path.name
    assert matplotlib.get_backend() == backend


def test_no_pyplot_state(planar, tmp_path):
    """Making and saving figures creates no pyplot figure and keeps the backend."""
    backend = matplotlib.get_backend()
    scenario, runs = planar
    save_figures(runs, scenario, tmp_path)
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []
    assert matplotlib.get_backend() == backend


def test_normalised_error_needs_a_prescribed_performance_run(planar):
    """Without a PPSMC run, the ν(t) figure is skipped and the others made."""
    scenario, runs = planar
    figures = make_figures({"smc": runs["smc"]}, scenario)
    assert "normalised_error.png" not in figures
    assert "phase_portrait.png" in figures


@pytest.mark.parametrize("case", ["planar", "ur5"])
def test_path_is_in_the_circle_plane(case, request):
    """The path line holds the projection of the EE positions on (u, w)."""
    scenario, runs = request.getfixturevalue(case)
    ax = make_figures(runs, scenario)["ee_path.png"].axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    circle = scenario.path
    p = runs["smc"].result.ee_position
    np.testing.assert_allclose(lines["SMC"].get_xdata(), p @ circle.axis_u)
    np.testing.assert_allclose(lines["SMC"].get_ydata(), p @ circle.axis_w)
    desired = lines["desired"]
    xy = np.column_stack([desired.get_xdata(), desired.get_ydata()])
    centre = in_plane(circle.center[None, :], scenario)[0]
    np.testing.assert_allclose(np.linalg.norm(xy - centre, axis=1), circle.radius)


def test_planar_path_axes_are_the_papers():
    """On the planar arm the circle's u, w are the reported X and Y."""
    scenario = paper_scenario()
    np.testing.assert_allclose(scenario.path.axis_u, scenario.axes["x"])
    np.testing.assert_allclose(scenario.path.axis_w, scenario.axes["y"])


def test_divergence_is_marked(diverged):
    """A diverged run is marked where it stopped, with why in its label."""
    scenario, runs = diverged
    ppsmc = runs["ppsmc"]
    assert ppsmc.result.diverged
    note = stop_note(ppsmc)
    assert note is not None and note.startswith("stopped at 0.652 s")
    figures = make_figures(runs, scenario)
    for name in (
        "ee_path.png",
        "cartesian_error_log.png",
        "joint_tracking.png",
        "normalised_error.png",
        "phase_portrait.png",
    ):
        marks = figures[name].findobj(lambda a: a.get_gid() == DIVERGENCE_GID)
        assert marks, name
    legend = figures["joint_tracking.png"].legends[0]
    assert any(note in text.get_text() for text in legend.get_texts())
    # The ν cross sits on the bound δ (0.8) of the joint that left it.
    ax = figures["normalised_error.png"].axes[0]
    crosses = [
        line
        for line in ax.get_lines()
        if line.get_gid() == DIVERGENCE_GID and line.get_marker() == "x"
    ]
    assert len(crosses) == 1
    assert abs(abs(crosses[0].get_ydata()[0]) - 0.8) < 1e-12
    assert not runs["smc"].result.diverged


def test_torque_inset_shows_the_true_peak(planar):
    """Each torque panel's inset holds the run's true peak |τ|."""
    scenario, runs = planar
    fig = make_figures(runs, scenario)["torques.png"]
    insets = [child for ax in fig.axes for child in ax.child_axes]
    assert len(insets) == 2 * 3
    assert {inset.get_label() for inset in insets} == {"peak inset"}
    peak = np.abs(runs["ppsmc"].result.tau[:, 0]).max()
    texts = [t.get_text() for inset in insets for t in inset.texts]
    assert any(f"{peak:.4g}" in t.replace("-", "") for t in texts)


def test_display_names():
    """Controller names are upper-case, as in the tables."""
    assert display_name("ppsmc") == "PPSMC"
    assert display_name("smc sat φ=0.05") == "SMC sat φ=0.05"


def test_robustness_heatmap(tmp_path):
    """The study writes its heat map; a stopped run's cell says when it stopped."""
    from toolkit.figures.robustness import heatmap_figure, save_robustness_figures
    from toolkit.study.robustness import study

    result = study(["smc", "ppsmc"], ["nominal", "disturbance"], 0.8, switching=False)
    paths = save_robustness_figures(result, tmp_path)
    heatmap = tmp_path / "robustness_heatmap.png"
    assert heatmap in paths
    png_size(heatmap)
    fig = heatmap_figure(result)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert "stopped\n0.652 s" in texts
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert labels == ["SMC", "PPSMC"]
