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

    def on(front):
        return {(law, case) for (law, _, case), m in front.items() if m.on_front}

    assert on(example.pareto(rows)) == {
        ("a", "nominal"), ("b", "nominal"), ("c", "nominal"), ("d", "disturbed"),
    }  # fmt: skip
    twin = [_row("x", "nominal", 1.0, 1.0), _row("y", "nominal", 1.0, 1.0)]
    assert on(example.pareto(twin)) == {("x", "nominal"), ("y", "nominal")}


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
    rows = [line.split(" | ") for line in text.splitlines() if line.count("|") == 12]
    cells = {(r[0].strip("| "), r[2]): r[3:] for r in rows[2:]}
    assert {r[1] for r in rows[2:]} == {"nominal"}  # tuned on
    assert set(cells) == {(label, c) for label in labels for c in example.CASES}
    ran = [values for values in cells.values() if values[0] != "diverged"]
    assert len(ran) >= len(cells) // 2  # the check below is not vacuous
    for values in ran:
        assert values[-1].strip("| ") in ("yes", "no")  # slides
        values = values[:-1]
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


def test_the_disturbed_objective_tunes_on_the_disturbed_case(example, tmp_path):
    """Tuned disturbed: the paper disturbance and a 1.2 mass scale in every
    tuning run (the evaluation's disturbed case), its own cache key and folder."""
    from toolkit.sim.disturbances import PaperDisturbance

    variant = example.variants()[0]
    nominal = dict(example.Settings().spec(variant).sweep.fixed)
    disturbed = dict(example.Settings().spec(variant.tuned_on("disturbed")).sweep.fixed)
    assert (
        "scenario.disturbance" not in nominal and "scenario.mass_scale" not in nominal
    )
    assert disturbed.pop("scenario.disturbance") == PaperDisturbance()
    assert disturbed.pop("scenario.mass_scale") == 1.2
    assert disturbed == nominal
    case = example.CASES["disturbed"]
    assert case.disturbance == PaperDisturbance() and case.mass_scale == 1.2
    key = example._entry_key(variant.tuned_on("disturbed"))
    assert key.pop("objective") == "disturbed" and key == example._entry_key(variant)
    assert example.gains_folder(tmp_path, "nominal") == tmp_path
    assert example.gains_folder(tmp_path, "disturbed") == tmp_path / "tuned-disturbed"


def _outcome(result, metrics=None):
    from types import SimpleNamespace

    return SimpleNamespace(run=SimpleNamespace(metrics=metrics, result=result))


def test_a_diverged_row_says_when_which_joint_and_why(example):
    """The bound left, its time and joint, below the table (not only "diverged")."""
    from types import SimpleNamespace

    from toolkit.exceptions import BoundViolation

    left = BoundViolation(0.4123, 1, 1.2e-3, 1.1e-3)
    r = example.row("ppsmc", "disturbed", _outcome(SimpleNamespace(
        diverged=True, divergence=left)), "nominal")  # fmt: skip
    text = example.table([r])
    assert "| ppsmc | nominal | disturbed | diverged |" in text
    assert text.endswith(
        "\n- ppsmc (tuned nominal, disturbed): t = 0.412 s, q2: PPSMC error "
        "+1.200e-03 rad left its bound ±1.100e-03 rad"
    )
    failed = SimpleNamespace(run=None, error="InvalidGains: k must be > 0")
    assert example.row("x", "nominal", failed)["divergence"] == (
        "did not run: InvalidGains: k must be > 0"
    )


