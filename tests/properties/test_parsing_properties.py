"""The parsers of user strings give a value or one ToolkitError line, never more.

Property-based (hypothesis): any text given to ``--set``, ``--disturbance``,
``--noise``, ``--mismatch``, ``--torque-limit`` or ``--lock`` either parses
into a valid value or raises a ToolkitError whose message is one line.
"""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from toolkit.cli.parsing import (
    apply_overrides,
    format_disturbance,
    format_value,
    parse_disturbance,
    parse_numbers,
    parse_text,
    valid_keys,
    with_condition_options,
)
from toolkit.exceptions import ToolkitError
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import resolve_disturbance
from toolkit.study.parameters import (
    ParameterError,
    canonical,
    from_canonical,
    with_parameters,
)
from toolkit.study.scenario import paper_scenario

SCENARIO = paper_scenario()
NUMBERISH = st.text(alphabet="0123456789.,-+eEnaifNIF:/ x", max_size=30)
ANY_TEXT = st.one_of(NUMBERISH, st.text(max_size=30))


def _one_line(err: Exception) -> None:
    text = str(err)
    assert text and "\n" not in text


@settings(max_examples=300, deadline=None)
@given(key=st.sampled_from(valid_keys()), text=ANY_TEXT)
def test_set_values(key, text):
    """Any value for any --set key is applied or refused with one line."""
    try:
        scenario = apply_overrides(SCENARIO, [f"{key}={text}"])
    except ToolkitError as err:
        _one_line(err)
        return
    for name in ("q0", "v0", "posture", "start_offset"):
        value = getattr(scenario.start, name)
        assert value is None or all(math.isfinite(x) for x in value)
    assert math.isfinite(scenario.timing.duration)


@settings(max_examples=300, deadline=None)
@given(key=st.sampled_from(valid_keys()), text=ANY_TEXT)
def test_parsed_values_round_trip(key, text):
    """A value --set parses prints back and stores (canonical JSON) exactly."""
    try:
        value = parse_text(key, text)
    except ToolkitError as err:
        _one_line(err)
        return
    assert canonical(parse_text(key, format_value(value))) == canonical(value)
    assert canonical(from_canonical(key, canonical(value))) == canonical(value)


TYPED = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.tuples(st.floats(-10, 10)),
    st.lists(st.floats(-10, 10), min_size=0, max_size=4).map(tuple),
    st.text(max_size=8),
)


@settings(max_examples=300, deadline=None)
@given(key=st.sampled_from(valid_keys()), value=TYPED)
def test_typed_values(key, value):
    """Any typed value for any key is applied, or refused naming that key."""
    try:
        scenario = with_parameters(SCENARIO, {key: value})
    except ParameterError as err:
        _one_line(err)
        assert err.key == key and str(err).startswith(f"{key}=")
        assert "--" not in err.reason
        return
    assert math.isfinite(scenario.timing.duration)


@settings(max_examples=300, deadline=None)
@given(text=ANY_TEXT, nv=st.integers(1, 7))
def test_disturbance_specs(text, nv):
    """A disturbance spec parses to finite torques on nv joints, or one line."""
    try:
        spec = parse_disturbance(text)
        d = resolve_disturbance(spec, nv)
    except ToolkitError as err:
        _one_line(err)
        return
    if d is not None:
        tau = d(0.3)
        assert tau.shape == (nv,) and all(math.isfinite(x) for x in tau)


@settings(max_examples=200, deadline=None)
@given(
    option=st.sampled_from(["disturbance", "mismatch", "noise", "torque_limit"]),
    text=ANY_TEXT,
)
def test_condition_options(option, text):
    """--disturbance/--mismatch/--noise/--torque-limit text: Conditions or one line."""
    try:
        conditions = with_condition_options(Conditions(), **{option: text})
    except ToolkitError as err:
        _one_line(err)
        return
    assert math.isfinite(conditions.mass_scale) and conditions.mass_scale > 0
    assert conditions.noise_q >= 0 and conditions.noise_v >= 0
    assert all(math.isfinite(x) and x > 0 for x in conditions.torque_limit)


@settings(max_examples=200, deadline=None)
@given(text=ANY_TEXT)
def test_number_lists(text):
    """parse_numbers gives 1 or 2 finite numbers or one line."""
    try:
        values = parse_numbers(text, "--noise", (1, 2))
    except ToolkitError as err:
        _one_line(err)
        return
    assert len(values) in (1, 2) and all(math.isfinite(x) for x in values)


@pytest.mark.parametrize("spec", ["paper", "sin:2,1/0.5/1,0/0.1,0", "step:0.5/3"])
def test_disturbance_spec_round_trip(spec):
    """A parsed disturbance's spec parses back to the same torques."""
    first = resolve_disturbance(parse_disturbance(spec), 2)
    text = format_disturbance(parse_disturbance(spec))
    again = resolve_disturbance(parse_disturbance(text), 2)
    for t in (0.0, 0.3, 0.7):
        assert (first(t) == again(t)).all()


def test_paper_plus_paper_is_twice_paper():
    """paper+paper is a sum, not an error: twice the paper disturbance."""
    one = resolve_disturbance(parse_disturbance("paper"), 2)
    two = resolve_disturbance(parse_disturbance("paper+paper"), 2)
    assert (two(0.3) == 2 * one(0.3)).all()


@settings(max_examples=60, deadline=None)
@given(text=st.text(alphabet="joint12,_ xyz", max_size=20))
def test_lock_lists(text):
    """Any --lock text gives a loadable robot or one ToolkitError line."""
    from toolkit.study import prepare, robot_scenario

    lock = tuple(filter(None, text.split(",")))
    try:
        prepare(robot_scenario("planar_2dof", lock=lock))
    except ToolkitError as err:
        _one_line(err)
