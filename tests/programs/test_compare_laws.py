"""compare_laws.py tunes every variant, tables both cases and caches the gains."""

import importlib.util
import json
import math
import re
import sys

import pytest

from tests.support.programs import EXAMPLES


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


# --- the cache is an input (issue #26, item 7) -----------------------------


class FakeTune:
    """tune() without simulating: the middle of each interval, counted."""

    def __init__(self):
        self.calls = []

    def __call__(self, spec):
        from types import SimpleNamespace

        self.calls.append(spec.controller)
        best = {b.key: (b.low + b.high) / 2 for b in spec.bounds}
        return SimpleNamespace(best=best, cost=0.5, feasible=True, evaluations=7)


@pytest.fixture
def fake_tune(example, monkeypatch):
    fake = FakeTune()
    monkeypatch.setattr(example, "tune", fake)
    return fake


def _cached(example, tmp_path, fake_tune, labels=("smc",)):
    """A cache written by a (fake) tuning of ``labels``; its document."""
    todo = [v for v in example.variants() if v.label in labels]
    example.tuned_gains(todo, example.Settings(), tmp_path)
    fake_tune.calls.clear()
    return todo, json.loads((tmp_path / example.GAINS_FILE).read_text())


def test_a_valid_cache_is_reused(example, tmp_path, fake_tune, capsys):
    """Same settings and code, gains in bounds: nothing tuned, nothing warned."""
    todo, document = _cached(example, tmp_path, fake_tune)
    assert document["made_by"] == example.code_version()
    gains = example.tuned_gains(todo, example.Settings(), tmp_path)
    assert (
        fake_tune.calls == []
        and gains["smc"]["best"] == document["gains"]["smc"]["best"]
    )
    assert "warning" not in capsys.readouterr().err


def _spoil(path, change):
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))


@pytest.mark.parametrize(
    "change, says",
    [
        (
            lambda d: d["gains"]["smc"]["best"].update({"smc.lam": 1e6}),
            "smc.lam = 1000000.0 is outside its search",
        ),
        (
            lambda d: d["gains"]["smc"]["best"].update({"smc.k1": -3.0}),
            "smc.k1 = -3.0 is outside its search",
        ),
        (
            lambda d: d["gains"]["smc"]["best"].update({"smc.k2": "5"}),
            "smc.k2 = '5' is outside its search",
        ),
        (
            lambda d: d["gains"]["smc"]["best"].pop("smc.k2"),
            "its gains are not smc.lam, smc.k1, smc.k2",
        ),
        (
            lambda d: d["gains"].update({"smc": [1, 2]}),
            "entry 'smc': not a JSON object",
        ),
        (
            lambda d: d["gains"]["smc"].update({"cost": None}),
            "cost None is not a number",
        ),
        (lambda d: d["gains"]["smc"].update({"feasible": "yes"}), "feasible is not"),
        (lambda d: d["made_by"].update({"sources": "0" * 16}), "made by other code"),
        (lambda d: d["made_by"].update({"toolkit": "0.0.1"}), "made by other code"),
        (lambda d: d.pop("made_by"), "made by other code"),
        (lambda d: d.update({"gains": [1, 2]}), "not a JSON object with a 'gains'"),
    ],
)
def test_a_spoiled_cache_is_named_and_tuned_again(
    example, tmp_path, fake_tune, capsys, change, says
):
    """A gain out of its bounds, a wrong type, another code: one warning line,
    that variant tuned again, and the rewritten cache is valid."""
    todo, _ = _cached(example, tmp_path, fake_tune)
    path = tmp_path / example.GAINS_FILE
    _spoil(path, change)
    capsys.readouterr()
    gains = example.tuned_gains(todo, example.Settings(), tmp_path)
    assert fake_tune.calls == ["smc"]
    warning = [x for x in capsys.readouterr().err.splitlines() if "warning" in x]
    assert len(warning) == 1 and says in warning[0], warning
    assert warning[0].startswith(f"warning: {path}: ") and warning[0].endswith(
        "; tuning again"
    )
    assert all(1.0 <= v <= 60.0 for v in gains["smc"]["best"].values())
    assert (
        example._unusable(json.loads(path.read_text())["gains"]["smc"], todo[0]) is None
    )


@pytest.mark.parametrize(
    "text", ["[1, 2]", "not json", "\udcff", "[" * 100_000, "", "null", '{"gains": 3}']
)
def test_a_cache_that_is_not_a_cache_is_tuned_again(
    example, tmp_path, fake_tune, capsys, text
):
    """A JSON array, garbage, bytes that are not UTF-8, 100,000 nested arrays:
    one warning line, no traceback, tuned again."""
    path = tmp_path / example.GAINS_FILE
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    todo = [v for v in example.variants() if v.label == "smc"]
    example.tuned_gains(todo, example.Settings(), tmp_path)
    assert fake_tune.calls == ["smc"]
    err = capsys.readouterr().err
    assert err.count("warning:") == 1 and "tuning again" in err, err


