"""Sweep figures count every run, name the failure reason and carry units."""

from __future__ import annotations

import pytest

from toolkit.exceptions import BoundViolation, SimulationDiverged
from toolkit.figures import sweep as figures
from toolkit.figures.sweep import (
    metric_unit,
    save_monte_carlo_figures,
    save_sweep_figures,
)
from toolkit.sweep import results
from toolkit.sweep.results import FAILURES, failure_rates, failure_reason
from toolkit.sweep.spec import Axis, Sample, SweepSpec

pytest.importorskip("matplotlib")


def rows_of(controller, outcomes):
    """Rows of one controller: 'ok', 'touched', 'bound', 'diverged', 'failed'."""
    rows = []
    for i, outcome in enumerate(outcomes):
        row = {"controller": controller, "sample": i, "scenario.payload": 0.1 * i,
               "circle.radius": 0.05, "rmse.x": None, "bound_violations": None,
               "divergence": None}  # fmt: skip
        if outcome in ("ok", "touched"):
            row.update(status="ok", **{"rmse.x": 1e-3 * (i + 1)})
            row["bound_violations"] = 3 if outcome == "touched" else 0
        elif outcome == "bound":
            row.update(
                status="diverged", divergence=str(BoundViolation(1.0, 0, 0.2, 0.1))
            )
        elif outcome == "diverged":
            row.update(
                status="diverged",
                divergence=str(SimulationDiverged(1.0, 1, "the state is not finite")),
            )
        else:
            row.update(status="failed")
        rows.append(row)
    return rows


SPEC = SweepSpec(
    ("smc", "ppsmc"),
    axes=(Axis("circle.radius", (0.05,)),),
    distributions=(Sample("scenario.payload", "uniform", 0.0, 1.0),),
    samples=10,
)
ROWS = rows_of("smc", ["ok"] * 9 + ["diverged"]) + rows_of(
    "ppsmc", ["ok", "touched"] + ["bound"] * 7 + ["failed"]
)


def test_reasons_partition_the_statuses():
    """Every non-ok run has exactly one reason; ok runs none."""
    for row in ROWS:
        reason = failure_reason(row)
        assert (reason is None) == (row["status"] == "ok")
        assert reason is None or reason in FAILURES
    rates = failure_rates(ROWS, SPEC)
    assert rates["ppsmc"]["bound left"] == pytest.approx(0.7)
    assert rates["ppsmc"]["diverged otherwise"] == 0.0  # all were the bound
    assert rates["ppsmc"]["failed to start"] == pytest.approx(0.1)
    assert rates["ppsmc"]["bound touched"] == pytest.approx(0.1)
    assert rates["smc"]["diverged otherwise"] == pytest.approx(0.1)
    for name in ("smc", "ppsmc"):
        completed = (
            sum(r["status"] == "ok" for r in ROWS if r["controller"] == name) / 10
        )
        assert completed + sum(rates[name][k] for k in FAILURES) == pytest.approx(1)


def test_the_bound_violation_message_is_what_the_reason_reads():
    assert results.BOUND_LEFT in str(BoundViolation(0.5, 1, 0.3, 0.2))
    assert results.BOUND_LEFT not in str(SimulationDiverged(0.5, 1, "not finite"))


@pytest.mark.parametrize(
    "metric, unit",
    [("rmse.x", "m"), ("rmse.q2", "rad"), ("max_error.y", "m"),
     ("max_error.q1", "rad"), ("rmse.ee", "m"), ("settling_time_s", "s"),
     ("peak_torque.q1", "N m"), ("chattering_index.q2", "N m/s"),
     ("diverged_at_s", "s"), ("bound_violations", "samples")],
)  # fmt: skip
def test_metric_units(metric, unit):
    assert metric_unit(metric) == unit


@pytest.fixture
def drawn(monkeypatch, tmp_path):
    """The figures the functions save, captured instead of written."""
    saved = []

    def capture(fig, path):
        saved.append(fig)
        return path

    monkeypatch.setattr(figures, "save_figure", capture)
    return saved


def labels(fig):
    return [
        (ax.get_xlabel(), ax.get_ylabel())
        for ax in fig.axes
        if ax.get_label() != "<colorbar>"
    ]


def test_monte_carlo_figures_count_every_run(drawn, tmp_path):
    """PPSMC completed 2 of 10: the strip shows all 10, not 2 good ones."""
    save_monte_carlo_figures(ROWS, SPEC, ["rmse.x"], tmp_path)
    distribution, failures = drawn
    ax, strip = distribution.axes[:2]
    assert ax.get_ylabel() == "rmse.x [m]"
    assert strip.get_ylabel() == "runs"
    heights = {}
    for container, text in zip(strip.containers, ("completed", *FAILURES)):
        heights[text] = [bar.get_height() for bar in container]
    assert heights["completed"] == [9, 2]
    assert heights["bound left"] == [0, 7]
    assert heights["diverged otherwise"] == [1, 0]
    assert heights["failed to start"] == [0, 1]
    assert sum(map(sum, heights.values())) == len(ROWS)
    legend = [t.get_text() for t in failures.axes[0].get_legend().get_texts()]
    assert legend == list(FAILURES)
    assert failures.axes[0].get_ylabel() == "runs [%]"
    assert "touched the bound: SMC 0%, PPSMC 10%" in failures.axes[0].get_title()


def test_sweep_axes_carry_units(drawn, tmp_path):
    spec = SweepSpec(
        ("smc",),
        axes=(
            Axis("circle.radius", (0.05, 0.08)),
            Axis("scenario.payload", (0.0, 0.5)),
        ),
    )
    rows = [
        {"controller": "smc", "circle.radius": r, "scenario.payload": p,
         "rmse.x": 1e-3 + r * p, "status": "ok"}
        for r in (0.05, 0.08) for p in (0.0, 0.5)
    ]  # fmt: skip
    save_sweep_figures(rows, spec, "rmse.x", tmp_path)
    found = [pair for fig in drawn for pair in labels(fig)]
    assert ("circle.radius [m]", "rmse.x [m]") in found
    assert ("scenario.payload [kg]", "rmse.x [m]") in found
    assert ("circle.radius [m]", "scenario.payload [kg]") in found
