"""A disturbance's command-line text is written by the programs, not by the value."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from toolkit.cli.parsing import format_disturbance, format_value, parse_disturbance
from toolkit.sim.disturbances import (
    PaperDisturbance,
    Sinusoid,
    Step,
    Sum,
    resolve_disturbance,
)

VALUES = (
    (Sinusoid(2.0, 0.5), "sin:2/0.5/0/0"),
    (Sinusoid((2.0, 1.0), 0.5, (1.0, 0.0), 0.25), "sin:2,1/0.5/1,0/0.25"),
    (Step(1.0, 0.5), "step:1/0.5"),
    (PaperDisturbance(), "paper"),
    (Sum((PaperDisturbance(), Step(0.1, (2.0, 3.0)))), "paper+step:0.1/2,3"),
)


@pytest.mark.parametrize(
    "value", [v for v, _ in VALUES], ids=lambda v: type(v).__name__
)
def test_the_values_hold_no_command_line_text(value):
    """Disturbance values (the sim layer) have no ``spec`` text of their own."""
    assert not hasattr(value, "spec")


@pytest.mark.parametrize(("value", "text"), VALUES, ids=[t for _, t in VALUES])
def test_short_text_is_the_json_form_and_parses_back(value, text):
    """The short form (%g numbers) reads back to the same torques."""
    assert format_disturbance(value) == text
    again = parse_disturbance(text)
    for t in (0.0, 0.3, 1.7):
        np.testing.assert_array_equal(
            resolve_disturbance(again, 2)(t), resolve_disturbance(value, 2)(t)
        )


def test_exact_text_keeps_every_digit():
    """With exact, a number %g would round comes back bit for bit (--set)."""
    value = Sum((Sinusoid(0.1 + 0.2, 1 / 3), Step(1 / 7, 2 / 3)))
    short = format_disturbance(value)
    exact = format_disturbance(value, exact=True)
    assert short == "sin:0.3/0.333333/0/0+step:0.142857/0.666667"
    assert exact == format_value(value)
    assert exact == (
        "sin:0.30000000000000004/0.3333333333333333/0.0/0.0"
        "+step:0.14285714285714285/0.6666666666666666"
    )
    back = parse_disturbance(exact)
    assert format_disturbance(back, exact=True) == exact


def test_json_document_writes_the_disturbance_as_its_option_text(tmp_path, capsys):
    """circle_tracking --json: conditions.disturbance is the --disturbance text."""
    from toolkit.cli.circle_tracking import main

    out = tmp_path / "run.json"
    argv = ["--ctrl", "smc", "--duration", "0.05", "--no-viewer", "--json", str(out)]
    code = main([*argv, "--disturbance", "sin:2,1/0.5/1,0+step:1/0.5"])
    assert code == 0, capsys.readouterr().err
    document = json.loads(out.read_text())
    assert document["scenario"]["conditions"]["disturbance"] == (
        "sin:2,1/0.5/1,0/0+step:1/0.5"
    )


def test_sweep_table_writes_a_disturbance_axis_as_its_option_text(tmp_path, capsys):
    """smc-sweep: a varied disturbance's results.csv cells are the option's text
    (``none`` for none), in the chunks and the table alike."""
    pytest.importorskip("pyarrow")
    from toolkit.cli.sweep import main

    out = tmp_path / "sweep"
    axis = "scenario.disturbance=none;sin:1/0.5;paper+step:0.1/2"
    argv = ["--ctrl", "smc", "--duration", "0.05", "--workers", "0"]
    assert main([*argv, "--grid", axis, "--out", str(out)]) == 0, capsys.readouterr()
    with (out / "results.csv").open() as handle:
        cells = [row["scenario.disturbance"] for row in csv.DictReader(handle)]
    assert cells == ["none", "sin:1/0.5/0/0", "paper+step:0.1/2"]
    import pyarrow.parquet as pq

    stored = pq.read_table(out / "chunks").column("scenario.disturbance").to_pylist()
    assert sorted(stored) == sorted(cells)
