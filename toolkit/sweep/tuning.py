"""Gain tuning by differential evolution, each population run as sweep chunks.

:func:`tune` minimises an objective over box bounds on per-joint gains of
one controller (a scalar per key, applied to every joint), with scipy's
``differential_evolution`` in its vectorized form. Every generation's
population (× the Monte Carlo conditions, for robust tuning) is one set of
runs, split into chunks of the batched simulator and run by
:func:`~toolkit.sweep.execute`: in this process or spread over Dask
workers. Members are typed values (a float per key, applied to every joint):
the command line writes them as ``--set`` text that round-trips, so a tuned
member is exactly what ``circle_tracking.py --set ...`` runs.

Objective: a column of the results table (``rmse.ee`` by default, the
Cartesian RMSE, see :data:`~toolkit.sweep.results.EE_RMSE`), plus
``chattering_weight`` × the mean chattering index over the joints.
``settling_time_s`` of a run that never settles counts as its duration plus
its ``rmse.ee`` (a tie-breaker between unsettled runs).

Constraints: the run starts (PPSMC inside its bound at t = 0), does not
diverge, has no bound violation (PPSMC), and its peak |τ| stays within the
torque budget (``torque_limit``, or the URDF effort limits with
``saturate``; the simulation saturates there too, so with the same limit
the budget binds through the saturation). A violated run costs
:data:`PENALTY` × (1 + v), v >= 1 growing with the violation (see
:func:`run_cost`): finite and ordered, so the evolution still ranks
infeasible members and moves towards feasibility.

The disturbance observer: an observed law (``smc+dob``) is tuned on the
law's own keys (``smc.k2``, as the sweep and ``--set`` spell them) and the
observer's gain ``observer.gain`` [1/s] (L Ts < 1 is checked at every
corner of the bounds before any run). ``observer.gain`` tuned, fixed or drawn
for a law without the observer is refused (it would change nothing).

Robust tuning: with Monte Carlo conditions (``SweepSpec.distributions``),
a member's cost is the worst (``quantile=None``) or the ``quantile`` of its
costs over the N drawn conditions (penalties included).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..control.observer import SUFFIX
from ..control.registry import controller_class
from ..exceptions import InvalidParameter
from ..sim.simulation import torque_limits
from ..study.parameters import parameter, parameters, with_parameters
from ..study.scenario import robot_model
from .chunks import make_chunks
from .execution import execute
from .results import EE_RMSE, numeric_metrics, per_joint
from .spec import SweepPoint, SweepSpec

#: Scale of the cost of a member that violates a constraint.
PENALTY = 1e6

#: Violation (v in PENALTY × (1 + v)) of a run that cannot start.
V_FAILED = 1000.0

#: Distance to a search bound, relative to its interval, flagged "on bound"
#: (differential evolution redraws a member that leaves the box rather than
#: clipping it, so a best value pressed against a bound lands near it).
BOUND_TOLERANCE = 0.01

#: Relative tolerance of the torque budget (saturated torques sit on it).
TORQUE_TOLERANCE = 1e-9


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
        low, high = float(self.low), float(self.high)
        if not (math.isfinite(low) and math.isfinite(high)):
            raise InvalidParameter(f"{self.key}: bounds must be finite")
        if not low < high:
            raise InvalidParameter(f"{self.key}: need LOW < HIGH, got {low:g}:{high:g}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    @property
    def field(self) -> str:
        """The gains field the key names."""
        return self.key.partition(".")[2]


#: The observer's gain key, tunable for an observed law (``smc+dob``).
OBSERVER_GAIN = "observer.gain"


def law_name(controller: str) -> str:
    """The canonical name of the law itself (``smc+dob`` -> ``smc``)."""
    return controller_class(controller).name.removesuffix(SUFFIX)


def observed(controller: str) -> bool:
    """Whether the controller runs with the disturbance observer."""
    return controller_class(controller).name.endswith(SUFFIX)


def tunable_keys(controller: str) -> set[str]:
    """The keys a tuning of ``controller`` may vary.

    The law's per-joint gains (``smc.k2``), and ``observer.gain`` for an
    observed law (``smc+dob``).
    """
    name = law_name(controller)
    keys = {
        f"{name}.{f.name}"
        for f in fields(controller_class(name).gains_type)
        if f.metadata.get("kind") in ("positive", "fraction")
    }
    return keys | {OBSERVER_GAIN} if observed(controller) else keys


#: The valid range of a tunable gain, by its field kind (open intervals).
RANGES = {"positive": (0.0, math.inf), "fraction": (0.0, 1.0)}


def valid_range(key: str) -> tuple[float, float]:
    """The open interval a tunable gain's values must lie in.

    ``observer.gain`` is positive here; its upper limit 1/Ts depends on the
    scenario (checked by the evaluator at the bounds' corners).
    """
    p = parameter(key)
    if p.key == OBSERVER_GAIN:
        return RANGES["positive"]
    assert p.controller is not None  # a tunable key is a gain
    kind = next(
        f.metadata["kind"]
        for f in fields(controller_class(p.controller).gains_type)
        if f.name == p.name
    )
    return RANGES[kind]


def _check_range(bound: Bound) -> None:
    low, high = valid_range(bound.key)
    if not (low < bound.low and bound.high < high):
        shown = f"({low:g}, {high:g})"
        raise InvalidParameter(
            f"{bound.key}={bound.low:g}:{bound.high:g}: outside the gain's valid "
            f"range {shown}; give bounds inside it"
        )


def _canonical(key: str) -> str | None:
    """A key as :func:`tunable_keys` spells it, or None for an unknown key."""
    p = parameters().get(key)
    if p is None:
        return None
    if p.controller is None:
        return p.key
    return f"{controller_class(p.controller).name}.{p.name}"


def _check_observer(name: str, bounds: tuple[Bound, ...], sweep: SweepSpec) -> None:
    """``observer.gain`` only with a law that has the observer."""
    if observed(name):
        return
    given = [
        ("tuned", [b.key for b in bounds]),
        ("fixed", [key for key, _ in sweep.fixed]),
        ("drawn", list(sweep.sampled_keys)),
    ]
    for how, keys in given:
        if any(_canonical(k) == OBSERVER_GAIN for k in keys):
            raise InvalidParameter(
                f"{OBSERVER_GAIN} is {how}, but {name} runs without the disturbance "
                f"observer; tune {name}{SUFFIX} (the law with it) or drop the key"
            )


def _check_bounds(name: str, bounds: tuple[Bound, ...], sweep: SweepSpec) -> None:
    """Distinct tunable keys of the controller, neither fixed nor drawn."""
    if not bounds:
        raise InvalidParameter("give at least one gain to tune")
    _check_observer(name, bounds, sweep)
    tunable = tunable_keys(name)
    keys = [b.key for b in bounds]
    for key in keys:
        if _canonical(key) not in tunable:
            p = parameters().get(key)
            kind = (
                "unknown key"
                if p is None or p.part not in ("gains", "observer")
                else "not tunable"
            )
            raise InvalidParameter(
                f"{key}: {kind} for {name}; tunable: {', '.join(sorted(tunable))}"
            )
    if len({_canonical(k) for k in keys}) != len(keys):
        raise InvalidParameter(f"tuned key given twice in {', '.join(keys)}")
    for bound in bounds:
        _check_range(bound)
    fixed = {key for key, _ in sweep.fixed}
    for key in keys:
        if key in fixed or key in sweep.sampled_keys:
            raise InvalidParameter(f"{key}: tuned, and also fixed or drawn")
    if "scenario.torque_limit" in fixed or "scenario.saturate" in fixed:
        raise InvalidParameter(
            "tuning: give the budget as the tuning's torque_limit or saturate, "
            "not as scenario.torque_limit/saturate (it is also a constraint)"
        )


def _check_settings(spec: TuningSpec) -> None:
    """Positive sizes, a sound weight, budget and quantile."""
    for name, value in (("popsize", spec.popsize), ("maxiter", spec.maxiter)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise InvalidParameter(f"{name} must be an integer >= 1")
    weight = float(spec.chattering_weight)
    if not (math.isfinite(weight) and weight >= 0):
        raise InvalidParameter(
            f"chattering_weight must be finite and >= 0, got {weight:g}"
        )
    if spec.torque_limit is not None:
        limit = float(spec.torque_limit)
        if not (math.isfinite(limit) and limit > 0):
            raise InvalidParameter(
                f"torque_limit must be positive and finite, got {limit:g}"
            )
    if spec.quantile is not None and not 0 < spec.quantile <= 1:
        raise InvalidParameter(f"quantile must be in (0, 1], got {spec.quantile:g}")
    tol = float(spec.tol)
    if not (math.isfinite(tol) and tol >= 0):
        raise InvalidParameter(f"tol must be finite and >= 0, got {tol:g}")


@dataclass(frozen=True)
class TuningSpec:
    """What to tune: one controller's gains within bounds, under constraints.

    Attributes:
        sweep: Robot, the one controller, the fixed values, and
            optionally the Monte Carlo conditions (``distributions``,
            ``samples``, ``seed``) of robust tuning.
        bounds: One interval per tuned gain, distinct per-joint gain keys of
            that controller.
        metric: Column to minimise (``rmse.ee``, ``rmse.x``,
            ``settling_time_s``, ``max_error.q1``, ...).
        popsize: Population per generation is ``popsize`` × len(bounds).
        maxiter: Populations simulated at most, the initial one included
            (scipy's ``maxiter`` is one less: it does not count the initial
            population).
        seed: Seed of the evolution.
        chattering_weight: Weight of the mean chattering index [N m/s] added
            to the metric, in [metric unit / (N m/s)]; 0 for none.
        torque_limit: Torque budget [N m] (every joint): the simulation
            saturates there, and peak |τ| <= it is a constraint.
        saturate: Saturate at the URDF effort limits and constrain peak |τ|
            to them (when ``torque_limit`` is None).
        quantile: Robust cost over the conditions: None for the worst case,
            else this quantile (0 < Q <= 1).
        clip: Saturate the simulation at the budget (default); False only
            constrains the commanded peak |τ| to it (gains that never
            saturate, e.g. presets within the URDF effort limits).
        tol: Relative tolerance of the evolution's stop test (scipy's
            ``tol``: it stops once the spread of the population's costs is
            within ``tol`` x their mean); 0 simulates all ``maxiter``
            populations.
    """

    sweep: SweepSpec
    bounds: tuple[Bound, ...]
    metric: str = EE_RMSE
    popsize: int = 8
    maxiter: int = 10
    seed: int = 0
    chattering_weight: float = 0.0
    torque_limit: float | None = None
    saturate: bool = False
    quantile: float | None = None
    clip: bool = True
    tol: float = 0.01

    def __post_init__(self):
        """Validate: one controller, tunable keys, positive sizes."""
        if len(self.sweep.controllers) != 1 or self.sweep.axes:
            raise InvalidParameter("tuning takes one controller and no grid axes")
        bounds = tuple(self.bounds)
        _check_bounds(controller_class(self.controller).name, bounds, self.sweep)
        _check_settings(self)
        object.__setattr__(self, "bounds", bounds)

    @property
    def controller(self) -> str:
        """The tuned controller's name."""
        return self.sweep.controllers[0]

    @property
    def budget(self) -> tuple[tuple[str, Any], ...]:
        """The ``(key, value)`` pairs of the torque budget (saturation)."""
        if not self.clip:
            return ()
        if self.torque_limit is not None:
            return (("scenario.torque_limit", (float(self.torque_limit),)),)
        if self.saturate:
            return (("scenario.saturate", True),)
        return ()

    def simulated(self) -> SweepSpec:
        """The sweep every member runs in: ``sweep`` with the budget's saturation."""
        return dataclasses.replace(self.sweep, fixed=(*self.sweep.fixed, *self.budget))

    def assignments(self, x: Iterable[float]) -> tuple[tuple[str, Any], ...]:
        """A member's gains as typed ``(key, value)`` pairs, per bound."""
        return tuple(
            (b.key, parameter(b.key).check(float(v))) for b, v in zip(self.bounds, x)
        )


