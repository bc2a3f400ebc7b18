"""Values are refused at the boundary, or taken as documented (issue #26, 8 and 9).

The programs: an empty ``--path`` or ``--orientation`` is not the default; a
pair of ``--set`` keys checked together is checked as a pair; a grid axis
that changes nothing is refused as other no-op axes are, and a grid's axes
are checked together; ``smc-tune`` refuses a scenario that cannot run
before its search; each option is named in its own error; an alias is its
law; a package folder must exist; a ``--spec`` file is bounded; urdfdom's
own lines do not come before ours. The API: the differentiators refuse a
NaN sample (and keep their state), a NaN start and shapes that do not fit;
``run_from_logs`` refuses missing axes; junk values of the sim, study and
sweep objects are the toolkit's errors, never numpy's or Python's. Every
test here failed on the code before these checks.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from toolkit.cli import circle_tracking as circle_cli
from toolkit.cli import sweep as sweep_cli
from toolkit.cli import tune as tune_cli
from toolkit.exceptions import DimensionMismatch, InvalidParameter, ToolkitError
from toolkit.sim import Conditions, Friction, MeasurementNoise, Sinusoid, Step, Sum
from toolkit.sim.differentiators import FilteredDifference, LevantDifferentiator
from toolkit.sim.sensing import Sensing, velocity_estimator
from toolkit.study.experiment import prepare
from toolkit.study.parameters import ParameterError, with_parameters
from toolkit.study.scenario import Observer, paper_scenario, robot_scenario
from toolkit.sweep.spec import Axis, Sample, SweepSpec, spaced

FAST_SWEEP = ("--ctrl", "smc", "--duration", "0.2", "--workers", "0")
FAST_TUNE = (
    "--ctrl", "smc", "--tune", "smc.k2=1:40", "--duration", "0.2",
    "--popsize", "2", "--maxiter", "1", "--workers", "0",
)  # fmt: skip


def run(main, *args):
    """Exit status of ``main(args)`` (argparse's SystemExit included)."""
    try:
        return main([str(a) for a in args])
    except SystemExit as stop:
        return stop.code


def refused(capsys, main, *args) -> str:
    """Run a program that must refuse: exit 2, one ``error:`` line; the line."""
    code = run(main, *args)
    captured = capsys.readouterr()
    assert code == 2, captured
    assert captured.err.count("\n") == 1 and captured.err.startswith("error: "), (
        captured.err
    )
    return captured.err.strip()


# --- item 8: the programs' values ------------------------------------------


class TestEmptyIsNotTheDefault:
    """``--path ''`` was the circle and ``--orientation ''`` free, silently."""

    def test_empty_path(self, capsys):
        line = refused(capsys, circle_cli.main, "--path", "", "--no-viewer")
        assert line.startswith("error: --path: unknown kind ''")

    def test_empty_orientation(self, capsys):
        line = refused(capsys, circle_cli.main, "--orientation", "", "--no-viewer")
        assert line.startswith("error: --orientation must be free, hold, path")

    def test_empty_tracked_frame(self, capsys):
        """--ee-frame '' was the robot's default frame."""
        line = refused(capsys, circle_cli.main, "--ee-frame", "", "--no-viewer")
        assert line == (
            "error: the tracked frame must be a frame name, got '' (use --ee-frame "
            "FRAME)"
        )

    def test_empty_disturbance(self, capsys):
        """--disturbance '' was none; none is spelled none."""
        line = refused(capsys, circle_cli.main, "--disturbance", " ", "--no-viewer")
        assert line.startswith("error: --disturbance is empty; give none, paper, ")


class TestKeysCheckedTogether:
    """A rule between two fields of one object holds whatever the order."""

    @pytest.mark.parametrize(
        "values",
        [
            [("asmc.k_min", 15.0), ("asmc.k_max", 20.0)],
            [("asmc.k_max", 20.0), ("asmc.k_min", 15.0)],
        ],
    )
    def test_a_pair_above_the_defaults(self, values):
        """k_min = 15 alone is above the default k_max = 10: was refused."""
        gains = with_parameters(paper_scenario(), values).gains_for("asmc")
        assert gains.k_min.tolist() == [15.0] and gains.k_max.tolist() == [20.0]

    def test_the_pair_on_the_command_line(self, capsys):
        """Both --set keys are applied, then the gains checked once."""
        code = run(
            circle_cli.main, "--ctrl", "asmc", "--set", "asmc.k_min=15",
            "--set", "asmc.k_max=20", "--duration", "0.02", "--no-viewer",
        )  # fmt: skip
        captured = capsys.readouterr()
        assert code == 0, captured.err

    def test_a_bad_pair_is_still_refused_naming_the_key(self):
        values = [("asmc.k_min", 15.0), ("asmc.k_max", 12.0), ("asmc.k_max", 20.0)]
        assert with_parameters(paper_scenario(), values).gains_for("asmc").k_max == 20
        with pytest.raises(ParameterError) as err:
            with_parameters(paper_scenario(), [("asmc.k_min", 15.0), ("smc.k2", 3.0)])
        assert err.value.key == "asmc.k_min"
        assert err.value.reason.startswith("ASMCGains needs k_min < k_max")

    def test_an_alias_and_its_law_are_one_object(self):
        """The later of ntsmc.* and nftsmc.* wins, as a later --set does."""
        scenario = with_parameters(
            paper_scenario(), [("ntsmc.beta", 3.0), ("nftsmc.beta", 4.0)]
        )
        assert scenario.gains_for("ntsmc").beta.tolist() == [4.0]

    def test_the_circle_then_a_path_placed_like_it(self):
        """path.kind is placed like the circle set before it (in its place)."""
        moved = with_parameters(
            paper_scenario(), [("circle.radius", 0.05), ("path.kind", "lemniscate")]
        )
        assert moved.path.kind == "lemniscate"
        assert (
            moved.path
            == with_parameters(
                with_parameters(paper_scenario(), [("circle.radius", 0.05)]),
                [("path.kind", "lemniscate")],
            ).path
        )


class TestAxesThatChangeNothing:
    """As another law's gain: a key idle at every point of the grid is refused."""

    @pytest.mark.parametrize(
        ("args", "start"),
        [
            (("--grid", "sensing.fd_cutoff=10,20"), "sensing.fd_cutoff changes none"),
            (
                ("--grid", "sensing.levant_lipschitz=100,300", "--set",
                 "sensing.velocity=fd"),
                "sensing.levant_lipschitz changes none",
            ),
            (("--grid", "scenario.seed=1,2"), "scenario.seed changes none"),
            (
                ("--grid", "scenario.noise_v=0.01,0.02", "--set",
                 "sensing.velocity=levant"),
                "scenario.noise_v changes none",
            ),
            (
                ("--sample", "sensing.fd_cutoff=uniform:10:20", "--samples", "2"),
                "sensing.fd_cutoff changes none",
            ),
        ],
    )  # fmt: skip
    def test_refused(self, capsys, tmp_path, args, start):
        line = refused(
            capsys, sweep_cli.main, *FAST_SWEEP, *args, "--out", tmp_path, "--dry-run"
        )
        assert line.startswith(f"error: {start} of the sweep's runs"), line

    @pytest.mark.parametrize(
        "args",
        [
            ("--grid", "sensing.fd_cutoff=10,20", "--set", "sensing.velocity=fd"),
            ("--grid", "sensing.fd_cutoff=10,20", "--grid",
             "sensing.velocity=exact,fd"),
            ("--grid", "scenario.seed=1,2", "--set", "scenario.noise_q=1e-4"),
        ],
    )  # fmt: skip
    def test_taken_where_they_matter(self, capsys, tmp_path, args):
        """Controls (these passed before too): the key matters at some point."""
        code = run(sweep_cli.main, *FAST_SWEEP, *args, "--out", tmp_path, "--dry-run")
        assert code == 0, capsys.readouterr().err


def test_a_grid_of_lemniscates_is_checked_as_one(capsys, tmp_path):
    """path.size was checked alone on the circle (which has none) and refused."""
    code = run(
        sweep_cli.main, *FAST_SWEEP, "--grid", "path.kind=lemniscate",
        "--grid", "path.size=0.05,0.08", "--out", tmp_path, "--dry-run",
    )  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.out.startswith("sweep: 2 runs")


class TestTuningRefusesUpFront:
    """A scenario that cannot run is refused before the first generation."""

    @pytest.mark.parametrize(
        ("value", "reason"),
        [
            ("circle.radius=5", "is out of reach of frame 'end_effector'"),
            ("path.orientation=hold", "needs an arm with at least 6 joints"),
        ],
    )
    def test_refused_before_the_search(self, capsys, value, reason):
        code = run(tune_cli.main, *FAST_TUNE, "--set", value)
        captured = capsys.readouterr()
        assert code == 2, captured
        assert "generation" not in captured.out  # the search never started
        assert captured.err.count("\n") == 1, captured.err
        assert captured.err.startswith("error: the scenario to tune does not run: ")
        assert reason in captured.err

    def test_sample_seed_is_named(self, capsys):
        line = refused(
            capsys, tune_cli.main, *FAST_TUNE, "--sample",
            "scenario.payload=uniform:0:1", "--sample-seed", "-1",
        )  # fmt: skip
        assert line == "error: --sample-seed must be >= 0, got -1"

    def test_sample_seed_without_a_sample(self, capsys):
        """It was ignored: the draws it seeds do not exist."""
        line = refused(capsys, tune_cli.main, *FAST_TUNE, "--sample-seed", "3")
        assert line == "error: --sample-seed needs at least one --sample KEY=DIST"


class TestOneLawOnce:
    """``ntsmc,nftsmc`` is NTSMC twice (nftsmc is its alias)."""

    def test_the_sweep_command(self, capsys, tmp_path):
        line = refused(
            capsys, sweep_cli.main, *FAST_SWEEP[2:], "--ctrl", "ntsmc,nftsmc",
            "--out", tmp_path,
        )  # fmt: skip
        assert line.startswith("error: --ctrl: repeated controller in ntsmc,nftsmc")

    @pytest.mark.parametrize(
        "names", [("ntsmc", "nftsmc"), ("nftsmc+dob", "ntsmc+dob")]
    )
    def test_the_spec(self, names):
        with pytest.raises(InvalidParameter, match="repeated controller"):
            SweepSpec(names)


class TestPackageFolder:
    """A package folder that does not exist was accepted (meshes then missing)."""

    def test_circle_tracking(self, capsys, tmp_path):
        missing = tmp_path / "nonexistent"
        line = refused(capsys, circle_cli.main, "--package-dir", missing, "--no-viewer")
        assert line == (
            f"error: package folder {missing} does not exist; give the folder "
            "that holds the package:// meshes (use --package-dir FOLDER)"
        )

    def test_a_file_is_not_a_folder(self, tmp_path):
        afile = tmp_path / "meshes.txt"
        afile.write_text("")
        with pytest.raises(ToolkitError, match="is not a folder"):
            robot_scenario("planar_2dof", package_dirs=(str(afile),))


class TestSpecFile:
    """``--spec`` is read bounded, as UTF-8 and not too deep, in one line."""

    @pytest.mark.parametrize(
        ("content", "reason"),
        [
            (b'{"controllers": ["smc"], "robot": "\xff"}', "not UTF-8 text"),
            (b"[" * 100_000 + b"]" * 100_000, "nested deeper than 32 levels"),
            (b'{"grid": ' + b"[" * 2000 + b"]" * 2000 + b"}", "nested deeper"),
        ],
    )
    def test_refused(self, capsys, tmp_path, content, reason):
        spec = tmp_path / "spec.json"
        spec.write_bytes(content)
        line = refused(
            capsys, sweep_cli.main, "--spec", spec, "--out", tmp_path / "out"
        )
        assert line.startswith(f"error: --spec {spec}: {reason}"), line

    def test_a_valid_spec_still_reads(self, capsys, tmp_path):
        spec = tmp_path / "spec.json"
        spec.write_text(
            json.dumps({"controllers": ["smc"], "grid": {"smc.k2": [3, 5]}})
        )
        code = run(
            sweep_cli.main, "--spec", spec, "--duration", "0.2", "--out",
            tmp_path / "out", "--dry-run",
        )  # fmt: skip
        assert code == 0, capsys.readouterr().err


BROKEN_TREE = """<?xml version="1.0"?>
<robot name="broken">
  <link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="c"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_urdfdom_lines_do_not_come_before_ours(capfd, tmp_path):
    """urdfdom printed ``Error: ... at line 262 in model.cpp`` on fd 2 first."""
    urdf = tmp_path / "broken.urdf"
    urdf.write_text(BROKEN_TREE)
    assert run(circle_cli.main, "--robot", urdf, "--no-viewer") == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"error: cannot parse URDF {urdf}: ")
    assert (
        "(urdfdom: Failed to build tree: child link [c] of joint [j] not found)" in err
    )
    assert "model.cpp" not in err


# --- item 9: the API at its boundary -----------------------------------------

ESTIMATORS = [
    pytest.param(lambda: LevantDifferentiator(1e-3, 100.0), id="levant"),
    pytest.param(lambda: LevantDifferentiator(1e-3, 100.0, order=1), id="levant1"),
    pytest.param(lambda: FilteredDifference(1e-3, 50.0), id="fd"),
]


@pytest.mark.parametrize("make", ESTIMATORS)
class TestDifferentiators:
    def test_a_nan_sample_is_refused_and_the_state_kept(self, make):
        """It returned NaN, and every estimate after it was NaN."""
        poisoned, clean = make(), make()
        for d in (poisoned, clean):
            d.reset([0.1, -0.2], [0.5, 0.0])
            d.update([0.1005, -0.2])
        for bad in (np.nan, np.inf):
            with pytest.raises(InvalidParameter, match=r"\.update: q must be finite"):
                poisoned.update([bad, -0.2])
        np.testing.assert_array_equal(
            poisoned.update([0.101, -0.2]), clean.update([0.101, -0.2])
        )

    @pytest.mark.parametrize(
        ("q0", "v0", "match"),
        [
            ([np.nan, 0.0], None, r"reset: q0 must be finite"),
            ([0.0, 0.0], [0.0, np.inf], r"reset: v0 must be finite"),
            ([0.0, 0.0], [0.0, 0.0, 0.0], r"reset: v0 has shape \(3,\), q0 \(2,\)"),
            (["a", "b"], None, r"reset: q0 must be numbers"),
        ],
    )
    def test_a_bad_start_is_refused(self, make, q0, v0, match):
        with pytest.raises((InvalidParameter, DimensionMismatch), match=match):
            make().reset(q0, v0)

    def test_junk_dt(self, make):
        with pytest.raises(InvalidParameter, match=r"\.dt must be one period"):
            type(make())((1e-3, 2e-3), 50.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: LevantDifferentiator(1e-3, [100.0, 200.0, 300.0]),
        lambda: FilteredDifference(1e-3, [50.0, 60.0, 70.0]),
    ],
    ids=["levant", "fd"],
)
def test_per_joint_settings_must_fit_the_samples(make):
    """Three per-joint settings for a 2-joint arm: a broadcast error before."""
    with pytest.raises(
        DimensionMismatch, match=r"has shape \(3,\), which does not fit"
    ):
        make().reset([0.0, 0.0])


def test_run_from_logs_needs_axes():
    """No axes gave numpy's ValueError from the projection."""
    from toolkit.study.logs import run_from_logs

    experiment = prepare(
        with_parameters(paper_scenario(), [("scenario.duration", 0.05)])
    )
    ref = experiment.reference
    t = ref.t[:10]
    q, v, tau = ref.q[:10], ref.v[:10], np.zeros((10, 2))
    for axes in ({}, None, {"x": (0.0, 0.0, 0.0)}, {"x": ("a", 0, 0)}):
        with pytest.raises(InvalidParameter, match=r"^axes"):
            run_from_logs(experiment.model, ref, t, q, v, tau, axes)
    with pytest.raises(InvalidParameter, match="^t must be numbers"):
        run_from_logs(experiment.model, ref, ["a"] * 10, q, v, tau, {"x": (1, 0, 0)})


#: Junk that numpy or Python refused with its own error, per object and field.
JUNK = [
    ("Sinusoid.amplitude", lambda: Sinusoid("abc", 1.0)),
    ("Sinusoid.frequency", lambda: Sinusoid(1.0, {"a": 1})),
    ("Sinusoid.amplitude", lambda: Sinusoid([[0, 0], [0]], 1.0)),  # ragged
    ("Step.time", lambda: Step(None, 1.0)),
    ("Step.time", lambda: Step("1", 1.0)),
    ("Step.value", lambda: Step(1.0, "abc")),
    ("Sum", lambda: Sum(1.0)),
    ("Sum", lambda: Sum(("paper",))),
    ("Friction.viscous", lambda: Friction("abc", 0.0)),
    ("Friction.coulomb", lambda: Friction(0.0, {"a": 1})),
    ("MeasurementNoise.std_q", lambda: MeasurementNoise(None, 0.0)),
    ("MeasurementNoise.seed", lambda: MeasurementNoise(0.0, 0.0, "abc")),
    ("Conditions.torque_limit", lambda: Conditions(torque_limit="abc")),
    ("Conditions.torque_limit", lambda: Conditions(torque_limit=[[1, 2], [3, 4]])),
    ("Conditions.torque_limit", lambda: Conditions(torque_limit=None)),
    ("velocity_estimator.settings", lambda: velocity_estimator((), 1e-3, 2)),
    ("velocity_estimator.settings", lambda: velocity_estimator("fd", 1e-3, 2)),
    ("velocity_estimator.nv", lambda: velocity_estimator([Sensing("fd")], 1e-3, -1)),
    ("velocity_estimator.dt", lambda: velocity_estimator([Sensing("fd")], [1, 2], 2)),
    ("spaced.start", lambda: spaced(None, 1.0, 3)),
    ("spaced.count", lambda: spaced(0.0, 1.0, "3")),
    ("Axis.key", lambda: Axis(["smc.k2"], (1.0,))),
    ("Axis.values", lambda: Axis("smc.k2", 5.0)),
    ("Sample.distribution", lambda: Sample("smc.k2", ["uniform"], 0, 1)),
    ("Sample.a", lambda: Sample("smc.k2", "uniform", "0", 1)),
    ("SweepSpec.controllers", lambda: SweepSpec(None)),
    ("SweepSpec.controllers", lambda: SweepSpec((1, 2))),
    ("SweepSpec.axes", lambda: SweepSpec(axes=("smc.k2",))),
    ("SweepSpec.fixed", lambda: SweepSpec(fixed="abc")),
    ("SweepSpec.fixed", lambda: SweepSpec(fixed=(1, 2))),
    ("SweepSpec.distributions", lambda: SweepSpec(distributions=None)),
    ("SweepSpec.lock", lambda: SweepSpec(lock=0)),
    ("SweepSpec.package_dirs", lambda: SweepSpec(package_dirs=None)),
    ("Observer.gain", lambda: Observer("abc")),
    ("Scenario.gains", lambda: dataclasses.replace(paper_scenario(), gains=None)),
    ("with_parameters.values", lambda: with_parameters(paper_scenario(), 3.0)),
    ("with_parameters.values", lambda: with_parameters(paper_scenario(), "abc")),
    ("with_parameters.scenario", lambda: with_parameters(None, {"smc.k2": 3.0})),
    ("prepare.scenario", lambda: prepare("planar_2dof")),
    ("prepare.runs", lambda: prepare(paper_scenario(), None)),
    ("robot_scenario.robot", lambda: robot_scenario(None)),
    ("robot_scenario.robot", lambda: robot_scenario(3)),
    ("robot_scenario.lock", lambda: robot_scenario("planar_2dof", None, 1)),
    (
        "robot_scenario.package_dirs",
        lambda: robot_scenario("planar_2dof", None, None, 0),
    ),
]


@pytest.mark.parametrize(
    ("where", "make"), JUNK, ids=[f"{w}-{i}" for i, (w, _) in enumerate(JUNK)]
)
def test_junk_is_the_toolkits_error(where, make):
    """TypeError, ValueError, AttributeError or KeyError before; now one line."""
    with pytest.raises(ToolkitError) as err:
        make()
    assert "\n" not in str(err.value)


# --- item 11: fuzzing these values ------------------------------------------

FAST = settings(
    max_examples=40,
    deadline=None,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

#: What a caller may hand a field: numbers of any shape, text, None, booleans.
HOSTILE = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=4),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-5, 5),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.lists(st.integers(-2, 2), min_size=1, max_size=2), max_size=2),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
)

