"""The experiment engine: many trials, each reference prepared once, run in batches.

A :class:`Trial` is one controller on one scenario. :func:`run_trials` takes
any number of them (the paper's three controllers, a robustness study's
controllers × conditions, a sweep's chunk, a tuner's population) and

1. prepares one experiment per distinct reference (robot, circle, timing and
   start: the IK is solved once, whatever the gains or conditions);
2. builds each trial's plant conditions and controller on it (a trial that
   cannot start is recorded, or raised with ``strict=True``);
3. simulates the trials that share model, reference, controller class and
   the gain fields a batch must share in one
   :func:`~toolkit.sim.simulate_batch` call (a group of one runs serially;
   batched and serial runs are equal bit for bit);
4. evaluates each run.

A sweep's Dask workers call it on their chunks; the other programs call it
in-process.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import warnings
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ..control.controller import Controller
from ..control.gains import Gains
from ..control.registry import controller_class
from ..exceptions import ToolkitError
from ..sim.batch import RunInputs, simulate_batch
from ..sim.simulation import Progress, SimulationResult
from ..values import canonical, values_equal
from .experiment import (
    Experiment,
    Run,
    check_plant,
    conditions_for,
    make_controller,
    prepare,
    run,
)
from .metrics import evaluate, joint_error
from .scenario import Scenario

#: Prepared experiments a process keeps between calls (LRU).
CACHE_SIZE = 16

#: progress(trials of a group) -> the simulator's progress callback for it.
GroupProgress = Callable[[Sequence["Trial"]], Progress | None]


@dataclass(frozen=True)
class Trial:
    """One controller on one scenario.

    Attributes:
        scenario: What is run (its gains for the controller included).
        controller: Registry name of the controller (``smc``, ``ppsmc``, ...).
        plant: What integrates the arm, one of :data:`~toolkit.study.PLANTS`.
    """

    scenario: Scenario
    controller: str
    plant: str = "pinocchio"


@dataclass
class Outcome:
    """What became of a trial.

    Attributes:
        trial: The trial.
        run: The simulated run and its metrics; None when it failed.
        error: Why it failed (``Type: message``), or None.
        batch_size: How many runs its batch held (1: simulated alone).
        warning: Warnings raised while building its controller, or None.
    """

    trial: Trial
    run: Run | None
    error: str | None = None
    batch_size: int = 0
    warning: str | None = None


def reference_identity(scenario: Scenario, plant: str = "pinocchio") -> Hashable:
    """What shapes a scenario's reference, start and plant: equal ones share them.

    The robot counts by its URDF's contents too, so an edited file at the same
    path is a new robot for a long-lived process.
    """
    robot = scenario.robot
    parts = (
        robot,
        _digest(robot.urdf),
        scenario.path.spec(),
        scenario.path_placement,
        *(() if scenario.orientation == "free" else (scenario.orientation,)),
        scenario.timing,
        scenario.start,
        plant,
    )
    return canonical(parts)


def batch_key(trial: Trial) -> Hashable:
    """Trials with equal keys can share a batch: reference, sensing, class, gains."""
    gains = trial.scenario.gains_for(trial.controller)
    return (
        reference_identity(trial.scenario, trial.plant),
        trial.scenario.sensing.velocity,
        controller_class(trial.controller).name,
        canonical(_shared_fields(gains)),
    )


def _digest(path: Path) -> str:
    """SHA-256 of a file's bytes (read again only when its size or time changes)."""
    stat = path.stat()
    return _file_digest(str(path), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class ExperimentCache:
    """Prepared experiments by :func:`reference_identity`, least recently used out.

    Args:
        size: Most experiments kept.
    """

    def __init__(self, size: int = CACHE_SIZE):
        """An empty cache."""
        self.size = size
        self._kept: OrderedDict[Hashable, Experiment] = OrderedDict()

    def get(
        self, scenario: Scenario, runs: int = 1, plant: str = "pinocchio"
    ) -> Experiment:
        """The prepared experiment of the scenario's reference (prepared once).

        The returned experiment holds the scenario it was first prepared for;
        :func:`experiment_for` gives a trial its own.

        Raises:
            ToolkitError: as :func:`~toolkit.study.prepare` (not kept).
        """
        key = reference_identity(scenario, plant)
        if key in self._kept:
            self._kept.move_to_end(key)
            return self._kept[key]
        experiment = prepare(scenario, runs, plant)
        self._kept[key] = experiment
        while len(self._kept) > self.size:
            self._kept.popitem(last=False)
        return experiment


def experiment_for(prepared: Experiment, scenario: Scenario) -> Experiment:
    """The prepared experiment with another scenario of the same reference.

    Its plant and loop conditions (velocity sensing included) are the
    scenario's (the reference, start, model and plant are shared).

    Raises:
        InvalidParameter: conditions the experiment's plant cannot hold.
    """
    if scenario is prepared.scenario:
        return prepared
    on_plant, in_loop = prepared.plant_conditions, prepared.loop_conditions
    if not (
        values_equal(scenario.conditions, prepared.scenario.conditions)
        and scenario.sensing == prepared.scenario.sensing
    ):
        on_plant, in_loop = conditions_for(prepared.model, scenario, prepared.q0)
        check_plant(prepared.plant, on_plant)
    return dataclasses.replace(
        prepared,
        scenario=scenario,
        plant_conditions=on_plant,
        loop_conditions=in_loop,
    )


@dataclass
class PreparedTrial:
    """A trial with its experiment and controller, waiting for its batch.

    Attributes:
        index: Position of the trial in the plan's trials.
        experiment: Its experiment (shared reference, own plant conditions).
        controller: Its controller, start checked.
        warning: Warnings raised while building the controller, or None.
    """

    index: int
    experiment: Experiment
    controller: Controller
    warning: str | None


@dataclass
class Plan:
    """Trials checked and prepared, nothing simulated yet (see :func:`plan_trials`).

    Attributes:
        trials: The trials, in order.
        ready: The trials that can run.
        failed: Why the others cannot, by index in ``trials``.
    """

    trials: Sequence[Trial]
    ready: list[PreparedTrial]
    failed: dict[int, str]


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def _shared_fields(gains: Gains) -> tuple[tuple[str, Hashable], ...]:
    """The gain fields a batch must share (see ``Gains.first_shared_difference``)."""
    return tuple(
        (f.name, getattr(gains, f.name))
        for f in fields(gains)
        if f.metadata.get("kind") not in ("positive", "fraction")
    )


def _ready(
    index: int, trial: Trial, cache: ExperimentCache, runs: int
) -> PreparedTrial:
    prepared = cache.get(trial.scenario, runs, trial.plant)
    experiment = experiment_for(prepared, trial.scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        controller = make_controller(experiment, trial.controller)
    note = "; ".join(str(w.message) for w in caught) or None
    return PreparedTrial(index, experiment, controller, note)


def plan_trials(
    trials: Sequence[Trial],
    cache: ExperimentCache | None = None,
    strict: bool = False,
) -> Plan:
    """Experiments and controllers of every trial, before anything is simulated.

    Raises:
        ToolkitError: the first trial that cannot start, with ``strict``.
    """
    cache = ExperimentCache() if cache is None else cache
    ready: list[PreparedTrial] = []
    failed: dict[int, str] = {}
    for i, trial in enumerate(trials):
        try:
            ready.append(_ready(i, trial, cache, len(trials)))
        except Exception as err:  # recorded per trial
            if strict:
                raise
            failed[i] = _describe(err)
    return Plan(trials, ready, failed)


def _groups(ready: Sequence[PreparedTrial]) -> list[list[PreparedTrial]]:
    """Trials that can share a batch: model, reference, class, gains, sensing.

    A batch runs one kind of velocity estimator, so the source is in the key.
    """
    groups: dict[Hashable, list[PreparedTrial]] = {}
    for r in ready:
        key = (
            id(r.experiment.model),
            id(r.experiment.reference),
            r.experiment.plant,
            r.experiment.loop_conditions.sensing.velocity,
            type(r.controller),
            canonical(_shared_fields(r.controller.gains)),
        )
        groups.setdefault(key, []).append(r)
    return list(groups.values())


def _evaluated(ready: PreparedTrial, result: SimulationResult) -> Run:
    """A batched run with its metrics and joint error, as :func:`run` gives it."""
    ex = ready.experiment
    metrics = None
    if not result.diverged:
        metrics = evaluate(result, ex.model, ex.scenario.axes)
    return Run(result, metrics, joint_error(ex.model, result.q, result.q_d))


def _simulate_group(group: list[PreparedTrial], progress: Progress | None) -> list[Run]:
    """Simulate a group: alone (serial) for one, else one batch."""
    first = group[0].experiment
    if len(group) > 1 and first.plant == "pinocchio" and first.model.is_vector_space:
        batch = [
            RunInputs(
                g.controller.gains,
                g.experiment.q0,
                g.experiment.v0,
                g.experiment.reference,
                plant_conditions=g.experiment.plant_conditions,
                loop_conditions=g.experiment.loop_conditions,
            )
            for g in group
        ]
        try:
            results = simulate_batch(
                type(group[0].controller),
                first.model,
                batch,
                substeps=first.scenario.timing.substeps,
                progress=progress,
            )
        except ToolkitError:  # the serial runs say which run fails
            pass
        else:
            return [_evaluated(g, r) for g, r in zip(group, results)]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return [run(g.experiment, g.controller, progress) for g in group]


def run_trials(
    trials: Sequence[Trial],
    cache: ExperimentCache | None = None,
    strict: bool = False,
    progress: GroupProgress | None = None,
) -> list[Outcome]:
    """Run every trial (see the module docstring); one outcome per trial, in order.

    Args:
        trials: What to run.
        cache: Prepared experiments to reuse (a sweep worker keeps one per
            process); a new one by default.
        strict: Raise the first error (bad input, a failing batch) instead
            of recording it; nothing is simulated when a trial cannot start.
        progress: See :func:`execute`.

    Raises:
        ToolkitError: with ``strict``, a trial that cannot start or run.
    """
    return execute(plan_trials(trials, cache, strict), strict, progress)


def execute(
    plan: Plan, strict: bool = False, progress: GroupProgress | None = None
) -> list[Outcome]:
    """Simulate and evaluate a plan's trials; one outcome per trial, in order.

    Args:
        plan: From :func:`plan_trials`.
        strict: Raise a group's error instead of recording it per trial.
        progress: Called with the trials of each group before it runs; returns
            the simulator's progress callback for that group (or None).
    """
    trials = plan.trials
    outcomes = {i: Outcome(trials[i], None, error) for i, error in plan.failed.items()}
    for group in _groups(plan.ready):
        callback = progress([trials[g.index] for g in group]) if progress else None
        try:
            runs = _simulate_group(group, callback)
        except Exception as err:  # recorded per trial
            if strict:
                raise
            for g in group:
                outcomes[g.index] = Outcome(trials[g.index], None, _describe(err))
            continue
        for g, done in zip(group, runs):
            trial, size = trials[g.index], len(group)
            outcomes[g.index] = Outcome(trial, done, None, size, g.warning)
    return [outcomes[i] for i in range(len(trials))]