@dataclass(frozen=True)
class TuningResult:
    """The outcome of :func:`tune`.

    Attributes:
        best: Best value per tuned key.
        cost: The objective at ``best`` (>= :data:`PENALTY` if infeasible).
        feasible: Whether ``best`` satisfies every constraint on every
            condition.
        evaluations: Runs simulated.
        generations: Populations simulated (the initial one included).
        assignments: The best gains as typed ``(key, value)`` pairs.
    """

    best: dict[str, float]
    cost: float
    feasible: bool
    evaluations: int
    generations: int
    assignments: tuple[tuple[str, Any], ...]

    def on_bound(self, spec: TuningSpec) -> list[str]:
        """Tuned keys whose best value sits on its search bound.

        Within :data:`BOUND_TOLERANCE` of the interval's width: the optimum
        may lie outside the interval.
        """
        return [
            b.key
            for b in spec.bounds
            if min(self.best[b.key] - b.low, b.high - self.best[b.key])
            <= BOUND_TOLERANCE * (b.high - b.low)
        ]


def limits_of(spec: TuningSpec) -> np.ndarray | None:
    """The torque budget per joint [N m], or None without one."""
    scenario = spec.sweep.base_scenario()
    nv = robot_model(scenario.robot).nv
    if spec.torque_limit is not None:
        return np.full(nv, float(spec.torque_limit))
    if spec.saturate:
        return torque_limits(robot_model(scenario.robot).effort_limits, nv)
    return None