#: Each object and field of JUNK, taking one hostile value.
FIELDS = {
    "Sinusoid.amplitude": lambda x: Sinusoid(x, 1.0),
    "Step.time": lambda x: Step(x, 1.0),
    "Step.value": lambda x: Step(0.1, x),
    "Sum.parts": lambda x: Sum(x),
    "Friction.viscous": lambda x: Friction(x, 0.0),
    "MeasurementNoise.std_q": lambda x: MeasurementNoise(x, 0.0),
    "MeasurementNoise.seed": lambda x: MeasurementNoise(0.0, 0.0, x),
    "Conditions.torque_limit": lambda x: Conditions(torque_limit=x),
    "Sensing.levant_lipschitz": lambda x: Sensing("levant", levant_lipschitz=x),
    "velocity_estimator.nv": lambda x: velocity_estimator([Sensing("fd")], 1e-3, x),
    "LevantDifferentiator.dt": lambda x: LevantDifferentiator(x, 100.0),
    "LevantDifferentiator.reset": lambda x: LevantDifferentiator(1e-3, 1.0).reset(x),
    "FilteredDifference.cutoff": lambda x: FilteredDifference(1e-3, x),
    "spaced.count": lambda x: spaced(0.0, 1.0, x),
    "Axis.values": lambda x: Axis("smc.k2", x),
    "Sample.b": lambda x: Sample("smc.k2", "uniform", 0.0, x),
    "SweepSpec.controllers": lambda x: SweepSpec(x),
    "SweepSpec.fixed": lambda x: SweepSpec(fixed=x),
    "SweepSpec.lock": lambda x: SweepSpec(lock=x),
    "robot_scenario.robot": lambda x: robot_scenario(x),
}


