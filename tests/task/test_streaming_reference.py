"""The streaming reference against the precomputed one (track_circle)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from toolkit.exceptions import InvalidParameter, UnreachableTarget
from toolkit.robot import PinocchioModel, load_robot
from toolkit.robot.planar_arm import planar_arm_urdf_string
from toolkit.study import paper_scenario, robot_scenario
from toolkit.task import Circle, track_circle
from toolkit.task.ik.stream import StreamingReference, StreamingSettings

#: Stated tolerances on the reference's 1 ms grid, knots every 10 ms (default).
REDUNDANT_TOL = {"q": 1e-8, "v": 1e-8, "a": 2e-6}  # rad, rad/s, rad/s^2
EXACT_TOL = {"q": 1e-12, "v": 1e-9, "a": 1e-7}
GRID = np.arange(1001) * 1e-3  # 1 s at 1 kHz


def arm(name):
    scenario = paper_scenario() if name == "planar_2dof" else robot_scenario(name)
    model = load_robot(scenario.robot)
    q_init = np.array(scenario.start.posture or scenario.start.q0, dtype=float)
    return model, scenario.robot.frame, scenario.path, q_init


def streamed(stream, times):
    values = [stream.at(float(t)) for t in times]
    return tuple(np.array([v[i] for v in values]) for i in range(3))


class Lissajous:
    """A path that is not a circle: the three methods, arrays of times."""

    def __init__(self, center):
        self.center = np.asarray(center, dtype=float)
        self.amplitude = np.array([0.05, 0.04, 0.03])
        self.omega = np.array([0.6, 1.1, 0.8])

    def _angle(self, t):
        return np.asarray(t, dtype=float)[..., None] * self.omega

    def position(self, t):
        return self.center + self.amplitude * np.sin(self._angle(t))

    def velocity(self, t):
        return self.amplitude * self.omega * np.cos(self._angle(t))

    def acceleration(self, t):
        return -self.amplitude * self.omega**2 * np.sin(self._angle(t))


class TestAccuracy:
    @pytest.mark.parametrize("name", ["panda", "ur5"])
    def test_redundant_arm_matches_track_circle(self, name):
        """On the 1 ms grid, q, q̇, q̈ agree with track_circle within REDUNDANT_TOL."""
        model, frame, circle, q_init = arm(name)
        reference = track_circle(model, frame, circle, GRID, q_init)
        q, v, a = streamed(StreamingReference(model, frame, circle, q_init), GRID)
        assert np.abs(q - reference.q).max() < REDUNDANT_TOL["q"]
        assert np.abs(v - reference.v).max() < REDUNDANT_TOL["v"]
        assert np.abs(a - reference.a).max() < REDUNDANT_TOL["a"]

    def test_planar_arm_matches_track_circle(self):
        """The exact-IK mode agrees with track_circle within EXACT_TOL."""
        model, frame, circle, q_init = arm("planar_2dof")
        reference = track_circle(model, frame, circle, GRID, q_init)
        stream = StreamingReference(model, frame, circle, q_init)
        assert not stream.redundant
        q, v, a = streamed(stream, GRID)
        assert np.abs(q - reference.q).max() < EXACT_TOL["q"]
        assert np.abs(v - reference.v).max() < EXACT_TOL["v"]
        assert np.abs(a - reference.a).max() < EXACT_TOL["a"]

    def test_any_path_with_the_three_methods(self):
        """A Lissajous path streams as track_circle computes it."""
        model, frame, circle, q_init = arm("panda")
        path = Lissajous(circle.center)
        times = GRID[:400]
        reference = track_circle(model, frame, path, times, q_init)
        q, v, a = streamed(StreamingReference(model, frame, path, q_init), times)
        assert np.abs(q - reference.q).max() < REDUNDANT_TOL["q"]
        assert np.abs(v - reference.v).max() < REDUNDANT_TOL["v"]
        assert np.abs(a - reference.a).max() < REDUNDANT_TOL["a"]

    def test_redundant_planar_arm(self, tmp_path):
        """A 3-link planar arm (task rank 2 < nv = 3) matches track_circle too."""
        urdf = tmp_path / "arm3.urdf"
        urdf.write_text(
            planar_arm_urdf_string(
                lengths=[0.2, 0.3, 0.1], masses=[1, 2, 3], name="arm3"
            )
        )
        model = PinocchioModel.from_urdf(urdf)
        q_init = np.array([0.6, -0.8, -0.5])
        start = model.frame_position(q_init, "end_effector")
        circle = Circle(center=start - [0.05, 0.0, 0.0], radius=0.05)
        reference = track_circle(model, "end_effector", circle, GRID, q_init)
        stream = StreamingReference(model, "end_effector", circle, q_init)
        assert stream.rank == 2 and stream.redundant
        q, v, a = streamed(stream, GRID)
        assert np.abs(q - reference.q).max() < REDUNDANT_TOL["q"]
        assert np.abs(v - reference.v).max() < REDUNDANT_TOL["v"]
        assert np.abs(a - reference.a).max() < REDUNDANT_TOL["a"]

    def test_derivatives_between_knots(self):
        """Off the grid, q̇ and q̈ are the derivatives of the streamed q."""
        model, frame, circle, q_init = arm("panda")
        stream = StreamingReference(model, frame, circle, q_init)
        times = 0.1003 + np.array([-1e-5, 0.0, 1e-5])
        q, v, a = streamed(stream, times)
        np.testing.assert_allclose(v[1], (q[2] - q[0]) / 2e-5, atol=1e-8)
        np.testing.assert_allclose(a[1], (v[2] - v[0]) / 2e-5, atol=1e-6)

    def test_knot_accelerations_are_fourth_order(self):
        """At the knots (every 10 ms) q̈ is within 1e-8 rad/s² of track_circle.

        Between knots the quintic's interpolation error dominates (REDUNDANT_TOL);
        the knots' own q̈ (fourth-order differences, one-sided at knot 1) are
        two orders better, where the central second-order difference was
        about 1e-6 rad/s².
        """
        model, frame, circle, q_init = arm("panda")
        times = np.arange(101) * 0.01
        reference = track_circle(model, frame, circle, GRID, q_init)
        _, _, a = streamed(StreamingReference(model, frame, circle, q_init), times)
        assert np.abs(a - reference.a[::10]).max() < 1e-8

    def test_one_unit_of_work_a_call(self):
        """At 1 kHz and H = 10 ms, every call does one unit once the first knots
        (computed by the constructor) are behind it."""
        model, frame, circle, q_init = arm("panda")
        stream = StreamingReference(model, frame, circle, q_init)
        done = []
        for t in GRID[:500]:
            stream.at(float(t))
            done.append(stream.work_done)
        assert set(np.diff(done[30:]).tolist()) == {1}  # after the first knots

    def test_closed_loop_metrics_match_the_precomputed_reference(self):
        """The Panda's 10 s PPSMC and SMC runs on the streamed samples give the
        precomputed reference's RMSE and chattering index to 1e-7 relative
        (measured: 2.2e-9 and 7e-9)."""
        import dataclasses

        import toolkit
        from toolkit.study import make_controller, prepare

        scenario = robot_scenario("panda")
        experiment = prepare(scenario)
        reference = experiment.reference
        model, frame, circle, q_init = arm("panda")
        q, v, a = streamed(
            StreamingReference(experiment.model, frame, circle, q_init), reference.t
        )
        streamed_experiment = dataclasses.replace(
            experiment, reference=dataclasses.replace(reference, q=q, v=v, a=a)
        )
        for law in ("ppsmc", "smc"):
            runs = [
                toolkit.run(e, make_controller(e, law)).metrics
                for e in (experiment, streamed_experiment)
            ]
            for field in ("rmse", "chattering_index"):
                ours, theirs = (getattr(m, field) for m in runs)
                for key in theirs:
                    assert ours[key] == pytest.approx(theirs[key], rel=1e-7)

    def test_frame_follows_the_path(self):
        """FK of the streamed q at irregular times is on the circle to 1e-9 m."""
        model, frame, circle, q_init = arm("ur5")
        stream = StreamingReference(model, frame, circle, q_init)
        for t in (0.0, 0.0137, 0.2501, 0.9999):
            q = stream.at(t)[0]
            np.testing.assert_allclose(
                model.frame_position(q, frame), circle.position(t), atol=1e-9
            )

    def test_a_stalled_loop_catches_up(self):
        """A jump of 0.3 s forward gives the same sample as a call at every ms."""
        model, frame, circle, q_init = arm("panda")
        jumped = StreamingReference(model, frame, circle, q_init)
        jumped.at(0.0)
        steady = StreamingReference(model, frame, circle, q_init)
        streamed(steady, GRID[:301])
        for x, y in zip(jumped.at(0.3), steady.at(0.3)):
            np.testing.assert_array_equal(x, y)


class TestRefusals:
    @pytest.mark.parametrize(
        "field,value",
        [
            ("knot_step", 0.0),
            ("knot_step", float("nan")),
            ("singular_tol", -1.0),
            ("task_gain", -1.0),
            ("posture_gain", float("inf")),
        ],
    )
    def test_bad_setting(self, field, value):
        """A setting out of range is refused naming the field."""
        with pytest.raises(InvalidParameter, match=f"StreamingSettings.{field} "):
            StreamingSettings(**{field: value})

    @pytest.mark.parametrize("field,value", [("lead", 1), ("chunk", 0), ("lead", 2.5)])
    def test_bad_count(self, field, value):
        """lead and chunk are integers of the stated least value."""
        with pytest.raises(InvalidParameter, match=f"StreamingSettings.{field} "):
            StreamingSettings(**{field: value})

    def test_wrong_shape(self):
        """q_init of the wrong size is a DimensionMismatch."""
        model, frame, circle, _ = arm("planar_2dof")
        with pytest.raises(InvalidParameter, match=r"q_init must have shape \(2,\)"):
            StreamingReference(model, frame, circle, [0.1, 0.2, 0.3])

    def test_nan_q_init(self):
        """A NaN q_init is refused in one line, not a LinAlgError."""
        model, frame, circle, _ = arm("planar_2dof")
        with pytest.raises(InvalidParameter, match="q_init must be finite"):
            StreamingReference(model, frame, circle, [float("nan"), 0.2])

    def test_far_ahead_is_refused_at_once(self):
        """at(1e6) is refused (it would compute 1e8 knots), within a second."""
        model, frame, circle, q_init = arm("ur5")
        stream = StreamingReference(model, frame, circle, q_init)
        start = time.perf_counter()
        with pytest.raises(InvalidParameter, match="a call computes at most 10000"):
            stream.at(1e6)
        assert time.perf_counter() - start < 1.0
        stream.at(1.0)  # still usable, in order

    def test_going_back_too_far(self):
        """A time before the kept knots is refused; one inside them is served."""
        model, frame, circle, q_init = arm("planar_2dof")
        stream = StreamingReference(model, frame, circle, q_init)
        stream.at(0.5)
        stream.at(0.4985)
        with pytest.raises(InvalidParameter, match="ask for times in order"):
            stream.at(0.1)

    @pytest.mark.parametrize("t", [-1e-3, float("nan"), float("inf")])
    def test_bad_time(self, t):
        """Negative or non-finite times are refused."""
        model, frame, circle, q_init = arm("planar_2dof")
        stream = StreamingReference(model, frame, circle, q_init)
        with pytest.raises(InvalidParameter, match="finite time >= 0"):
            stream.at(t)

    def test_out_of_reach(self):
        """A path out of reach fails at once, naming the time."""
        model, frame, _, q_init = arm("planar_2dof")
        far = Circle(center=(0.45, 0.0, 0.0), radius=0.2)
        with pytest.raises(UnreachableTarget, match=r"reference at t = 0.000 s"):
            StreamingReference(model, frame, far, q_init)


# Gap of the issue #26 mutation run (docs/testing.md): no streamed reference
# met a singularity, so the exact mode's check of the smallest singular value
# (which value, the strict bound, the Jacobian it is given) went untested.


def test_exact_mode_stops_at_the_singularity():
    """A line to full stretch of the planar arm fails at a knot, naming it."""
    from toolkit.task import Line

    model, frame, _, q_init = arm("planar_2dof")
    line = Line(model.frame_position(q_init, frame), [0.6, 0.0, 0.0], 1.0)
    with pytest.raises(UnreachableTarget) as info:
        stream = StreamingReference(model, frame, line, q_init)
        assert not stream.redundant
        for t in np.arange(0.0, 1.001, 0.01):
            stream.at(float(t))
    message = str(info.value)
    assert message.startswith("reference at t = ")
    assert "kinematic singularity of frame" in message


def test_redundant_mode_uses_its_own_gains():
    """Non-default gains stream as track_circle computes them with those gains
    (the defaults hid a shuffled settings object: with e = 0 on the path the
    task gain hardly acts, and the posture gain was the default anyway)."""
    model, frame, circle, q_init = arm("ur5")
    grid = GRID[:501]
    gains = {"task_gain": 20.0, "posture_gain": 5.0}
    reference = track_circle(model, frame, circle, grid, q_init, **gains)
    settings = StreamingSettings(**gains)
    q, v, a = streamed(StreamingReference(model, frame, circle, q_init, settings), grid)
    assert np.abs(q - reference.q).max() < REDUNDANT_TOL["q"]
    assert np.abs(v - reference.v).max() < REDUNDANT_TOL["v"]
    assert np.abs(a - reference.a).max() < REDUNDANT_TOL["a"]
    default = track_circle(model, frame, circle, grid, q_init)
    assert np.abs(default.q - reference.q).max() > 1e-6  # the gains matter here


@pytest.mark.parametrize(
    ("q_init", "lower", "upper"),
    [([0.6, -1.2], "-1.25", "-1.15"), ([-0.6, 1.2], "1.15", "1.25")],
    ids=["lower", "upper"],
)
def test_a_knot_outside_the_joint_limits_is_refused(tmp_path, q_init, lower, upper):
    """A joint range narrower than the circle needs stops the stream at the
    first knot past it (below the lower limit, or above the upper one), naming
    the time, the joint and its limits (no streamed path met a limit before)."""
    text = planar_arm_urdf_string(lengths=[0.3, 0.3], masses=[1, 1], name="tight")
    head, joint2 = text.split('<joint name="joint2"')
    joint2 = joint2.replace(
        'lower="-3.141592653589793" upper="3.141592653589793"',
        f'lower="{lower}" upper="{upper}"',
        1,
    )
    assert f'lower="{lower}"' in joint2
    urdf = tmp_path / "tight.urdf"
    urdf.write_text(head + '<joint name="joint2"' + joint2)
    model = PinocchioModel.from_urdf(urdf)
    q_init = np.array(q_init)
    start = model.frame_position(q_init, "end_effector")
    circle = Circle(center=start - [0.05, 0.0, 0.0], radius=0.05)
    with pytest.raises(UnreachableTarget) as info:
        stream = StreamingReference(model, "end_effector", circle, q_init)
        for t in GRID[::10]:
            stream.at(float(t))
    message = str(info.value)
    assert message.startswith("reference at t = ")
    assert "joint joint2 reaches" in message
    limits = f"[{float(lower):+.3f}, {float(upper):+.3f}]"
    assert f"outside its limits {limits}" in message


def test_the_quintic_meets_the_next_knot():
    """Just before a knot q is the knot's q (the quintic's ends are exact).

    At the default 10 ms knots the s⁵ term of the quintic is about H⁵q⁽⁵⁾/120,
    below every tolerance above; at 0.1 s knots dropping it shows here."""
    model, frame, circle, q_init = arm("planar_2dof")
    stream = StreamingReference(
        model, frame, circle, q_init, StreamingSettings(knot_step=0.1)
    )
    for k in range(1, 6):
        t = 0.1 * k
        before, at = stream.at(t - 1e-9)[0], stream.at(t)[0]
        assert np.abs(before - at).max() < 1e-8


@pytest.mark.parametrize("field", ["task_gain", "posture_gain"])
def test_a_zero_gain_is_refused_up_front(field):
    """0 was accepted here, then refused by the redundant mode's PathIKSettings
    (a setting the user never gave); now refused at once, naming the field."""
    with pytest.raises(InvalidParameter, match=f"StreamingSettings.{field} .* > 0"):
        StreamingSettings(**{field: 0.0})


def test_the_least_counts_are_accepted():
    settings = StreamingSettings(lead=3, chunk=1)
    assert (settings.lead, settings.chunk) == (3, 1)
    for field, value in (("lead", 2), ("chunk", True)):
        with pytest.raises(InvalidParameter, match=f"StreamingSettings.{field} "):
            StreamingSettings(**{field: value})


def test_the_first_call_may_be_past_the_first_interval():
    """A stream first asked at t in [H, 2H) gives what one asked at 0 first does."""
    model, frame, circle, q_init = arm("planar_2dof")
    fresh = StreamingReference(model, frame, circle, q_init).at(0.015)
    warm = StreamingReference(model, frame, circle, q_init)
    warm.at(0.0)
    for got, want in zip(fresh, warm.at(0.015)):
        np.testing.assert_array_equal(got, want)
