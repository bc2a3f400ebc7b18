"""The formulas of sweeps, tuning and metrics, pinned as properties (issue #19).

Each property is one an injected bug got past before: Monte Carlo streams,
run ids of coinciding draws, the tuning objective's chattering term and its
tie-break for unsettled runs, the robust quantile's method, grid values of
a non-terminating LO:HI:N, parameter columns of mixed text/number axes,
bound violations of several joints at once, and metrics of a loop logged
off the reference grid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from toolkit.exceptions import DimensionMismatch, InvalidParameter
from toolkit.study.experiment import prepare
from toolkit.study.logs import run_from_logs
from toolkit.study.metrics import tracking_metrics
from toolkit.study.parameters import with_parameters
from toolkit.study.scenario import paper_scenario
from toolkit.sweep.results import EE_RMSE, _shown, numeric_keys
from toolkit.sweep.spec import Axis, Sample, SweepSpec, spaced
from toolkit.sweep.tuning import (
    PENALTY,
    TORQUE_TOLERANCE,
    Bound,
    TuningSpec,
    aggregate,
    objective,
    run_cost,
    violation,
)

FAST = settings(max_examples=60, deadline=None)


# --- Monte Carlo streams ----------------------------------------------------


@FAST
@given(
    seeds=st.lists(st.integers(0, 2**32 - 1), min_size=2, max_size=4, unique=True),
    count=st.integers(1, 6),
)
def test_streams_of_different_seeds_and_draws_never_coincide(seeds, count):
    """Every (seed, draw index) pair gives its own value (no shared stream)."""
    sample = Sample("scenario.payload", "uniform", 0.0, 1.0)
    values = [sample.draw(s, i) for s in seeds for i in range(count)]
    assert len(set(values)) == len(values)


def test_a_draw_depends_on_its_key_not_on_the_others():
    a = Sample("scenario.payload", "uniform", 0.0, 1.0)
    b = Sample("circle.radius", "uniform", 0.0, 1.0)
    assert a.draw(3, 0) != b.draw(3, 0)  # the key is in the stream's seed
    alone = SweepSpec(("smc",), distributions=(a,), samples=3, seed=3)
    both = SweepSpec(("smc",), distributions=(b, a), samples=3, seed=3)
    payload = [dict(d)["scenario.payload"] for d in alone.draws("smc")]
    assert payload == [dict(d)["scenario.payload"] for d in both.draws("smc")]


@FAST
@given(seed=st.integers(0, 10**6), a=st.floats(-5, 5), width=st.floats(0.1, 5))
def test_draws_lie_in_their_support(seed, a, width):
    uniform = Sample("scenario.payload", "uniform", a, a + width)
    x = uniform.draw(seed, 0)
    assert a <= x <= a + width
    log = Sample("circle.radius", "loguniform", 0.01, 0.01 + width)
    assert 0.01 <= log.draw(seed, 1) <= 0.01 + width * (1 + 1e-12)


# --- run ids ----------------------------------------------------------------


def test_run_ids_differ_when_drawn_values_coincide():
    """An integer key drawn from {0, 1}: values repeat, ids do not (draw index)."""
    spec = SweepSpec(
        ("smc",),
        distributions=(Sample("scenario.seed", "uniform", 0, 1),),
        samples=12,
        seed=5,
    )
    runs = spec.runs()
    values = [r.values for r in runs]
    assert len(set(values)) < len(values)  # draws coincide
    assert len({r.run_id for r in runs}) == len(runs) == 12
    assert [r.sample for r in runs] == list(range(12))


def test_run_ids_are_stable_and_depend_on_every_value():
    spec = SweepSpec(("smc", "ppsmc"), axes=(Axis("circle.radius", (0.05, 0.08)),))
    ids = [r.run_id for r in spec.runs()]
    assert ids == [r.run_id for r in spec.runs()]
    assert len(set(ids)) == 4
    assert spec.run_id("smc", (("circle.radius", 0.05),)) == ids[0]
    assert spec.run_id("smc", (("circle.radius", 0.05),), sample=0) != ids[0]


# --- the tuning objective -----------------------------------------------------


def _row(**values):
    row = {
        EE_RMSE: 0.01,
        "settling_time_s": 0.5,
        "chattering_index.q1": 10.0,
        "chattering_index.q2": 30.0,
    }
    row.update(values)
    return row


@FAST
@given(
    weight=st.floats(0, 100),
    c1=st.floats(0, 1e4),
    c2=st.floats(0, 1e4),
    value=st.floats(0, 10),
)
def test_the_chattering_term_is_weight_times_the_mean_over_joints(
    weight, c1, c2, value
):
    row = _row(**{EE_RMSE: value, "chattering_index.q1": c1, "chattering_index.q2": c2})
    expected = value + weight * (c1 + c2) / 2
    assert objective(row, EE_RMSE, weight, 3.0, nv=2) == pytest.approx(expected)
    assert objective(row, EE_RMSE, weight, 3.0) == pytest.approx(expected)  # nv=2
    assert objective(row, EE_RMSE, 0.0, 3.0) == value  # no weight: the metric


@FAST
@given(
    duration=st.floats(0.1, 100),
    rmse_a=st.floats(0, 1),
    rmse_b=st.floats(0, 1),
    settled=st.floats(0, 0.1),
)
def test_unsettled_runs_cost_the_duration_plus_their_rmse(
    duration, rmse_a, rmse_b, settled
):
    """Unsettled: T + rmse.ee (ordered by rmse, after every settled run)."""
    a = _row(settling_time_s=None, **{EE_RMSE: rmse_a})
    b = _row(settling_time_s=None, **{EE_RMSE: rmse_b})
    cost_a = objective(a, "settling_time_s", 0.0, duration)
    cost_b = objective(b, "settling_time_s", 0.0, duration)
    assert cost_a == duration + rmse_a
    if rmse_a < rmse_b:  # ordered by rmse (ties where T absorbs the difference)
        assert cost_a <= cost_b
    early = _row(settling_time_s=settled * duration)
    assert objective(early, "settling_time_s", 0.0, duration) < cost_a or (
        rmse_a == 0 and settled == 0.1
    )


def test_a_missing_metric_costs_twice_the_penalty():
    assert objective(_row(**{"rmse.x": None}), "rmse.x", 0.0, 1.0) == 2 * PENALTY


# --- the robust quantile --------------------------------------------------------


@FAST
@given(
    costs=st.lists(st.floats(0, 1e7), min_size=1, max_size=20),
    q=st.floats(0.01, 1.0),
)
def test_the_quantile_is_the_inverted_cdf_a_real_condition(costs, q):
    """Q-quantile = the ceil(Q n)-th smallest cost: one of the conditions' own."""
    value = aggregate(np.array(costs), q)
    ranked = sorted(costs)
    k = max(math.ceil(q * len(costs) - 1e-12), 1)
    assert value == ranked[k - 1]
    assert aggregate(np.array(costs), None) == max(costs)
    assert aggregate(np.array(costs), 1.0) == max(costs)


