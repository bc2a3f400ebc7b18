"""pareto_front: non-dominated points when differences below a precision are ties."""

import pytest

from toolkit.exceptions import InvalidParameter
from toolkit.study.pareto import Membership, Tie, pareto_front

#: RMSE [mm] ties below 0.01, chattering [N m/s] below 1 %.
TIES = (Tie(absolute=0.01), Tie(relative=0.01))
F, FT, OT, OFF = (Membership.FRONT, Membership.FRONT_BY_TIE, Membership.OFF_BY_TIE,
                Membership.OFF)  # fmt: skip


class TestTie:
    def test_absolute_and_relative_parts(self):
        """|a - b| < absolute + relative * max(|a|, |b|), strictly."""
        assert Tie(absolute=0.01).ties(5.040, 5.036)
        assert not Tie(absolute=0.01).ties(5.05, 5.03)
        assert Tie(relative=0.01).ties(100.0, 100.9)
        assert not Tie(relative=0.01).ties(100.0, 101.5)
        assert not Tie().ties(1.0, 1.0 + 1e-12) and not Tie().ties(1.0, 1.0)

    def test_parts_must_be_non_negative(self):
        """A negative or non-finite part is refused, named."""
        with pytest.raises(InvalidParameter, match=r"Tie.absolute must be >= 0"):
            Tie(absolute=-1.0)
        with pytest.raises(InvalidParameter, match=r"Tie.relative must be >= 0"):
            Tie(relative=float("nan"))


class TestParetoFront:
    def test_hand_made_set(self):
        """The rule, point by point (RMSE, chattering), worked out by hand."""
        points = [
            (5.040, 12.8),  # A: front
            (
                5.036,
                21.2,
            ),  # B: exactly most accurate but one, A ties it and is smoother
            (5.035, 1.64e4),  # E: exactly the most accurate; A ties it: off by a tie
            (5.55, 8.1),  # C: the smoothest
            (5.17, 8.67),  # D: front
            (5.20, 9.0),  # F: beaten by D beyond the ties on both
            (5.175, 8.70),  # G: exactly beaten by D, by less than a tie on both
        ]
        assert pareto_front(points, TIES) == [F, OT, OT, F, F, OFF, FT]
        assert [m.on_front for m in (F, FT, OT, OFF)] == [True, True, False, False]

    def test_without_ties_it_is_the_exact_front(self):
        """Zero tolerances: ties never decide; equal points are both on it."""
        exact = (Tie(), Tie())
        points = [(1.0, 100.0), (2.0, 10.0), (2.0, 20.0), (1.0, 1.0), (1.0, 1.0)]
        assert pareto_front(points, exact) == [OFF, OFF, OFF, F, F]
        assert pareto_front([(3.0, 3.0)], TIES) == [F]
        assert pareto_front([], TIES) == []

    def test_bad_points_are_named(self):
        """A point of another length, or a value that is not finite."""
        with pytest.raises(InvalidParameter, match="needs 2 objective values, got 3"):
            pareto_front([(1.0, 2.0, 3.0)], TIES)
        with pytest.raises(InvalidParameter, match="must be finite"):
            pareto_front([(1.0, float("inf"))], TIES)
