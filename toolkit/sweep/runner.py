"""One chunk of a sweep, simulated where it lands (a Dask worker or this process).

:func:`run_chunk` is what a worker executes: it rebuilds each run's scenario
from its typed values and hands the runs to the experiment engine
(:func:`~toolkit.study.engine.run_trials`), which prepares one experiment per
distinct reference (the IK is the expensive part) and simulates the runs that
can share a batch in one :func:`~toolkit.sim.simulate_batch` call. Every run
gives a row; a run that cannot be prepared or simulated gives a ``failed``
row with its error instead of stopping the chunk.

A worker keeps the base scenarios (:data:`CACHE_SIZE`, keyed by the robot's
contents) and the prepared experiments (:data:`EXPERIMENTS`) of the last
chunks it ran, so the chunks of one sweep, or the generations of a tuning,
compute the IK reference once per process, not once per chunk.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

from ..study.engine import ExperimentCache, Outcome, Trial, run_trials
from .chunks import Chunk
from .results import failed_row, run_row
from .spec import SweepPoint, SweepSpec, scenario_of

#: Base scenarios a worker process keeps.
CACHE_SIZE = 16

#: Prepared experiments a worker process keeps (the IK references).
EXPERIMENTS = ExperimentCache(CACHE_SIZE)

_T = TypeVar("_T")
_cache: OrderedDict[Hashable, object] = OrderedDict()


def _cached(key: Hashable, make: Callable[[], _T]) -> _T:
    """``make()``, kept for the next calls with ``key`` (LRU, per process).

    An exception is not kept: the next chunk tries again (and fails the
    same way, recording its runs).
    """
    if key in _cache:
        _cache.move_to_end(key)
        return _cache[key]  # type: ignore[return-value]
    value = make()
    _cache[key] = value
    while len(_cache) > CACHE_SIZE:
        _cache.popitem(last=False)
    return value


def _robot_identity(spec) -> tuple:
    """The robot as the cache knows it: by its contents, so an edited URDF is new."""
    contents = json.dumps(spec.robot_identity, sort_keys=True)
    return (spec.robot, contents, spec.ee_frame, spec.lock, spec.package_dirs)


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def _row(spec: SweepSpec, run: SweepPoint, outcome: Outcome) -> dict:
    """The results-table row of one run's outcome (``failed`` when it did not run)."""
    done = outcome.run
    if done is None:
        return failed_row(spec, run, outcome.error or "not run")
    try:
        axes = list(outcome.trial.scenario.axes)
        return run_row(spec, run, done, outcome.batch_size, outcome.warning, axes)
    except Exception as err:  # recorded per run
        return failed_row(spec, run, _describe(err))


def run_chunk(chunk: Chunk) -> list[dict]:
    """Simulate a chunk; one row per run, in the chunk's order.

    Rows hold the run's id, index, controller and varied values, its status
    (``ok``, ``diverged`` or ``failed``), the metrics of the ``--json``
    contract flattened (``rmse.x``, ``peak_torque.q1``, ...), the batch
    size it ran in, and its error or warning text. The runs go through the
    experiment engine (:func:`~toolkit.study.engine.run_trials`) with this
    process's :data:`EXPERIMENTS` cache.
    """
    spec = chunk.spec
    try:
        base = _cached(("base", _robot_identity(spec)), spec.base_scenario)
    except Exception as err:  # recorded per run
        return [failed_row(spec, r, _describe(err)) for r in chunk.runs]
    rows: dict[str, dict] = {}
    trials: list[Trial] = []
    planned: list[SweepPoint] = []
    for r in chunk.runs:
        try:
            trials.append(Trial(scenario_of(spec, base, r), r.controller))
            planned.append(r)
        except Exception as err:  # recorded per run
            rows[r.run_id] = failed_row(spec, r, _describe(err))
    for r, outcome in zip(planned, run_trials(trials, EXPERIMENTS)):
        rows[r.run_id] = _row(spec, r, outcome)
    return [rows[r.run_id] for r in chunk.runs]