# --- grid values ---------------------------------------------------------------


@FAST
@given(
    start=st.floats(-1e3, 1e3),
    span=st.floats(1e-3, 1e3),
    count=st.integers(2, 50),
)
def test_spaced_values_keep_exact_endpoints_and_count(start, span, count):
    """LO:HI:N of any bounds (0:1:3 does not terminate): N values, ends exact."""
    stop = start + span
    values = spaced(start, stop, count)
    assert len(values) == count
    assert values[0] == start and values[-1] == stop
    assert all(a < b for a, b in zip(values, values[1:])) or span < 1e-9
    steps = np.diff(values)
    assert np.allclose(steps, span / (count - 1), rtol=1e-9, atol=1e-9 * abs(stop))


def test_spaced_rounds_interior_points_only():
    assert spaced(0, 1, 3) == (0.0, 0.5, 1.0)
    assert spaced(1, 100, 3, log=True) == (1.0, 10.0, 100.0)
    third = spaced(0.0, 1.0, 4)
    assert third[1] == 0.333333333333 and third[-1] == 1.0
    odd = 0.12345678901234567
    assert spaced(odd, 1.0, 3)[0] == odd  # 12-digit rounding left the ends alone


# --- parameter columns ----------------------------------------------------------


def test_a_vector_axis_shows_as_numbers_only_when_every_value_has_one_element():
    scalar = SweepSpec(("smc",), axes=(Axis("smc.k2", (5.0, 8.0)),))
    mixed = SweepSpec(("smc",), axes=(Axis("smc.k2", (5.0, (6.0, 9.0))),))
    text = SweepSpec(("smc",), axes=(Axis("scenario.disturbance", (None,)),))
    assert numeric_keys(scalar) == {"smc.k2"}
    assert numeric_keys(mixed) == frozenset()
    assert numeric_keys(text) == frozenset()
    assert _shown([5.0], True) == 5.0
    assert _shown([5.0], False) == "5"
    assert _shown([6.0, 9.0], False) == "6,9"
    assert _shown(0.1 + 0.2, False) == 0.1 + 0.2  # numbers pass unchanged


