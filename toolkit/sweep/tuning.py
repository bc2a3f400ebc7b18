"""Gain tuning by differential evolution, each population simulated as one batch.

:func:`tune` minimises one metric of the results table (``rmse.x`` by
default) over box bounds on per-joint gains of one controller (a scalar per
key, applied to every joint), with scipy's ``differential_evolution`` in
its vectorized form: every generation's population is one
:func:`~toolkit.sim.simulate_batch` call on a reference prepared once.
A member whose run diverges, or whose law is undefined at t = 0, costs
:data:`PENALTY`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from ..cli.parsing import apply_overrides, gain_keys
from ..control.registry import ALIASES, controller_class
from ..exceptions import InvalidParameter, ToolkitError
from ..sim.batch import BatchRun, simulate_batch
from ..study.experiment import Run, prepare
from ..study.metrics import evaluate
from ..study.report import result_entry
from .results import flatten_entry
from .spec import SweepSpec

#: Cost of a member that diverges or cannot start.
PENALTY = 1e6


@dataclass(frozen=True)
class Bound:
    """Search interval of one gain.

    Attributes:
        key: A per-joint gain key of the tuned controller (``smc.k2``).
        low: Lower bound, in the gain's units.
        high: Upper bound, above ``low``.
    """

    key: str
    low: float
    high: float

    def __post_init__(self):
        """Validate: finite, ordered bounds."""
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise InvalidParameter(f"--tune {self.key}: bounds must be finite")
        if not self.low < self.high:
            raise InvalidParameter(
                f"--tune {self.key}: need LOW < HIGH, got {self.low:g}:{self.high:g}"
            )

    @property
    def field(self) -> str:
        """The gains field the key names."""
        return self.key.partition(".")[2]


def parse_bound(text: str) -> Bound:
    """``KEY=LOW:HIGH`` as a :class:`Bound`.

    Raises:
        InvalidParameter: naming the option and the expected form.
    """
    key, _, interval = text.partition("=")
    low, _, high = interval.partition(":")
    try:
        bounds = float(low), float(high)
    except ValueError:
        raise InvalidParameter(
            f"--tune expects KEY=LOW:HIGH (numbers), got '{text}'"
        ) from None
    return Bound(key.strip(), *bounds)


@dataclass(frozen=True)
class TuningSpec:
    """What to tune: one controller's gains within bounds, on one scenario.

    Attributes:
        sweep: Robot, the one controller, and the ``--set`` assignments.
        bounds: One interval per tuned gain, distinct per-joint gain keys of
            that controller.
        metric: Column to minimise (``rmse.x``, ``max_error.q1``, ...).
        popsize: Population per generation is ``popsize`` × len(bounds).
        maxiter: Generations at most.
        seed: Seed of the evolution.
    """

    sweep: SweepSpec
    bounds: tuple[Bound, ...]
    metric: str = "rmse.x"
    popsize: int = 8
    maxiter: int = 10
    seed: int = 0

    def __post_init__(self):
        """Validate: one controller, tunable keys, positive sizes."""
        if len(self.sweep.controllers) != 1 or self.sweep.axes:
            raise InvalidParameter("tuning takes one controller and no --grid axes")
        name = controller_class(self.controller).name
        tunable = {
            f"{name}.{f.name}"
            for f in fields(controller_class(name).gains_type)
            if f.metadata.get("kind") in ("positive", "fraction")
        }
        bounds = tuple(self.bounds)
        if not bounds:
            raise InvalidParameter("give at least one --tune KEY=LOW:HIGH")
        keys = [b.key for b in bounds]
        for key in keys:
            group, _, rest = key.partition(".")
            if f"{ALIASES.get(group, group)}.{rest}" not in tunable:
                kind = "unknown key" if key not in gain_keys() else "not tunable"
                raise InvalidParameter(
                    f"--tune {key}: {kind} for {name}; tunable: "
                    f"{', '.join(sorted(tunable))}"
                )
        if len(set(keys)) != len(keys):
            raise InvalidParameter(f"--tune: key given twice in {', '.join(keys)}")
        for name_, value in (("popsize", self.popsize), ("maxiter", self.maxiter)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidParameter(f"--{name_} must be an integer >= 1")
        object.__setattr__(self, "bounds", bounds)

    @property
    def controller(self) -> str:
        """The tuned controller's name."""
        return self.sweep.controllers[0]


@dataclass(frozen=True)
class TuningResult:
    """The outcome of :func:`tune`.

    Attributes:
        best: Best value per tuned key.
        cost: The metric at ``best`` (:data:`PENALTY` if every member failed).
        evaluations: Runs simulated.
        generations: Batches simulated (one per population).
        assignments: ``KEY=VALUE`` of the best gains, for ``--set``.
    """

    best: dict[str, float]
    cost: float
    evaluations: int
    generations: int
    assignments: tuple[str, ...]


def tune(
    spec: TuningSpec, on_generation: Callable[[int, float], None] | None = None
) -> TuningResult:
    """Minimise ``spec.metric`` over the bounds; see the module docstring.

    Args:
        spec: What to tune.
        on_generation: Called as on_generation(batches_done, best_cost).

    Raises:
        ToolkitError: the scenario does not prepare (bad robot, unreachable
            circle, ...).
    """
    from scipy.optimize import differential_evolution

    scenario = apply_overrides(spec.sweep.base_scenario(), spec.sweep.fixed)
    experiment = prepare(scenario)
    name = spec.controller
    cls = controller_class(name)
    base = scenario.gains_for(name)
    model = experiment.model
    substeps = scenario.timing.substeps
    counts = {"runs": 0, "batches": 0}
    best = {"cost": math.inf}

    def costs(x: np.ndarray) -> np.ndarray:
        """Metric of each member, x of shape (len(bounds), S) -> (S,)."""
        members = x.shape[1]
        out = np.full(members, PENALTY)
        runs, rows = [], []
        for j in range(members):
            changes = {b.field: float(x[i, j]) for i, b in enumerate(spec.bounds)}
            try:
                gains = dataclasses.replace(base, **changes)
                controller = cls(model, gains)
                controller.check_initial_state(
                    controller.error(experiment.q0, experiment.reference.q[0]),
                    experiment.v0 - experiment.reference.v[0],
                )
            except ToolkitError:
                continue
            runs.append(
                BatchRun(
                    gains,
                    experiment.q0,
                    experiment.v0,
                    experiment.reference,
                    experiment.plant,
                )
            )
            rows.append(j)
        if runs:
            results = simulate_batch(cls, model, runs, substeps=substeps)
            counts["runs"] += len(runs)
            for j, result in zip(rows, results):
                if result.diverged:
                    continue
                metrics = evaluate(result, model, scenario.axes)
                value = flatten_entry(result_entry(Run(result, metrics))).get(
                    spec.metric
                )
                if value is not None and math.isfinite(value):
                    out[j] = value
        counts["batches"] += 1
        best["cost"] = min(best["cost"], float(out.min()))
        if on_generation is not None:
            on_generation(counts["batches"], best["cost"])
        return out

    result = differential_evolution(
        costs,
        [(b.low, b.high) for b in spec.bounds],
        popsize=spec.popsize,
        maxiter=spec.maxiter,
        seed=spec.seed,
        polish=False,
        vectorized=True,
        updating="deferred",
    )
    values = {b.key: float(v) for b, v in zip(spec.bounds, np.atleast_1d(result.x))}
    return TuningResult(
        best=values,
        cost=float(result.fun),
        evaluations=counts["runs"],
        generations=counts["batches"],
        assignments=tuple(f"{k}={v!r}" for k, v in values.items()),
    )
