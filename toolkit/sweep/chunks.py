"""Runs grouped into chunks: each chunk is one batch a worker can simulate.

Runs go to the same chunk only when :func:`~toolkit.sim.simulate_batch` can
run them together: the same reference (robot, circle, timing, start), the
same controller class and the same non-per-joint gain fields (exponents,
switching law). Within a chunk the IK reference is computed once.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from ..exceptions import InvalidParameter
from ..study.engine import Trial, batch_key
from ..study.scenario import Scenario
from .spec import SweepPoint, SweepSpec, scenario_of


@dataclass(frozen=True)
class Chunk:
    """Runs simulated together, in one batch where the model allows it.

    Attributes:
        spec: The sweep the runs belong to.
        runs: The runs, in sweep order.
    """

    spec: SweepSpec
    runs: tuple[SweepPoint, ...]

    @property
    def chunk_id(self) -> str:
        """Stable id (12 hex digits) of the chunk's run ids."""
        text = ",".join(r.run_id for r in self.runs)
        return hashlib.sha256(text.encode()).hexdigest()[:12]


def make_chunks(
    spec: SweepSpec, base: Scenario, runs: Sequence[SweepPoint], size: int
) -> list[Chunk]:
    """Group runs by :func:`batch_key` and split groups into even chunks.

    Every run's assignments are applied here (on the driver), so a bad value
    fails before anything is simulated.

    Args:
        spec: The sweep.
        base: Its base scenario (:meth:`SweepSpec.base_scenario`).
        runs: The runs to chunk (those not yet done).
        size: Most runs per chunk (the batch size B), >= 1.

    Raises:
        ParameterError: a bad value, naming its key.
        InvalidParameter: a size below 1.
    """
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise InvalidParameter(f"chunk size must be an integer >= 1, got {size}")
    groups: dict[Hashable, list[SweepPoint]] = {}
    for run in runs:
        key = batch_key(Trial(scenario_of(spec, base, run), run.controller))
        groups.setdefault(key, []).append(run)
    chunks = []
    for group in groups.values():
        pieces = math.ceil(len(group) / size)
        step = math.ceil(len(group) / pieces)
        for i in range(0, len(group), step):
            chunks.append(Chunk(spec, tuple(group[i : i + step])))
    return chunks
