"""A law with the disturbance observer is swept and tuned like any law."""

import json

import pytest

from toolkit.cli import sweep as sweep_cli
from toolkit.cli import tune as tune_cli
from toolkit.cli.circle_tracking import main as circle_tracking
from toolkit.exceptions import InvalidParameter
from toolkit.study.parameters import with_parameters
from toolkit.sweep import SweepSpec
from toolkit.sweep.spec import Axis, Sample
from toolkit.sweep.tuning import Bound, Evaluator, TuningSpec, tunable_keys, tune

SHORT = {"scenario.duration": 0.3}


class TestTunableKeys:
    def test_observed_law_tunes_the_laws_keys_and_the_observer_gain(self):
        """smc+dob tunes the law's own keys (as --set spells them) and observer.gain."""
        assert tunable_keys("smc+dob") == tunable_keys("smc") | {"observer.gain"}
        assert "observer.gain" not in tunable_keys("smc")

    def test_observer_gain_without_the_observer_is_refused(self):
        """Tuned, fixed or drawn observer.gain for a law without it: one line."""
        for sweep, bounds, how in [
            (SweepSpec(("smc",)), (Bound("observer.gain", 1, 9),), "tuned"),
            (
                SweepSpec(("smc",), fixed={"observer.gain": 5.0}),
                (Bound("smc.k2", 1, 9),),
                "fixed",
            ),
        ]:
            with pytest.raises(InvalidParameter) as err:
                TuningSpec(sweep, bounds)
            assert str(err.value) == (
                f"observer.gain is {how}, but smc runs without the disturbance "
                "observer; tune smc+dob (the law with it) or drop the key"
            )
        # drawn: the sweep itself refuses a key that changes none of its laws
        with pytest.raises(InvalidParameter, match="^observer.gain changes none"):
            SweepSpec(
                ("smc",), distributions=(Sample("observer.gain", "uniform", 1, 9),)
            )

    def test_observed_name_is_not_a_key_prefix(self):
        """smc+dob.k2 is not a key: the message lists the tunable ones."""
        with pytest.raises(InvalidParameter) as err:
            TuningSpec(SweepSpec(("smc+dob",)), (Bound("smc+dob.k2", 1, 9),))
        assert str(err.value) == (
            "smc+dob.k2: unknown key for smc+dob; tunable: observer.gain, smc.k1, "
            "smc.k2, smc.lam, smc.phi"
        )

    def test_observer_gain_too_high_for_the_period_before_any_run(self):
        """A bound with L Ts >= 1 is refused when the evaluator is built."""
        spec = TuningSpec(
            SweepSpec(("smc+dob",), fixed=SHORT),
            (Bound("observer.gain", 5.0, 1500.0),),
        )
        with pytest.raises(InvalidParameter, match="use observer.gain < 1000"):
            Evaluator(spec)


def test_tuned_observer_gain_reaches_the_runs():
    """The best observer gain is the one the observed law runs with."""
    sweep = SweepSpec(("smc+dob",), fixed=SHORT)
    spec = TuningSpec(
        sweep,
        (Bound("smc.k2", 1.0, 40.0), Bound("observer.gain", 5.0, 200.0)),
        popsize=2,
        maxiter=1,
        torque_limit=50.0,
    )
    result = tune(spec)
    assert set(result.best) == {"smc.k2", "observer.gain"} and result.feasible
    scenario = with_parameters(sweep.base_scenario(), result.assignments)
    gains = scenario.gains_for("smc+dob")
    assert float(gains.observer_gain[0]) == result.best["observer.gain"]
    assert float(gains.k2[0]) == result.best["smc.k2"]
    rows = Evaluator(spec).rows_of(
        [(("smc.k2", (20.0,)), ("observer.gain", 5.0))]
        + [(("smc.k2", (20.0,)), ("observer.gain", 150.0))]
    )
    assert rows[0][0]["rmse.ee"] != rows[1][0]["rmse.ee"]  # the gain is applied


