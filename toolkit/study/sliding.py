r"""Whether a run slides: the sliding variable's logs after the transient.

A sliding-mode law is meant to hold s near zero. Under a torque limit, with
a vanishing switching gain or with a wound-up integral state, a law can
track well and yet never reach its surface: it then acts as a linear
feedback. :func:`sliding_summary` reads a run's logged s(t) after a stated
time and gives, per joint,

- the fraction of the samples with :math:`|s| \le w`, w the law's boundary
  layer φ (sat, tanh) or, for a law without a layer, a stated threshold in
  the units of its s (:func:`band_width`);
- the sign changes of s per second (a sign law that slides switches, up to
  once per control period; a law that stays off its surface hardly does);
- the median :math:`|s|`.

A run *slides* (:attr:`SlidingSummary.slides`) when on every joint at least
:data:`MIN_INSIDE` of those samples lie in the band.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter

#: Least fraction of the samples after the transient with |s| <= w, on every
#: joint, for a run to count as sliding.
MIN_INSIDE = 0.9

#: Switching laws whose boundary layer φ is the band (sign has none).
LAYERED_SWITCHING = ("sat", "tanh")


@dataclass(frozen=True)
class SlidingSummary:
    """The sliding variable after the transient, per joint.

    Attributes:
        width: The band w: |s| <= w counts as on the surface [units of s].
        after: Start of the window [s]; samples with t >= after count.
        duration: Length of the window, last sample minus first [s].
        inside: Fraction of the window's samples with |s| <= w, shape (nv,).
        flips_per_s: Sign changes of s per second in the window, shape (nv,)
            (exact zeros carry no sign and are skipped).
        median_abs: Median |s| in the window, shape (nv,) [units of s].
    """

    width: float
    after: float
    duration: float
    inside: np.ndarray
    flips_per_s: np.ndarray
    median_abs: np.ndarray

    @property
    def slides(self) -> bool:
        """At least :data:`MIN_INSIDE` of the window in the band, every joint."""
        return bool(np.all(self.inside >= MIN_INSIDE))


def _sign_changes(column: np.ndarray) -> int:
    """Sign changes along one joint's s, zeros skipped."""
    signs = np.sign(column[column != 0.0])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def sliding_summary(
    t: npt.ArrayLike, s: npt.ArrayLike, width: float, after: float
) -> SlidingSummary:
    """How much of the run after ``after`` s spends in the band |s| <= width.

    Args:
        t: Control instants [s], shape (K,), increasing.
        s: Sliding variable at t, shape (K, nv) (or (K,) for one joint).
        width: The band w > 0 [units of s], see :func:`band_width`.
        after: Start of the window [s] (the end of the transient).

    Returns:
        The per-joint summary of the samples with t >= after.

    Raises:
        InvalidParameter: shapes that do not match, non-finite values, a
            band that is not positive, or fewer than two samples after
            ``after``.
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(s, dtype=float)
    if s.ndim == 1:
        s = s[:, None]
    if t.ndim != 1 or s.ndim != 2 or s.shape[0] != t.shape[0]:
        raise InvalidParameter(
            f"s must have shape (K, nv) with K = len(t) = {t.shape[0]}, got {s.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
        raise InvalidParameter("t and s must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise InvalidParameter("t must be increasing")
    if not (np.isfinite(width) and width > 0.0):
        raise InvalidParameter(f"width must be > 0, got {width!r}")
    window = t >= after
    if np.count_nonzero(window) < 2:
        raise InvalidParameter(
            f"after = {after} s leaves fewer than 2 samples (the run ends at "
            f"t = {t[-1] if t.size else float('nan')} s)"
        )
    tw, sw = t[window], s[window]
    duration = float(tw[-1] - tw[0])
    magnitude = np.abs(sw)
    flips = np.array([_sign_changes(sw[:, j]) for j in range(sw.shape[1])])
    return SlidingSummary(
        width=float(width),
        after=float(after),
        duration=duration,
        inside=np.mean(magnitude <= width, axis=0),
        flips_per_s=flips / duration,
        median_abs=np.median(magnitude, axis=0),
    )


def band_width(gains: Any, threshold: float) -> float:
    """The band of a law's gains: its layer φ if it has one, else ``threshold``.

    Args:
        gains: A law's gains; a ``switching`` of sat or tanh with a ``phi``
            gives the layer (the widest joint's φ).
        threshold: The band of a law without a layer (sign switching, or no
            switching field, as super-twisting) [units of its s].
    """
    if getattr(gains, "switching", None) in LAYERED_SWITCHING:
        return float(np.max(np.asarray(gains.phi, dtype=float)))
    return float(threshold)