def violation(row: dict[str, Any], limits: np.ndarray | None, duration: float) -> float:
    """How much a run violates the constraints: 0 when it satisfies them.

    Ordered from the worst: cannot start (:data:`V_FAILED`); diverged at t_d
    (100 to 200, earlier is worse); otherwise the sum of a bound term
    (1 + n / (n + 1000) for n violating samples) and a torque term
    (1 + peak/limit - 1 above the budget, worst joint).
    """
    if row["status"] == "failed":
        return V_FAILED
    if row["status"] == "diverged":
        at = row.get("diverged_at_s") or 0.0
        return 100.0 + 100.0 * (1.0 - min(at / duration, 1.0))
    v = 0.0
    count = row.get("bound_violations") or 0
    if count > 0:
        v += 1.0 + count / (count + 1000.0)
    if limits is not None:
        ratio = float(np.max(per_joint(row, "peak_torque", len(limits)) / limits))
        if ratio > 1.0 + TORQUE_TOLERANCE:
            v += ratio
    return v


def objective(
    row: dict[str, Any],
    metric: str,
    weight: float,
    duration: float,
    nv: int | None = None,
) -> float:
    """The objective of a feasible run (see the module docstring).

    ``nv`` is the number of joints whose chattering the weight adds (None:
    as many as the row has).
    """
    value = row.get(metric)
    if value is None and metric == "settling_time_s":
        value = duration + row[EE_RMSE]
    if value is None or not math.isfinite(value):
        return PENALTY * 2.0
    if weight:
        if nv is None:
            nv = sum(k.startswith("chattering_index.") for k in row)
        value += weight * float(np.mean(per_joint(row, "chattering_index", nv)))
    return float(value)