# --- metrics ------------------------------------------------------------------


@FAST
@given(data=st.data(), count=st.integers(2, 30), nv=st.integers(1, 4))
def test_bound_violations_count_every_joint_out_at_every_instant(data, count, nv):
    """Samples (instant, joint) with |e| >= bound: several joints at once count each."""
    e = np.array(
        data.draw(st.lists(st.floats(-1, 1), min_size=count * nv, max_size=count * nv))
    ).reshape(count, nv)
    bound = np.full((count, nv), 0.5)
    t = np.linspace(0.0, 1.0, count)
    torque = np.zeros((count, nv))
    m = tracking_metrics(t, np.zeros((count, 1)), ["x"], e, torque, bound)
    assert m.bound_violations == int(np.sum(np.abs(e) >= 0.5))
    all_out = tracking_metrics(
        t, np.zeros((count, 1)), ["x"], np.ones((count, nv)), np.zeros((count, nv)),
        bound,
    )  # fmt: skip
    assert all_out.bound_violations == count * nv


@pytest.fixture(scope="module")
def experiment():
    return prepare(with_parameters(paper_scenario(), [("scenario.duration", 0.5)]))


def test_metrics_of_a_loop_logged_off_the_reference_grid(experiment):
    """Logs between reference samples: errors against the interpolated reference."""
    ref = experiment.reference
    dt = float(ref.t[1] - ref.t[0])
    t = np.arange(0.3, 170.3) * dt  # every time half-way between samples
    q_d = np.array([ref.at(tk)[0] for tk in t])
    v_d = np.array([ref.at(tk)[1] for tk in t])
    tau = np.zeros_like(v_d)
    axes = experiment.scenario.axes
    on = run_from_logs(experiment.model, ref, t, q_d, v_d, tau, axes)
    assert on.metrics.rmse["q1"] == on.metrics.rmse["q2"] == 0.0
    # the Cartesian reference is interpolated on its own (position_at), not as
    # FK of the interpolated q_d: between samples they differ by < 1e-8 m
    assert max(on.metrics.rmse["x"], on.metrics.rmse["y"]) < 1e-8
    offset = np.array([0.01, -0.02])
    off = run_from_logs(experiment.model, ref, t, q_d + offset, v_d, tau, axes)
    assert off.metrics.rmse["q1"] == pytest.approx(0.01, rel=1e-12)
    assert off.metrics.rmse["q2"] == pytest.approx(0.02, rel=1e-12)
    assert off.metrics.max_error["q2"] == pytest.approx(0.02, rel=1e-12)
    assert off.result.t[0] == t[0] and off.result.duration == pytest.approx(t[-1])
    ramp = np.outer(t - t[0], [1.0, 2.0])  # tau rising 1 and 2 N m/s
    chat = run_from_logs(experiment.model, ref, t, q_d, v_d, ramp, axes)
    assert chat.metrics.chattering_index["q1"] == pytest.approx(1.0, rel=1e-9)
    assert chat.metrics.chattering_index["q2"] == pytest.approx(2.0, rel=1e-9)


