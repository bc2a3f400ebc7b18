"""compare_laws.py tunes every variant, tables both cases and caches the gains."""

import importlib.util
import json
import math
import re
import sys

import pytest

from conftest import EXAMPLES


@pytest.fixture(scope="module")
def example():
    """examples/compare_laws.py as a module."""
    spec = importlib.util.spec_from_file_location(
        "compare_laws_example", EXAMPLES / "compare_laws.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules[spec.name]


def _row(law, case, rmse, chattering, diverged=False):
    return {"law": law, "case": case, "rmse_mm": rmse, "chattering": chattering,
            "diverged": diverged}  # fmt: skip


def test_pareto_front_of_a_hand_made_set(example):
    """Non-dominated per case; ties on one axis dominate; diverged runs never count."""
    rows = [
        _row("a", "nominal", 1.0, 100.0),  # front: most accurate
        _row("b", "nominal", 2.0, 10.0),  # front
        _row("c", "nominal", 3.0, 1.0),  # front: smoothest
        _row("d", "nominal", 2.5, 50.0),  # dominated by b
        _row("e", "nominal", 2.0, 20.0),  # dominated by b (equal RMSE, more chatter)
        _row("f", "nominal", 0.1, 0.1, diverged=True),  # never on the front
        _row("d", "disturbed", 2.5, 50.0),  # alone in its case: front
        _row("g", "disturbed", 9.0, 60.0),  # dominated by d there
    ]
    assert example.pareto(rows) == {
        ("a", "nominal"), ("b", "nominal"), ("c", "nominal"), ("d", "disturbed"),
    }  # fmt: skip
    twin = [_row("x", "nominal", 1.0, 1.0), _row("y", "nominal", 1.0, 1.0)]
    assert example.pareto(twin) == {("x", "nominal"), ("y", "nominal")}


def test_every_law_with_and_without_observer_and_layers(example):
    """24 variants: 8 laws x (law, +dob), and sat variants of the switching laws."""
    labels = [v.label for v in example.variants()]
    assert len(labels) == len(set(labels)) == 8 * 2 + 4 * 2
    for law in example.LAWS:
        assert {law, f"{law}+dob"} <= set(labels)
    for variant in example.variants():
        spec = example.Settings().spec(variant)  # a valid tuning of each
        assert spec.torque_limit == example.LIMIT and spec.tol == 0.0
        assert (spec.controller == variant.controller) and (
            ("observer.gain" in {b.key for b in spec.bounds})
            == variant.controller.endswith("+dob")
        )


TINY = ["--duration", "0.2", "--tune-duration", "0.1", "--popsize", "1",
        "--maxiter", "1"]  # fmt: skip
NUMBER = re.compile(r"^-?\d+(\.\d+)?(e[+-]\d+)?$")


@pytest.mark.slow
def test_tiny_run_covers_every_variant_and_reuses_the_cache(
    example, tmp_path, monkeypatch, capsys
):
    """Rows for every variant in both cases, finite; a rerun tunes nothing."""
    calls = []
    tune = example.tune

    def counted(spec):
        calls.append(spec.controller)
        return tune(spec)

    monkeypatch.setattr(example, "tune", counted)
    out = tmp_path / "compare"
    assert example.main(["--out", str(out), *TINY]) == 0
    labels = [v.label for v in example.variants()]
    assert len(calls) == len(labels)
    text = (out / "table.md").read_text()
    rows = [line.split(" | ") for line in text.splitlines() if line.count("|") == 8]
    cells = {(r[0].strip("| "), r[1]): r[2:] for r in rows[2:]}
    assert set(cells) == {(label, c) for label in labels for c in example.CASES}
    ran = [values for values in cells.values() if values[0] != "diverged"]
    assert len(ran) >= len(cells) // 2  # the check below is not vacuous
    for values in ran:
        numbers = [v.strip("| ") for v in values if v.strip("| ") != "-"]
        assert all(NUMBER.match(v) and math.isfinite(float(v)) for v in numbers)
    for label in labels:  # both cases and the tuned gains
        assert text.count(f"\n| {label} |") == 3
    document = json.loads((out / example.GAINS_FILE).read_text())
    assert set(document["gains"]) == set(labels)
    for entry in document["gains"].values():
        assert all(math.isfinite(v) for v in entry["best"].values())
    assert (out / "pareto.png").stat().st_size > 0
    capsys.readouterr()
    calls.clear()
    assert example.main(["--out", str(out), *TINY]) == 0  # the same settings
    assert calls == [] and "tuned " not in capsys.readouterr().err
    assert (out / "table.md").read_text() == text
    assert example.main(["--out", str(out), *TINY, "--only", "sta", "--seed", "1"]) == 0
    assert calls == ["sta"]  # another seed: tuned again


def test_bad_input_exits_2_before_any_run(example, tmp_path, capsys):
    """An unknown --only label or a bad tuning setting: one line, exit 2."""
    out = tmp_path / "bad"
    assert example.main(["--out", str(out), "--only", "smc,nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --only smc,nope: unknown label(s) nope; known: smc,")
    assert example.main(["--out", str(out), "--popsize", "0"]) == 2
    assert capsys.readouterr().err == "error: popsize must be an integer >= 1\n"
    assert not out.exists()
