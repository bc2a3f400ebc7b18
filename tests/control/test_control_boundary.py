"""toolkit.control at its API boundary (issue #26 items 8-9): TorqueLimit's
limits, budgets and torques, and register's names, refused with a
toolkit error that says why, never a numpy error or a poisoned registry."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.control import CONTROLLERS, SMC, TorqueLimit
from toolkit.control.registry import controller_class, register, unregister
from toolkit.exceptions import DimensionMismatch, InvalidParameter


@pytest.mark.parametrize(
    ("limit", "error", "match"),
    [
        (
            np.ones((2, 2, 2)),
            DimensionMismatch,
            r"shape \(nv,\) or \(B, nv\), got "
            r"shape \(2, 2, 2\)",
        ),
        (True, InvalidParameter, "limit must be numbers"),
        ([True, False], InvalidParameter, "limit must be numbers"),
        (None, InvalidParameter, "limit must be numbers"),
        ([[1.0, 2.0], [3.0]], InvalidParameter, "limit must be numbers"),
        ([1 + 2j, 1.0], InvalidParameter, "limit must be numbers"),
    ],
)
def test_bad_limits_are_refused(limit, error, match):
    """A 3-D limit, booleans, None, ragged or complex values (main: a (2,2,2)
    limit and True were accepted)."""
    with pytest.raises(error, match=match):
        TorqueLimit(limit)


@pytest.mark.parametrize("budget", [True, [True, True], np.True_, "50", [1.0, "a"]])
def test_a_boolean_or_text_budget_is_refused(model, budget):
    """from_model(model, True) is no 1 N m budget (main: accepted as 1.0)."""
    with pytest.raises(InvalidParameter, match="budget must be numbers"):
        TorqueLimit.from_model(model, budget)


def test_a_3d_budget_is_refused(model):
    with pytest.raises(DimensionMismatch, match="budget must be one limit per joint"):
        TorqueLimit.from_model(model, np.ones((2, 2, 2)))


@pytest.mark.parametrize(
    "tau", ["abc", ["1", 2.0], None, [True, False], [[1.0, 2.0], [3.0]]]
)
@pytest.mark.parametrize("method", ["apply", "clips", "clipped_joints"])
def test_a_torque_that_is_not_numbers_is_refused(tau, method):
    """Text, None, booleans or a ragged list: InvalidParameter naming tau
    (main: numpy's ValueError, or booleans read as 0/1 N m)."""
    limit = TorqueLimit(np.array([5.0, 5.0]))
    with pytest.raises(InvalidParameter, match="tau must be numbers"):
        getattr(limit, method)(tau)


def test_valid_torques_still_clip():
    limit = TorqueLimit(np.array([5.0, 5.0]))
    np.testing.assert_array_equal(limit.apply([10, -10]), [5.0, -5.0])
    np.testing.assert_array_equal(limit.apply(np.array([[1, 7]])), [[1.0, 5.0]])
    assert limit.clips([6.0, 0.0]) and not limit.clips([1.0, 1.0])


def law_named(name):
    """A throwaway SMC subclass called ``name``."""
    return type("Named", (SMC,), {"name": name, "__module__": __name__})


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("", "must be letters, digits"),
        ("my law", "must be letters, digits"),
        ("a,b", "must be letters, digits"),
        ("law.x", "must be letters, digits"),
        (" smc2", "must be letters, digits"),
        ("mine+dob", "ends in '\\+dob'.*register 'mine' and run it as 'mine\\+dob'"),
        (3, "must be a string, got 3 \\(int\\)"),
        (None, "must be a string, got None"),
    ],
)
def test_register_refuses_names_that_cannot_name_a_law(name, match):
    """Empty, spaces, commas, dots, '+dob' at the end, non-strings: refused,
    and the registry is left as it was (main: each was registered, and after
    a non-string every unknown-name lookup raised TypeError)."""
    before = dict(CONTROLLERS)
    with pytest.raises(InvalidParameter, match=match):
        register(law_named(name))
    assert dict(CONTROLLERS) == before
    with pytest.raises(InvalidParameter, match="unknown controller 'nope'"):
        controller_class("nope")


def test_register_accepts_a_plain_name():
    cls = law_named("my_law-2")
    try:
        assert register(cls) is cls and controller_class("my_law-2+dob").law is cls
    finally:
        unregister("my_law-2")
