"""Velocity sensing: the q̇ the controller sees, exact or estimated from q.

:class:`Sensing` is the setting a scenario and
:class:`~toolkit.sim.LoopConditions` hold: ``exact`` (the default) hands the
controller the plant's velocity (plus its measurement noise, if any);
``levant`` and ``fd`` hand it the estimate of a
:class:`~toolkit.sim.differentiators.LevantDifferentiator` (order 2) or a
:class:`~toolkit.sim.differentiators.FilteredDifference` fed the MEASURED q
(after its noise) once per control period Ts. An estimator is reset at the
start of every run with the initial state (q0, v0): the Levant state starts
at z = (q0, v0, 0), the filter at (q0, v0).

Defaults (stated constants, the ones ``benchmarks/velocity_estimators.py``
uses for a user's loop): Levant's Lipschitz constant L =
:data:`DEFAULT_LIPSCHITZ` rad/s³, the same bound of |q⃛| for every joint.
The reference's q⃛ of the default circles is far smaller, but the start's
transient and the sampled switching law give q a far larger jerk, which L
must cover for the estimate to converge before PPSMC's error meets its
envelope (on the paper arm L = 100 lets PPSMC leave its bound, 300
converges; on the Panda 30 and 100; a larger L passes more noise). The filter's
cutoff f_c = :data:`DEFAULT_CUTOFF` Hz (a lag of about atan(f / f_c) on a
signal of frequency f). ``docs/deploy.md`` measures both on the paper arm
and the Panda.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import DimensionMismatch, InvalidParameter
from .differentiators import FilteredDifference, LevantDifferentiator

#: Where the controller's q̇ comes from.
VELOCITY_SOURCES = ("exact", "levant", "fd")

#: Levant's L, the bound of |q⃛| [rad/s^3] the order-2 differentiator assumes.
DEFAULT_LIPSCHITZ = 2000.0

#: The filtered difference's low-pass cutoff [Hz].
DEFAULT_CUTOFF = 50.0

#: Order of the Levant differentiator the loop runs (velocity and acceleration).
LEVANT_ORDER = 2

#: A velocity estimator as the loop calls it: reset(q0, v0), update(q) -> v̂.
Estimator = LevantDifferentiator | FilteredDifference


@dataclass(frozen=True)
class Sensing:
    """How the controller's velocity is obtained (module docstring).

    Attributes:
        velocity: One of :data:`VELOCITY_SOURCES`: ``exact`` (the plant's
            q̇), ``levant`` or ``fd`` (estimated from the measured q).
        levant_lipschitz: Levant's L [rad/s^3], > 0: one value for every
            joint or one per joint (used by ``levant``).
        fd_cutoff: The filtered difference's cutoff f_c [Hz], > 0 (used by
            ``fd``).

    Raises:
        InvalidParameter: an unknown source or a setting out of range.
    """

    velocity: str = "exact"
    levant_lipschitz: tuple[float, ...] = (DEFAULT_LIPSCHITZ,)
    fd_cutoff: float = DEFAULT_CUTOFF

    def __post_init__(self):
        """Validate the source and the settings (finite, positive)."""
        if not isinstance(self.velocity, str) or self.velocity not in VELOCITY_SOURCES:
            raise InvalidParameter(
                f"velocity must be one of {', '.join(VELOCITY_SOURCES)}, got "
                f"{self.velocity!r}"
            )
        try:
            lipschitz = tuple(
                float(x) for x in np.atleast_1d(np.asarray(self.levant_lipschitz))
            )
        except (TypeError, ValueError):
            lipschitz = ()
        if not lipschitz or not all(math.isfinite(x) and x > 0 for x in lipschitz):
            raise InvalidParameter(
                "levant_lipschitz must be positive finite numbers [rad/s^3], got "
                f"{self.levant_lipschitz!r}"
            )
        object.__setattr__(self, "levant_lipschitz", lipschitz)
        cutoff = self.fd_cutoff
        if (
            isinstance(cutoff, bool)
            or not isinstance(cutoff, (int, float, np.integer, np.floating))
            or not (math.isfinite(cutoff) and cutoff > 0)
        ):
            raise InvalidParameter(
                f"fd_cutoff must be a positive finite number [Hz], got {cutoff!r}"
            )
        object.__setattr__(self, "fd_cutoff", float(cutoff))

    def unused_fields(self) -> dict[str, str]:
        """The settings this source does not use: field -> the source using it.

        ``exact`` uses neither ``levant_lipschitz`` nor ``fd_cutoff``;
        ``levant`` not ``fd_cutoff``; ``fd`` not ``levant_lipschitz``.
        """
        users = {"levant_lipschitz": "levant", "fd_cutoff": "fd"}
        return {f: src for f, src in users.items() if src != self.velocity}

    @property
    def exact(self) -> bool:
        """Whether the controller sees the plant's own velocity."""
        return self.velocity == "exact"

    def lipschitz_for(self, nv: int) -> np.ndarray:
        """Levant's L per joint, shape (nv,).

        Raises:
            DimensionMismatch: neither 1 nor nv values.
        """
        values = np.array(self.levant_lipschitz, dtype=float)
        if values.size not in (1, nv):
            raise DimensionMismatch(
                f"levant_lipschitz has {values.size} values for a {nv}-joint arm; "
                f"give 1 or {nv}"
            )
        return np.broadcast_to(values, (nv,)).copy()


def velocity_estimator(
    settings: list[Sensing] | tuple[Sensing, ...], dt: float, nv: int
) -> Estimator | None:
    """The estimator of one run's or a batch's sensing; None for ``exact``.

    A batch's runs share the source; their settings may differ (the
    estimator's parameters are then (B, nv) arrays, one row per run, and
    every row computes what the run's own estimator would, bit for bit).

    Args:
        settings: One :class:`Sensing` per run (one for a serial run).
        dt: The control period Ts [s] the estimator is sampled at.
        nv: Joints of the arm.

    Raises:
        InvalidParameter: runs of a batch with different sources, no
            settings, an nv that is not a joint count, a bad dt.
        DimensionMismatch: a per-joint L that does not fit the arm.
    """
    if (
        isinstance(settings, Sensing)
        or not isinstance(settings, (list, tuple))
        or not settings
        or not all(isinstance(s, Sensing) for s in settings)
    ):
        raise InvalidParameter(
            f"velocity_estimator needs a list of Sensing, one per run, got {settings!r}"
        )
    if (
        isinstance(nv, (bool, np.bool_))
        or not isinstance(nv, (int, np.integer))
        or nv < 1
    ):
        raise InvalidParameter(
            f"velocity_estimator: nv must be an integer >= 1, got {nv!r}"
        )
    sources = {s.velocity for s in settings}
    if len(sources) > 1:
        raise InvalidParameter(
            f"the runs of a batch must share the velocity sensing, got "
            f"{', '.join(sorted(sources))}; run them in separate batches"
        )
    source = sources.pop()
    if source == "exact":
        return None
    batched = len(settings) > 1
    if source == "levant":
        rows = [s.lipschitz_for(nv) for s in settings]
        lipschitz = np.stack(rows) if batched else rows[0]
        return LevantDifferentiator(dt, lipschitz, order=LEVANT_ORDER)
    cutoffs = np.array([[s.fd_cutoff] for s in settings])
    return FilteredDifference(dt, cutoffs if batched else cutoffs[0])