def run_cost(
    row: dict[str, Any],
    spec: TuningSpec,
    limits: np.ndarray | None,
    duration: float,
    nv: int | None = None,
) -> float:
    """One run's cost: its objective, or PENALTY × (1 + violation)."""
    v = violation(row, limits, duration)
    if v > 0:
        return PENALTY * (1.0 + v)
    return objective(row, spec.metric, spec.chattering_weight, duration, nv)


def aggregate(costs: np.ndarray, quantile: float | None) -> float:
    """A member's cost over its conditions: worst case or a quantile."""
    if quantile is None:
        return float(np.max(costs))
    return float(np.quantile(costs, quantile, method="inverted_cdf"))


#: Called after each generation with (generation, best cost so far,
#: feasible members in it, members in it).
OnGeneration = Callable[[int, float, int, int], None]


class Evaluator:
    """Members' costs through sweep chunks (one population = one set of runs).

    Args:
        spec: What is tuned.
        client: A Dask client, or None to run in this process.
        chunk_size: Most runs per chunk; None: the population split evenly
            over the client's workers (one chunk in this process).
    """

    def __init__(
        self, spec: TuningSpec, client: Any = None, chunk_size: int | None = None
    ):
        """Prepare the base scenario, the conditions and the budget."""
        self.spec = spec
        self.sweep = spec.simulated()
        self.base = self.sweep.base_scenario()
        self.duration = with_parameters(self.base, self.sweep.fixed).timing.duration
        self.nv = robot_model(self.base.robot).nv
        self.limits = limits_of(spec)
        self.client = client
        self.chunk_size = chunk_size
        self.draws = (
            self.sweep.draws(spec.controller) if self.sweep.monte_carlo else [()]
        )
        self.runs = 0
        self._check_metric()
        self._check_corners()

    def _check_metric(self) -> None:
        """The metric is a numeric metric of this arm (before any run)."""
        metrics = numeric_metrics(list(self.base.axes), self.nv)
        if self.spec.metric not in metrics:
            raise InvalidParameter(
                f"metric {self.spec.metric}: not a numeric metric of this arm; "
                f"metrics: {', '.join(metrics)}"
            )

    def _check_corners(self) -> None:
        """Every bound's ends apply to the gains (a cross-gain rule included).

        The controller's gains are built at each corner too, which checks the
        observer's L Ts < 1 for an observed law.

        Raises:
            ParameterError: an end the gains refuse, naming its key.
            InvalidParameter: an observer gain too high for the period.
        """
        for corner in itertools.product(*((b.low, b.high) for b in self.spec.bounds)):
            scenario = with_parameters(
                self.base, (*self.sweep.fixed, *self.spec.assignments(corner))
            )
            scenario.gains_for(self.spec.controller)

    def _chunk_size(self, count: int) -> int:
        if self.chunk_size is not None:
            return self.chunk_size
        workers = 1
        if self.client is not None:
            workers = max(len(self.client.scheduler_info()["workers"]), 1)
        return max(math.ceil(count / workers), 1)

    def rows(self, members: Iterable[Iterable[float]]) -> list[list[dict]]:
        """The rows of each member, one per condition, in condition order."""
        return self.rows_of([self.spec.assignments(x) for x in members])

    def rows_of(
        self,
        gains_list: Sequence[tuple[tuple[str, Any], ...]],
        nominal: bool = False,
    ) -> list[list[dict]]:
        """The rows of each set of ``(key, value)`` gains, one per condition.

        With ``nominal`` the conditions are not drawn: one row each, on the
        fixed values alone.
        """
        runs: list[SweepPoint] = []
        sweep = self.sweep
        draws = [()] if nominal else self.draws
        monte_carlo = sweep.monte_carlo and not nominal
        for gains in gains_list:
            for i, drawn in enumerate(draws):
                values = (*gains, *drawn)
                sample = i if monte_carlo else None
                run_id = sweep.run_id(self.spec.controller, values, sample)
                runs.append(
                    SweepPoint(len(runs), run_id, self.spec.controller, values, sample)
                )
        chunks = make_chunks(sweep, self.base, runs, self._chunk_size(len(runs)))
        by_index: dict[int, dict] = {}

        def on_chunk(chunk, rows):
            for run, row in zip(chunk.runs, rows):
                by_index[run.index] = row

        execute(chunks, on_chunk, self.client)
        self.runs += len(runs)
        n = len(draws)
        return [[by_index[j * n + i] for i in range(n)] for j in range(len(gains_list))]

    def cost(self, rows: Sequence[dict]) -> float:
        """A member's cost from its rows over the conditions."""
        costs = [
            run_cost(r, self.spec, self.limits, self.duration, self.nv) for r in rows
        ]
        return aggregate(np.array(costs), self.spec.quantile)

    def costs(self, members: Iterable[Iterable[float]]) -> np.ndarray:
        """Each member's aggregated cost."""
        return np.array([self.cost(rows) for rows in self.rows(members)])