@FAST
@given(field=st.sampled_from(sorted(FIELDS)), value=HOSTILE)
def test_fuzz_fields_answer_or_refuse_in_one_line(field, value):
    """Any value: the object, or the toolkit's one-line error, never numpy's."""
    try:
        FIELDS[field](value)
    except ToolkitError as err:
        assert "\n" not in str(err)


@FAST
@given(
    samples=st.lists(
        st.lists(
            st.floats(-1.0, 1.0) | st.sampled_from([np.nan, np.inf, -np.inf]),
            min_size=2,
            max_size=2,
        ),
        min_size=1,
        max_size=30,
    ),
    levant=st.booleans(),
)
def test_fuzz_a_bad_sample_never_poisons_the_estimate(samples, levant):
    """Refused samples leave the state as if they had never come."""

    def make():
        return (
            LevantDifferentiator(1e-3, 100.0)
            if levant
            else FilteredDifference(1e-3, 50.0)
        )

    fed, clean = make(), make()
    fed.reset([0.0, 0.0])
    clean.reset([0.0, 0.0])
    for q in samples:
        if np.isfinite(q).all():
            np.testing.assert_array_equal(fed.update(q), clean.update(q))
        else:
            with pytest.raises(InvalidParameter, match="q must be finite"):
                fed.update(q)


#: Valid --set assignments of distinct keys; k_min = 15 is valid only beside
#: k_max = 20 (the default k_max is 10).
ASSIGNMENTS = (
    "asmc.k_min=15",
    "asmc.k_max=20",
    "smc.k2=3",
    "circle.radius=0.05",
    "scenario.duration=0.5",
    "sensing.velocity=fd",
    "sensing.fd_cutoff=20",
    "scenario.noise_q=1e-4",
)


@FAST
@given(order=st.permutations(ASSIGNMENTS))
def test_fuzz_set_order_does_not_matter(order):
    """Distinct keys: any order gives the same scenario (and none is refused)."""
    from toolkit.cli.parsing import apply_overrides
    from toolkit.values import values_equal

    expected = apply_overrides(paper_scenario(), ASSIGNMENTS)
    assert values_equal(apply_overrides(paper_scenario(), order), expected)
