"""Start posture of an arm: inside the joint limits, away from singularities."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidParameter
from .model import RobotModel

#: Smallest singular value [m/rad] of the frame Jacobian a posture may have.
MIN_SINGULAR_VALUE = 0.02


def generic_rank(model: RobotModel, frame: str, rng: np.random.Generator) -> int:
    """Rank of the frame's linear Jacobian at five random postures."""
    rank = 0
    for _ in range(5):
        q = model.integrate(model.neutral(), rng.uniform(-1.0, 1.0, model.nv))
        sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
        rank = max(rank, int(np.sum(sigma > 1e-3)))
    return rank


def start_posture(
    model: RobotModel, frame: str, candidates: Iterable[npt.ArrayLike | None]
) -> np.ndarray:
    """First candidate inside the joint limits and away from singularities.

    Candidates of the wrong size, non-finite or None are skipped. When none
    fits, the best-conditioned of 300 seeded random postures within the
    limits is taken.

    Raises:
        InvalidParameter: when no posture has a smallest singular value of at
            least :data:`MIN_SINGULAR_VALUE`.
    """
    rng = np.random.default_rng(0)
    bounded = model.bounded_coordinates
    lower, upper = model.lower_limits, model.upper_limits
    rank = generic_rank(model, frame, rng)

    def conditioning(q: np.ndarray) -> float:
        sigma = np.linalg.svd(model.frame_jacobian(q, frame), compute_uv=False)
        return float(sigma[rank - 1]) if rank else 0.0

    for candidate in candidates:
        if candidate is None:
            continue
        q = np.asarray(candidate, dtype=float)
        if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
            continue
        outside = (q < lower - 1e-9) | (q > upper + 1e-9)
        if np.any(outside & bounded):
            continue
        if conditioning(q) >= MIN_SINGULAR_VALUE:
            return q
    best, best_sigma = None, 0.0
    for _ in range(300):
        q = model.integrate(model.neutral(), rng.uniform(-np.pi, np.pi, model.nv))
        inner = lower + (upper - lower) * rng.uniform(0.2, 0.8, model.nq)
        q = np.where(bounded, inner, q)  # keep clear of the limits
        sigma = conditioning(q)
        if sigma > best_sigma:
            best, best_sigma = q, sigma
    if best is not None and best_sigma >= MIN_SINGULAR_VALUE:
        return best
    raise InvalidParameter(
        f"no usable start posture for frame '{frame}' (preset, SRDF and neutral "
        "are outside the joint limits or near a singularity); give one as "
        "scenario.posture"
    )