# --- penalties ------------------------------------------------------------------


@FAST
@given(at=st.floats(0, 10), duration=st.floats(0.1, 5))
def test_a_divergence_costs_100_to_200_by_how_early(at, duration):
    """v = 100 + 100 (1 - min(t_d / T, 1)): 200 at t = 0, 100 at or after T."""
    v = violation({"status": "diverged", "diverged_at_s": at}, None, duration)
    assert v == 100.0 + 100.0 * (1.0 - min(at / duration, 1.0))
    unknown = violation({"status": "diverged", "diverged_at_s": None}, None, duration)
    assert unknown == 200.0  # no time: the worst divergence


@FAST
@given(
    peak=st.floats(0, 200),
    limit=st.floats(1, 100),
    weight=st.floats(0, 10),
    count=st.integers(0, 5000),
)
# The edges the mutation run found unvisited: one violating sample, a peak
# exactly at the tolerance, a feasible run whose chattering weight counts.
@example(peak=0.0, limit=10.0, weight=0.0, count=1)
@example(peak=10.0 * (1.0 + TORQUE_TOLERANCE), limit=10.0, weight=0.0, count=0)
@example(peak=5.0, limit=10.0, weight=3.0, count=0)
def test_run_cost_is_the_objective_or_the_penalty_of_its_violation(
    peak, limit, weight, count
):
    spec = TuningSpec(
        SweepSpec(("smc",)), (Bound("smc.k2", 1.0, 2.0),), chattering_weight=weight
    )
    row = _row(status="ok", bound_violations=count,
               **{"peak_torque.q1": peak, "peak_torque.q2": 0.0})  # fmt: skip
    limits = np.array([limit, limit])
    v = violation(row, limits, 2.0)
    over = peak / limit > 1.0 + TORQUE_TOLERANCE
    expected_v = (1.0 + count / (count + 1000.0) if count else 0.0) + (
        peak / limit if over else 0.0
    )
    assert v == pytest.approx(expected_v, rel=1e-12)
    cost = run_cost(row, spec, limits, 2.0, nv=2)
    if v > 0:
        assert cost == PENALTY * (1.0 + v)
    else:
        assert cost == objective(row, EE_RMSE, weight, 2.0, nv=2)
        assert cost == pytest.approx(0.01 + weight * 20.0)
    # without a budget the torque never counts
    assert violation(row, None, 2.0) == (
        1.0 + count / (count + 1000.0) if count else 0.0
    )


def test_logged_bounds_count_every_joint_out(experiment):
    ref = experiment.reference
    t = ref.t[:50]
    q_d, v_d = ref.q[:50], ref.v[:50]
    tau = np.zeros_like(v_d)
    axes = experiment.scenario.axes
    q = q_d + np.array([0.01, -0.02])
    tight = np.full_like(v_d, 0.005)  # both joints out at every instant
    run = run_from_logs(experiment.model, ref, t, q, v_d, tau, axes, bound=tight)
    assert run.metrics.bound_violations == 2 * 50
    assert run.result.bound is not None
    half = np.full_like(v_d, 0.015)  # only q2 out
    run = run_from_logs(experiment.model, ref, t, q, v_d, tau, axes, bound=half)
    assert run.metrics.bound_violations == 50
    nones = [None] * 50  # a law without a bound returns None each step
    run = run_from_logs(experiment.model, ref, t, q, v_d, tau, axes, bound=nones)
    assert run.metrics.bound_violations == 0 and run.result.bound is None