def test_a_huge_cache_is_not_read(example, tmp_path, fake_tune, capsys, monkeypatch):
    """A file above CACHE_BYTES is refused by its size, before it is read."""
    path = tmp_path / example.GAINS_FILE
    path.write_text(" " * 2048 + "{}")
    monkeypatch.setattr(example, "CACHE_BYTES", 1024)
    todo = [v for v in example.variants() if v.label == "smc"]
    example.tuned_gains(todo, example.Settings(), tmp_path)
    assert fake_tune.calls == ["smc"]
    assert "larger than 1024 bytes" in capsys.readouterr().err


def test_the_code_digest_follows_the_sources(example, tmp_path, monkeypatch):
    """An edit to a source a run goes through (or a URDF) changes the digest;
    one to the command lines or the viewer does not."""
    from types import SimpleNamespace

    package = tmp_path / "toolkit"
    for rel in ("__init__.py", "control/smc.py", "robot/urdf/arm.urdf", "cli/x.py",
                "viewer/y.py"):  # fmt: skip
        (package / rel).parent.mkdir(parents=True, exist_ok=True)
        (package / rel).write_text("a = 1\n")
    fake = SimpleNamespace(__file__=str(package / "__init__.py"), __version__="9")
    monkeypatch.setattr(example, "toolkit", fake)
    first = example.code_version()
    assert first["toolkit"] == "9" and first["torque_limit"] == example.LIMIT
    for rel in ("cli/x.py", "viewer/y.py"):
        (package / rel).write_text("a = 2\n")
        assert example.code_version() == first, rel
    seen = {first["sources"]}
    for rel in ("control/smc.py", "robot/urdf/arm.urdf"):
        (package / rel).write_text("a = 3\n")
        seen.add(example.code_version()["sources"])
    assert len(seen) == 3


def test_the_cache_in_the_toolkits_folder_digest_is_stable(example):
    """Two reads of the real sources give the same digest (no time, no order)."""
    assert example.code_version() == example.code_version()


# --- values and outputs refused up front (issue #26, item 4) ---------------


@pytest.mark.parametrize(
    "args, says",
    [
        (["--seed", "-1"], "error: --seed must be >= 0, got -1"),
        (["--duration", "0"], "error: --duration 0: "),
        (["--duration", "1e9"], "error: --duration 1e+09: 48 runs of 1e+09 s"),
        (["--duration", "nan"], "error: --duration nan: "),
        (["--tune-duration", "0"], "error: --tune-duration 0: "),
        (["--tune-duration", "1e9"], "error: --tune-duration 1e+09: "),
        (["--tune-duration", "0.0015"], "error: --tune-duration 0.0015: "),
        (["--chattering-weight", "-1"], "error: chattering_weight must be finite"),
        (["--threads", "0"], "error: --threads must be >= 1, got 0 (use --threads 1)"),
        (
            ["--threads", str(10**20)],
            f"error: --threads must be <= 256, got {10**20} (use --threads 2 on a "
            "2-core machine)",
        ),
    ],
)
def test_bad_values_are_refused_before_any_tuning(
    example, tmp_path, fake_tune, capsys, args, says
):
    """One line, exit 2, nothing tuned and no folder made (the refused
    --duration 1e9 used to show every run as "diverged" and exit 0)."""
    out = tmp_path / "out"
    assert example.program(["--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(says) and err.count("\n") == 1, err
    assert fake_tune.calls == [] and not out.exists()


def test_outputs_that_cannot_be_written_are_refused_first(
    example, tmp_path, fake_tune, capsys
):
    """--out a file, the cache or the table a folder: one line, exit 2, no tuning."""
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert example.program(["--out", str(plain)]) == 2
    assert "is not a folder" in capsys.readouterr().err
    for name in ("tuned_gains.json", "table.md"):
        out = tmp_path / name.replace(".", "_")
        (out / name).mkdir(parents=True)
        assert example.program(["--out", str(out), "--only", "smc"]) == 2
        err = capsys.readouterr().err
        expected = f"cannot write --out's {name}: {out / name} is a folder, give a file"
        assert err == f"error: {expected}\n"
    assert fake_tune.calls == []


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


def test_the_batches_run_on_both_cores_by_default(example, tmp_path, monkeypatch):
    """--threads: min(2, CPUs) unless told; the runs use it; the caller's comes back."""
    import os

    assert example.build_parser().parse_args(["--out", "x"]).threads == min(
        2, os.cpu_count() or 1
    )
    from toolkit.sim.loop import native_threads

    before = native_threads()
    told = []
    monkeypatch.setattr(
        example, "evaluate", lambda *args: told.append(native_threads()) or []
    )
    monkeypatch.setattr(example, "figure", lambda *args: None)
    out = tmp_path / "out"
    assert example.main(["--out", str(out), "--default-gains", "--threads", "3"]) == 0
    assert told == [3]  # the runs saw 3 threads
    assert native_threads() == before  # and the caller gets its own back