class TestSweepAxes:
    def test_observed_law_runs_over_its_laws_gains(self):
        """smc+dob runs over smc.k2; observer.gain does not multiply smc's runs."""
        spec = SweepSpec(
            ("smc", "smc+dob", "sta"),
            axes=(Axis("smc.k2", (1.0, 2.0)), Axis("observer.gain", (5.0, 9.0))),
        )
        sizes = {c: len(spec.axes_for(c)) for c in spec.controllers}
        assert sizes == {"smc": 1, "smc+dob": 2, "sta": 0}
        assert spec.size == 2 + 4 + 1

    def test_drawn_law_gain_reaches_the_observed_law(self):
        """A drawn smc.k2 is drawn for smc+dob too (common random numbers)."""
        spec = SweepSpec(
            ("smc", "smc+dob"),
            distributions=(Sample("smc.k2", "uniform", 1, 9),),
            samples=2,
        )
        assert spec.draws("smc+dob") == spec.draws("smc")


def test_sweep_observer_option(tmp_path, capsys):
    """--observer dob runs every controller as <law>+dob; smc+dob with it: exit 2."""
    out = tmp_path / "sweep"
    args = ["--out", str(out), "--dry-run", "--grid", "smc.k2=1,2"]
    assert sweep_cli.main([*args, "--ctrl", "smc,sta", "--observer", "dob"]) == 0
    assert "(smc+dob, sta+dob over 1 axes)" in capsys.readouterr().out
    assert sweep_cli.main([*args, "--ctrl", "smc+dob", "--observer", "dob"]) == 2
    err = capsys.readouterr().err
    assert err == (
        "error: --observer dob: smc+dob already has the observer; give --ctrl smc "
        "with --observer dob, or smc+dob without it\n"
    )


TINY = ["--duration", "0.3", "--popsize", "2", "--maxiter", "1", "--workers", "0"]


def test_tune_observer_option_json_and_check_command(tmp_path, capsys):
    """--observer dob tunes smc+dob; the check command runs it in circle tracking."""
    out = tmp_path / "t.json"
    code = tune_cli.main(
        ["--ctrl", "smc", "--observer", "dob", "--tune", "smc.k2=1:40", "--tune",
         "observer.gain=5:200", "--torque-limit", "50", *TINY, "--json", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    doc = json.loads(out.read_text())
    assert doc["controller"] == "smc+dob" and doc["observer"] == "dob"
    assert set(doc["best"]) == {"smc.k2", "observer.gain"}
    check = doc["check"]
    assert check[check.index("--ctrl") :][:4] == ["--ctrl", "smc", "--observer", "dob"]
    assert "--set" in check and f"observer.gain={doc['best']['observer.gain']!r}" in (
        check
    )
    capsys.readouterr()
    ct_json = tmp_path / "ct.json"
    start = check.index("--ctrl")
    assert circle_tracking([*check[start:], "--json", str(ct_json)]) == 0
    entry = json.loads(ct_json.read_text())["results"]["smc+dob"]
    assert entry["rmse"]["x"] == pytest.approx(doc["after"]["rmse.x"], rel=1e-9)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--ctrl", "smc+dob", "--observer", "dob", "--tune", "smc.k2=1:4"],
         "error: --observer dob: smc+dob already has the observer"),
        (["--ctrl", "smc", "--tune", "observer.gain=1:4"],
         "error: --tune observer.gain is tuned, but smc runs without"),
        (["--ctrl", "smc", "--tune", "smc.k2=1:4", "--set", "observer.gain=3"],
         "error: --tune observer.gain is fixed, but smc runs without"),
        (["--observer", "dob", "--tune", "observer.gain=1:2000"],
         "error: observer.gain = 2000 1/s is too high for Ts = 0.001 s"),
        (["--observer", "dob", "--tune", "observer.gain=0:3"],
         "error: --tune observer.gain=0:3: outside the gain's valid range"),
    ],
)  # fmt: skip
def test_bad_observer_tuning_exits_2_before_any_run(args, message, capsys):
    """Bad combinations: one line, exit 2, nothing simulated."""
    assert tune_cli.main([*args, *TINY]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(message) and captured.err.count("\n") == 1
    assert "generation 1:" not in captured.out


def test_tol_zero_simulates_every_generation():
    """tol = 0: no early stop, maxiter populations; a negative tol is refused."""
    sweep = SweepSpec(("smc",), fixed=SHORT)
    bounds = (Bound("smc.k2", 1.0, 40.0),)
    result = tune(TuningSpec(sweep, bounds, popsize=5, maxiter=3, tol=0.0))
    assert result.generations == 3 and result.evaluations == 3 * 5
    with pytest.raises(InvalidParameter, match="^tol must be finite and >= 0"):
        TuningSpec(sweep, bounds, tol=-1.0)