def test_logs_are_refused_naming_the_argument(experiment):
    ref = experiment.reference
    t, q, v = ref.t[:20], ref.q[:20], ref.v[:20]
    tau = np.zeros_like(v)
    model, axes = experiment.model, experiment.scenario.axes
    for name, args in (
        ("q", (t, q[:, :1], v, tau)),
        ("v", (t, q, v[:19], tau)),
        ("tau", (t, q, v, tau[:, :1])),
    ):
        with pytest.raises(DimensionMismatch, match=f"^{name} must have shape"):
            run_from_logs(model, ref, *args, axes)
    bad = tau.copy()
    bad[3, 1] = np.nan
    with pytest.raises(InvalidParameter, match="^tau must be finite"):
        run_from_logs(model, ref, t, q, v, bad, axes)
    with pytest.raises(DimensionMismatch, match="^bound must have shape"):
        run_from_logs(model, ref, t, q, v, tau, axes, bound=np.ones((20, 1)))
    with pytest.raises(InvalidParameter, match="^t must hold at least two"):
        run_from_logs(model, ref, t[::-1], q, v, tau, axes)
    for field in ("frame", "position"):
        blind = dataclasses.replace(ref, **{field: None})
        with pytest.raises(InvalidParameter, match="names no frame"):
            run_from_logs(model, blind, t, q, v, tau, axes)
    run = run_from_logs(model, ref, t, q, v, tau, axes)
    assert run.result.controller == "own loop"
    assert run.result.dt == pytest.approx(float(t[1] - t[0]))
    assert run.result.t.shape == (20,)


def test_spaced_refuses_what_it_cannot_space():
    assert spaced(1.0, 2.0, 1) == (1.0,)  # one value: the start
    assert spaced(0.5, 0.9, 2, log=True) == (0.5, 0.9)
    for args in [
        (math.nan, 1.0, 3), (0.0, math.inf, 3), (0.0, 1.0, 0),
        (0.0, 1.0, 3, True), (1.0, -1.0, 3, True), (-1.0, 1.0, 3, True),
    ]:  # fmt: skip
        with pytest.raises(InvalidParameter, match="needs finite"):
            spaced(*args)


def test_integer_draws_cover_both_ends_and_are_integers():
    """uniform:0:1 on an integer key draws 0 and 1 (the end is included)."""
    sample = Sample("scenario.seed", "uniform", 0, 1)
    draws = [sample.draw(7, i) for i in range(64)]
    assert set(draws) == {0, 1} and all(type(d) is int for d in draws)
    odd = Sample("scenario.seed", "uniform", 0.5, 3.5)  # integers 1, 2, 3
    assert {odd.draw(7, i) for i in range(200)} == {1, 2, 3}
    normal = Sample("scenario.seed", "normal", 10.0, 0.0)
    assert normal.draw(7, 0) == 10 and type(normal.draw(7, 0)) is int


def test_normal_draws_have_their_mean_and_std():
    sample = Sample("scenario.payload", "normal", 0.5, 0.1)
    x = np.array([sample.draw(3, i) for i in range(4000)])
    assert abs(x.mean() - 0.5) < 0.01 and abs(x.std() - 0.1) < 0.01
    assert Sample("scenario.payload", "normal", 0.3, 0.0).draw(3, 5) == 0.3
    log = Sample("circle.radius", "loguniform", 0.01, 1.0)
    y = np.log10([log.draw(3, i) for i in range(4000)])
    assert abs(y.mean() + 1.0) < 0.05  # uniform in log10 on [-2, 0]


def test_run_ids_are_frozen_across_versions():
    """Resuming a folder an earlier run wrote needs the very same ids (format 2).

    The ids hash the planar arm's URDF bytes: editing urdf/planar_2dof.urdf
    changes them (and should: those are other runs).
    """
    grid = SweepSpec(("smc",), axes=(Axis("circle.radius", (0.05,)),))
    assert [r.run_id for r in grid.runs()] == ["d12b56ab1a5e1c10"]
    drawn = SweepSpec(
        ("smc",),
        distributions=(Sample("scenario.payload", "uniform", 0, 1),),
        samples=2,
        seed=1,
    )
    runs = drawn.runs()
    assert [r.run_id for r in runs] == ["19e017fc66d3e0e2", "777aeb205b1fb642"]
    assert [r.index for r in runs] == [0, 1]
    both = SweepSpec(("smc", "ppsmc"), axes=(Axis("circle.radius", (0.05, 0.06)),))
    assert [r.index for r in both.iter_runs()] == [0, 1, 2, 3]
    assert [r.sample for r in both.runs()] == [None] * 4
