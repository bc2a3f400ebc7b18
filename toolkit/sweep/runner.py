"""One chunk of a sweep, simulated where it lands (a Dask worker or this process).

:func:`run_chunk` is what a worker executes: it rebuilds each run's scenario
from its typed values, prepares one experiment per distinct reference (the IK is the
expensive part), builds each run's plant conditions on the shared model, and
simulates the chunk's runs in one :func:`~toolkit.sim.simulate_batch` call
(serially where the model is not a vector space or the batch refuses).
Every run gives a row; a run that cannot be prepared or simulated gives a
``failed`` row with its error instead of stopping the chunk.

A worker keeps the base scenarios and prepared experiments of the last
chunks it ran (:data:`CACHE_SIZE`, keyed by the robot's contents and the
values that shape the reference), so the chunks of one sweep, or the generations
of a tuning, compute the IK reference once per process, not once per chunk.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import warnings
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

import numpy as np

from ..control.controller import Controller
from ..control.registry import controller_class
from ..sim.batch import BatchRun, simulate_batch
from ..sim.conditions import Conditions, LoopConditions, PlantConditions
from ..sim.simulation import SimulationResult
from ..study.experiment import Experiment, Run, make_controller, plant_for, prepare, run
from ..study.metrics import evaluate
from ..study.scenario import Scenario
from ..values import values_equal
from .chunks import Chunk, reference_key, shared_fields
from .results import failed_row, run_row
from .spec import RunSpec, scenario_of

#: Prepared experiments (and base scenarios) a worker process keeps.
CACHE_SIZE = 16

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


def _plant(
    experiment: Experiment, conditions: Conditions
) -> tuple[PlantConditions, LoopConditions]:
    """The run's plant and loop conditions on the shared model (as :func:`prepare`)."""
    if values_equal(conditions, experiment.scenario.conditions):
        return experiment.plant, experiment.loop
    return plant_for(experiment.model, experiment.scenario, experiment.q0, conditions)


@dataclasses.dataclass
class _Ready:
    """A run whose controller is built, waiting for its batch."""

    run: RunSpec
    experiment: Experiment
    controller: Controller
    warning: str | None


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def _prepare_runs(chunk: Chunk) -> tuple[list[_Ready], dict[str, dict]]:
    spec = chunk.spec
    failed: dict[str, dict] = {}
    ready: list[_Ready] = []
    try:
        robot = _robot_identity(spec)
        base = _cached(("base", robot), spec.base_scenario)
    except Exception as err:  # recorded per run
        for r in chunk.runs:
            failed[r.run_id] = failed_row(spec, r, _describe(err))
        return ready, failed
    experiments: dict[Hashable, Experiment | BaseException] = {}
    for r in chunk.runs:
        try:
            scenario: Scenario = scenario_of(spec, base, r)
            key = reference_key(spec.assignments(r))
            if key not in experiments:
                try:
                    experiments[key] = _cached(
                        ("experiment", robot, key), functools.partial(prepare, scenario)
                    )
                except Exception as err:  # recorded per run
                    experiments[key] = err
            cached = experiments[key]
            if isinstance(cached, BaseException):
                raise cached
            plant, loop = _plant(cached, scenario.conditions)
            experiment = dataclasses.replace(
                cached, scenario=scenario, plant=plant, loop=loop
            )
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                controller = make_controller(experiment, r.controller)
            note = "; ".join(str(w.message) for w in caught) or None
            ready.append(_Ready(r, experiment, controller, note))
        except Exception as err:  # recorded per run
            failed[r.run_id] = failed_row(spec, r, _describe(err))
    return ready, failed


def _simulate_group(group: list[_Ready]) -> list[tuple[SimulationResult, int]]:
    """Results of runs that share model, reference grid, class, shared gains."""
    first = group[0].experiment
    model = first.model
    cls = type(group[0].controller)
    if model.is_vector_space:
        batch = [
            BatchRun(
                g.controller.gains,
                g.experiment.q0,
                g.experiment.v0,
                g.experiment.reference,
                g.experiment.plant,
                g.experiment.loop,
            )
            for g in group
        ]
        try:
            results = simulate_batch(
                cls, model, batch, substeps=first.scenario.timing.substeps
            )
            return [(r, len(group)) for r in results]
        except Exception:  # the serial runs say which run fails
            pass
    out = []
    for g in group:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            out.append((run(g.experiment, g.controller).result, 1))
    return out


def run_chunk(chunk: Chunk) -> list[dict]:
    """Simulate a chunk; one row per run, in the chunk's order.

    Rows hold the run's id, index, controller and varied values, its status
    (``ok``, ``diverged`` or ``failed``), the metrics of the ``--json``
    contract flattened (``rmse.x``, ``peak_torque.q1``, ...), the batch
    size it ran in, and its error or warning text.
    """
    spec = chunk.spec
    ready, rows = _prepare_runs(chunk)
    groups: dict[Hashable, list[_Ready]] = {}
    for g in ready:
        key = (
            id(g.experiment.model),
            id(g.experiment.reference),
            controller_class(g.run.controller).name,
            shared_fields(g.controller.gains),
        )
        groups.setdefault(key, []).append(g)
    for group in groups.values():
        try:
            results = _simulate_group(group)
        except Exception as err:  # recorded per run
            for g in group:
                rows[g.run.run_id] = failed_row(spec, g.run, _describe(err))
            continue
        for g, (result, size) in zip(group, results):
            try:
                metrics = None
                if not result.diverged:
                    ex = g.experiment
                    metrics = evaluate(result, ex.model, ex.scenario.axes)
                rows[g.run.run_id] = run_row(
                    spec,
                    g.run,
                    Run(result, metrics),
                    size,
                    g.warning,
                    list(g.experiment.scenario.axes),
                )
            except Exception as err:  # recorded per run
                rows[g.run.run_id] = failed_row(spec, g.run, _describe(err))
    return [rows[r.run_id] for r in chunk.runs]