def test_the_slides_columns_come_from_the_runs_logs(example):
    """|s| in the band and sign changes after 1 s, the worst joint's, and the
    verdict, as sliding_summary computes them on the logged t, s."""
    from types import SimpleNamespace

    import numpy as np

    t = np.arange(0.0, 2.001, 0.5)  # 0, 0.5, 1, 1.5, 2 s
    s = np.array([[9.0, 9.0], [9.0, -9.0], [0.01, 0.3], [-0.01, 0.02], [0.01, -0.2]])
    metrics = SimpleNamespace(
        rmse={"x": 3e-3, "y": 4e-3}, settling_time_s=None, bound_violations=0,
        peak_torque={"q1": 50.0, "q2": 20.0}, chattering_index={"q1": 1.0, "q2": 3.0},
    )  # fmt: skip
    result = SimpleNamespace(diverged=False, t=t, s=s, duration=2.0)
    r = example.row("smc", "nominal", _outcome(result, metrics), "disturbed", 0.05)
    assert r["rmse_mm"] == pytest.approx(5.0) and r["chattering"] == 2.0
    assert r["inside"] == pytest.approx(1 / 3) and r["slides"] is False
    assert r["flips"] == pytest.approx(1.0)  # q2: one change in 1 s (q1: two)
    assert r["median_s"] == pytest.approx(0.2)
    line = example.table([r]).splitlines()[2]
    assert line == (
        "| smc | disturbed | nominal | 5.00 | - | 50.0 | 2 | 0 | 33 | 1 | no |"
    )


def test_front_text_marks_the_ties(example):
    """A run ahead only by less than 0.01 mm is off the front; one beaten only
    by less than the precision is on it, marked; each (objective, case) alone."""
    rows = [
        {**_row("asmc+dob sat", "nominal", 5.040, 12.8), "objective": "nominal"},
        {**_row("ppsmc+dob", "nominal", 5.036, 21.2), "objective": "nominal"},
        {**_row("ismc", "nominal", 5.17, 8.67), "objective": "nominal"},
        {**_row("smc", "nominal", 5.175, 8.70), "objective": "nominal"},
        {**_row("ppsmc+dob", "nominal", 9.0, 90.0), "objective": "disturbed"},
    ]
    front = example.pareto(rows)
    assert example.front_text(front).splitlines()[1:] == [
        "- tuned disturbed, nominal: ppsmc+dob",
        "- tuned nominal, nominal: asmc+dob sat, ismc, smc (only by a tie)",
        "  - off only by the tie rule (exactly, nothing beats them): ppsmc+dob",
    ]


@pytest.mark.slow
def test_tiny_run_of_both_objectives(example, tmp_path):
    """--objective both: two tunings, two caches, rows and gains of each."""
    out = tmp_path / "both"
    only = ["--only", "smc,sta"]
    assert example.main(["--out", str(out), *TINY, *only, "--objective", "both"]) == 0
    text = (out / "table.md").read_text()
    for objective in example.OBJECTIVES:
        document = json.loads(
            (example.gains_folder(out, objective) / example.GAINS_FILE).read_text()
        )
        assert set(document["gains"]) == {"smc", "sta"}
        assert f"Tuned gains, tuned {objective} " in text
        for case in example.CASES:
            assert f"| smc | {objective} | {case} |" in text
            assert f"- tuned {objective}, {case}: " in text


def test_every_law_has_a_band_in_the_units_of_its_s(example):
    """A sign law's band is a threshold in its s's unit (NTSMC's s is in rad);
    a sat variant's band is its layer φ."""
    from toolkit.control.registry import describe
    from toolkit.study import paper_scenario
    from toolkit.study.sliding import band_width

    units = {law: describe(law).surface_unit for law in example.LAWS}
    assert set(units.values()) <= set(example.THRESHOLDS)
    assert units["ntsmc"] == "rad" and example.THRESHOLDS["rad"] == 1e-3
    assert units["smc"] == "rad/s" and example.THRESHOLDS["rad/s"] == example.PHI
    base = paper_scenario()
    for variant in example.variants():
        gains = example.scenario_of(base, variant, {}).gains_for(variant.controller)
        threshold = example.THRESHOLDS[units[variant.law]]
        expected = example.PHI if variant.label.endswith(" sat") else threshold
        if variant.law == "rppsmc":  # its default switching is sat, φ = 10
            expected = 10.0
        assert band_width(gains, threshold) == expected, variant.label