def tune(
    spec: TuningSpec,
    on_generation: OnGeneration | None = None,
    client: Any = None,
    chunk_size: int | None = None,
) -> TuningResult:
    """Minimise the objective over the bounds; see the module docstring.

    Args:
        spec: What to tune.
        on_generation: Called after each population (see :data:`OnGeneration`).
        client: A Dask client to spread each population over, or None to run
            it in this process.
        chunk_size: Most runs per chunk (default: the population split
            evenly over the workers).

    The result depends only on ``spec`` (and the chunking, through the
    batches' floating-point order): the same seed gives the same gains.

    Raises:
        ToolkitError: the scenario does not prepare (bad robot, unreachable
            circle, ...), or a bad value.
    """
    from scipy.optimize import differential_evolution

    evaluator = Evaluator(spec, client, chunk_size)
    generations = [0]
    best = [math.inf]

    def costs(x: np.ndarray) -> np.ndarray:
        """Cost of each member, x of shape (len(bounds), S) -> (S,)."""
        out = evaluator.costs(x.T)
        generations[0] += 1
        best[0] = min(best[0], float(out.min()))
        if on_generation is not None:
            feasible = int(np.sum(out < PENALTY))
            on_generation(generations[0], best[0], feasible, len(out))
        return out

    result = differential_evolution(
        costs,
        [(b.low, b.high) for b in spec.bounds],
        popsize=spec.popsize,
        maxiter=spec.maxiter - 1,  # scipy does not count the initial population
        seed=spec.seed,
        tol=spec.tol,
        polish=False,
        vectorized=True,
        updating="deferred",
    )
    x = np.atleast_1d(result.x)
    return TuningResult(
        best={b.key: float(v) for b, v in zip(spec.bounds, x)},
        cost=float(result.fun),
        feasible=bool(result.fun < PENALTY),
        evaluations=evaluator.runs,
        generations=generations[0],
        assignments=spec.assignments(x),
    )
