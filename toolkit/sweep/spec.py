"""What a sweep runs: controllers × a grid of typed parameter values.

A :class:`SweepSpec` names the robot, the controllers, the typed values every
run shares (``fixed``) and the axes of the grid (:class:`Axis`: one
parameter key of :mod:`toolkit.study.parameters` and its values). Values are
typed (``(5.0, 8.0)`` for a per-joint gain, ``0.08`` for a radius, a
:data:`~toolkit.sim.disturbances.DisturbanceValue`): they are checked by the
schema when the spec is built, shipped to workers as they are, and
:func:`scenario_of` applies them with
:func:`~toolkit.study.parameters.with_parameters`. No text is parsed here
(the command line does that, :mod:`toolkit.cli.grammar`).

Monte Carlo: each :class:`Sample` names a numeric key and a distribution
(uniform on [a, b], normal with mean a and std b, log-uniform on [a, b]);
with ``samples=N`` every grid point runs N draws. Draw ``i`` of key ``k``
comes from its own stream, seeded by ``(seed, i, k)``: the same spec gives
the same values, whatever the order of the keys or the grid, and every grid
point and controller sees the same N conditions (common random numbers, so
differences between them are not sampling noise). Integer keys
(``scenario.seed``, ``scenario.substeps``) are drawn as integers.

A run's id is a hash of the robot's contents (the URDF's bytes, tracked
frame, locked joints: not its path), the controller and the canonical form
of its values in order (:func:`~toolkit.study.parameters.canonical`; drawn
values included, and the draw's index in a Monte Carlo sweep): the same
spec gives the same ids, which is what makes a sweep resumable, and an
edited URDF gives new ones. :func:`spec_document` is the spec as JSON
(``sweep.json``, :data:`FORMAT`), from which the same spec reads back.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.observer import SUFFIX
from ..control.registry import controller_class
from ..exceptions import InvalidParameter
from ..robot.source import resolve_robot
from ..study.parameters import (
    IDLE_DECIDED_BY,
    ParameterError,
    canonical,
    canonical_text,
    idle_keys,
    pairs,
    parameter,
    shown,
    with_parameters,
)
from ..study.scenario import Scenario, robot_scenario

#: Most runs a sweep may hold.
MAX_RUNS = 1_000_000

#: Version of the results a sweep writes (``sweep.json``'s ``format``): 2 has
#: typed parameter columns and run ids of the robot's contents.
FORMAT = 2


def _gains_owner(key: str) -> str | None:
    """The controller whose gains a key sets, or None (circle, scenario)."""
    owner = parameter(key).controller
    return None if owner is None else controller_class(owner).name


def _concerns(key: str, controller: str) -> bool:
    """Whether a key can change a controller's runs.

    Not another law's gains (an observed ``smc+dob`` takes ``smc.*``), and
    ``observer.*`` only for a law with the disturbance observer.
    """
    name = controller_class(controller).name
    if parameter(key).part == "observer":
        return name.endswith(SUFFIX)
    return _gains_owner(key) in (None, name.removesuffix(SUFFIX))


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: a parameter key and the typed values it takes.

    Attributes:
        key: A parameter key (``smc.k2``, ``circle.radius``, ...).
        values: Its values, at least one, no repeats (checked and converted
            by the key's kind: a vector becomes a tuple of floats).
    """

    key: str
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        """Validate: a known key, non-empty distinct values of its kind."""
        p = parameter(self.key)
        values = tuple(p.check(v) for v in _sequence(self.values, self.key, "values"))
        if not values:
            raise InvalidParameter(f"{self.key}: give at least one value")
        seen: set[str] = set()
        for value in values:
            text = canonical_text(value)
            if text in seen:
                raise InvalidParameter(f"{self.key}: repeated value {shown(value)}")
            seen.add(text)
        object.__setattr__(self, "values", values)


def spaced(
    start: float, stop: float, count: int, log: bool = False
) -> tuple[float, ...]:
    """``count`` evenly (``log``: log-) spaced numbers from start to stop.

    Interior points are rounded to 12 significant digits, so that 1 to 100
    in 3 gives 10.0, not 10.000000000000002; the ends are ``start`` and
    ``stop`` exactly (rounding them changed a bound of 13 or more digits).

    Raises:
        InvalidParameter: bounds not finite (not positive with ``log``),
            count below 1, or above :data:`MAX_RUNS` (refused from the
            count, before any value is made).
    """
    for name, bound in (("start", start), ("stop", stop)):
        if isinstance(bound, (bool, np.bool_)) or not isinstance(
            bound, (int, float, np.integer, np.floating)
        ):
            raise InvalidParameter(f"{name} must be a number, got {bound!r}")
    if isinstance(count, (bool, np.bool_)) or not isinstance(count, (int, np.integer)):
        raise InvalidParameter(f"N must be an integer, got {count!r}")
    if count > MAX_RUNS:
        raise InvalidParameter(
            f"N = {count} values is more than a sweep may hold ({MAX_RUNS} runs)"
        )
    ok = math.isfinite(start) and math.isfinite(stop) and count >= 1
    if log:
        ok = ok and start > 0 and stop > 0
    if not ok:
        raise InvalidParameter(
            f"needs finite {'positive ' if log else ''}bounds and N >= 1"
        )
    points = (
        np.geomspace(start, stop, count) if log else np.linspace(start, stop, count)
    )
    values = [float(f"{x:.12g}") for x in points]
    values[0] = float(start)  # the ends as given
    if count > 1:
        values[-1] = float(stop)
    return tuple(values)


#: Distributions a :class:`Sample` may name, with the meaning of (a, b).
DISTRIBUTIONS = {
    "uniform": ("LO", "HI"),
    "normal": ("MEAN", "STD"),
    "loguniform": ("LO", "HI"),
}


def _check_distribution(key: str, distribution: str, a: float, b: float) -> None:
    where = key
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InvalidParameter(f"{where}: parameters must be finite")
    if distribution == "normal":
        if b < 0:
            raise InvalidParameter(f"{where}: STD must be >= 0, got {b:g}")
    elif not a < b:
        raise InvalidParameter(f"{where}: need LO < HI, got {a:g}:{b:g}")
    elif distribution == "loguniform" and a <= 0:
        raise InvalidParameter(f"{where}: loguniform needs LO > 0, got {a:g}")


@dataclass(frozen=True)
class Sample:
    """One Monte Carlo key: a parameter key and the distribution it is drawn from.

    Attributes:
        key: A numeric key (a number, an integer, or a per-joint vector,
            which gets one drawn value for every joint).
        distribution: ``uniform``, ``normal`` or ``loguniform``.
        a: LO (uniform, loguniform) or MEAN (normal).
        b: HI (uniform, loguniform) or STD (normal).
    """

    key: str
    distribution: str
    a: float
    b: float

    def __post_init__(self):
        """Validate: a numeric key, a known distribution, sound parameters."""
        p = parameter(self.key)
        if not p.numeric:
            raise InvalidParameter(
                f"{self.key}: cannot be sampled (takes {p.kind} values); "
                "numeric keys only"
            )
        if not isinstance(self.distribution, str) or (
            self.distribution not in DISTRIBUTIONS
        ):
            raise InvalidParameter(
                f"{self.key}: unknown distribution {self.distribution!r}; use "
                f"{', '.join(DISTRIBUTIONS)}"
            )
        for name, given in (("a", self.a), ("b", self.b)):
            if isinstance(given, (bool, np.bool_)) or not isinstance(
                given, (int, float, np.integer, np.floating)
            ):
                raise InvalidParameter(
                    f"{self.key}: the distribution's {name} must be a number, "
                    f"got {given!r}"
                )
        a, b = float(self.a), float(self.b)
        _check_distribution(self.key, self.distribution, a, b)
        if self.integer and self.distribution != "normal":
            if math.floor(b) < math.ceil(a):
                raise InvalidParameter(
                    f"{self.key}: no integer between {a:g} and {b:g}"
                )
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def integer(self) -> bool:
        """Whether the key takes integers (its draws are integers)."""
        return parameter(self.key).kind == "integer"

    def draw(self, seed: int, index: int) -> Any:
        """Draw ``index`` of this key under ``seed``, as the key's typed value.

        The stream is seeded by (seed, index, CRC-32 of the key): a draw does
        not depend on the other keys or on the order anything is listed in.
        """
        tag = zlib.crc32(self.key.encode())
        rng = np.random.default_rng([seed, index, tag])
        p = parameter(self.key)
        if self.integer and self.distribution == "uniform":
            lo, hi = math.ceil(self.a), math.floor(self.b)
            return int(rng.integers(lo, hi, endpoint=True))
        if self.distribution == "uniform":
            x = rng.uniform(self.a, self.b)
        elif self.distribution == "normal":
            x = rng.normal(self.a, self.b)
        else:
            x = math.exp(rng.uniform(math.log(self.a), math.log(self.b)))
        if self.integer:
            return int(round(x))
        return p.check(float(x))


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep (a row of its table), as typed values any worker applies.

    What it gives when run is a :class:`~toolkit.study.Run` (a result).

    Attributes:
        index: Position in the sweep's order (controllers, then the grid).
        run_id: Stable id (16 hex digits) of robot, controller, values.
        controller: Controller name.
        values: The varied ``(key, value)`` pairs of this run, in axis order,
            then the drawn ones in ``distributions`` order.
        sample: Index of the Monte Carlo draw (0 to N - 1), or None.
    """

    index: int
    run_id: str
    controller: str
    values: tuple[tuple[str, Any], ...]
    sample: int | None = None


#: The old name of :class:`SweepPoint` (for one release): "Run" names a
#: result, "spec" the sweep's plan.
RunSpec = SweepPoint


def _sequence(value: object, owner: str, name: str) -> tuple:
    """A list or tuple as a tuple (text, a number or None is not a sequence)."""
    if not isinstance(value, (tuple, list)):
        raise InvalidParameter(
            f"{owner}: {name} must be a list or tuple, got {value!r}"
        )
    return tuple(value)


def _of_type(value: object, name: str, kind: type, what: str) -> tuple:
    """A sequence whose items are all of ``kind``."""
    items = _sequence(value, "SweepSpec", name)
    for item in items:
        if not isinstance(item, kind):
            raise InvalidParameter(
                f"SweepSpec: each of {name} must be {what}, got {item!r}"
            )
    return items


def _check_controllers(controllers: tuple[str, ...]) -> None:
    """Known names, each law once (an alias is its law: ``ntsmc,nftsmc`` repeats)."""
    if not controllers:
        raise InvalidParameter("a sweep needs at least one controller")
    laws = [controller_class(name).name for name in controllers]
    if len(set(laws)) != len(laws):
        repeated = sorted({law for law in laws if laws.count(law) > 1})
        raise InvalidParameter(
            f"repeated controller in {', '.join(controllers)} ({', '.join(repeated)} "
            "given twice, an alias counts as its law); give each law once"
        )


def _distinct(keys: Sequence[str], what: str) -> None:
    if len(set(keys)) != len(keys):
        raise InvalidParameter(f"{what}: key given twice in {', '.join(keys)}")


def _check_keys(
    axes: Sequence[Axis], fixed: Sequence[tuple[str, Any]], drawn: Sequence[str]
) -> None:
    """Each key is varied, drawn or fixed: at most one of them."""
    varied = [a.key for a in axes]
    _distinct(varied, "grid")
    _distinct(drawn, "samples")
    for key, _ in fixed:
        if key in varied:
            raise InvalidParameter(f"{key}: both fixed and varied (a grid axis)")
    fixed_keys = {key for key, _ in fixed}
    for key in drawn:
        if key in varied:
            raise InvalidParameter(f"{key}: both drawn and varied (a grid axis)")
        if key in fixed_keys:
            raise InvalidParameter(f"{key}: both drawn and fixed")


def _check_concerned(keys: Sequence[str], controllers: Sequence[str]) -> None:
    """Each varied or drawn key changes the runs of at least one controller."""
    for key in keys:
        if not any(_concerns(key, c) for c in controllers):
            owner = (
                "a law with the disturbance observer (smc+dob)"
                if parameter(key).part == "observer"
                else _gains_owner(key)
            )
            raise InvalidParameter(
                f"{key} changes none of the sweep's controllers "
                f"({', '.join(controllers)}): add {owner} to them, or drop the key"
            )


def _check_counts(samples: object, seed: object, drawn: bool) -> None:
    for name, value in (("samples", samples), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidParameter(f"{name} must be an integer, got {value!r}")
    assert isinstance(samples, int) and isinstance(seed, int)  # checked above
    if samples < 1:
        raise InvalidParameter(f"samples must be >= 1, got {samples}")
    if seed < 0:
        raise InvalidParameter(f"seed must be >= 0, got {seed}")
    if samples > 1 and not drawn:
        raise InvalidParameter("more than one sample needs a key to draw")


def _fixed(values: Any) -> tuple[tuple[str, Any], ...]:
    """Fixed values as checked ``(key, value)`` pairs."""
    if not isinstance(values, Mapping):
        items = _sequence(values, "SweepSpec", "fixed")
        if not all(isinstance(i, (tuple, list)) and len(i) == 2 for i in items):
            raise InvalidParameter(
                "SweepSpec: fixed must be (key, value) pairs or a mapping, got "
                f"{values!r}"
            )
    return tuple((key, parameter(key).check(value)) for key, value in pairs(values))


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: every controller on every point of the grid.

    Attributes:
        controllers: Controller names (``smc``, ``ppsmc``, ...), no repeats.
        axes: The grid's axes; their product is the set of points (none: one
            point, the fixed scenario).
        fixed: ``(key, value)`` pairs applied to every run first, in order,
            keys distinct from the axes' (a mapping is taken too).
        robot: ``planar_2dof``, an example-robot-data arm or a URDF path.
        ee_frame: Tracked frame, or None for the robot's default.
        lock: Joints to lock, or None for the robot's default.
        package_dirs: Folders where ``package://`` meshes resolve.
        distributions: Monte Carlo keys (:class:`Sample`), distinct from the
            axes' and the fixed keys.
        samples: Draws per grid point (N >= 1) when ``distributions`` is
            given; must stay 1 without them.
        seed: Seed of the draws (an integer >= 0).
    """

    controllers: tuple[str, ...] = ("ppsmc",)
    axes: tuple[Axis, ...] = ()
    fixed: tuple[tuple[str, Any], ...] = ()
    robot: str = "planar_2dof"
    ee_frame: str | None = None
    lock: tuple[str, ...] | None = None
    package_dirs: tuple[str, ...] = ()
    distributions: tuple[Sample, ...] = ()
    samples: int = 1
    seed: int = 0

    def __post_init__(self):
        """Validate names, keys and size; no value is applied yet (see plan)."""
        set_ = object.__setattr__
        set_(
            self,
            "controllers",
            _of_type(self.controllers, "controllers", str, "a name"),
        )
        set_(self, "axes", _of_type(self.axes, "axes", Axis, "an Axis"))
        set_(self, "fixed", _fixed(self.fixed))
        set_(
            self,
            "distributions",
            _of_type(self.distributions, "distributions", Sample, "a Sample"),
        )
        set_(
            self,
            "package_dirs",
            _of_type(self.package_dirs, "package_dirs", str, "a folder"),
        )
        if self.lock is not None:
            set_(self, "lock", _of_type(self.lock, "lock", str, "a joint name"))
        for name in ("robot", "ee_frame"):
            value = getattr(self, name)
            if not (isinstance(value, str) or (value is None and name == "ee_frame")):
                raise InvalidParameter(
                    f"SweepSpec: {name} must be a name, got {value!r}"
                )
        _check_controllers(self.controllers)
        _check_keys(self.axes, self.fixed, self.sampled_keys)
        _check_concerned((*self.varied_keys, *self.sampled_keys), self.controllers)
        _check_counts(self.samples, self.seed, bool(self.distributions))
        if not self.robot or not str(self.robot).strip():
            raise InvalidParameter("give a robot name or URDF path")
        if self.size > MAX_RUNS:
            raise InvalidParameter(
                f"the sweep has {self.size} runs, more than {MAX_RUNS}; split it"
            )

    @property
    def varied_keys(self) -> tuple[str, ...]:
        """The axes' keys, in order (the varied columns of the results)."""
        return tuple(a.key for a in self.axes)

    @property
    def sampled_keys(self) -> tuple[str, ...]:
        """The Monte Carlo keys, in order (drawn columns of the results)."""
        return tuple(d.key for d in self.distributions)

    @property
    def monte_carlo(self) -> bool:
        """Whether runs are drawn (``distributions``): rows then carry ``sample``."""
        return bool(self.distributions)

    def distributions_for(self, controller: str) -> tuple[Sample, ...]:
        """The drawn keys that matter to a controller (as :meth:`axes_for`)."""
        return tuple(d for d in self.distributions if _concerns(d.key, controller))

    def draws(self, controller: str) -> list[tuple[tuple[str, Any], ...]]:
        """The N draws a controller's grid points take, as ``(key, value)``."""
        mine = self.distributions_for(controller)
        return [
            tuple((d.key, d.draw(self.seed, i)) for d in mine)
            for i in range(self.samples)
        ]

    def base_scenario(self) -> Scenario:
        """The robot's circle-tracking scenario, before any value is applied.

        The varied and drawn keys are checked on it: one that changes
        nothing at any point of the grid (an estimator's setting with the
        exact velocity, the noise seed without noise) is refused.

        Raises:
            URDFLoadError, FrameNotFound, InvalidParameter: see
                :func:`~toolkit.study.robot_scenario`.
            InvalidParameter: a varied or drawn key that changes nothing.
        """
        base = robot_scenario(self.robot, self.ee_frame, self.lock, self.package_dirs)
        check_keys_matter(self, base)
        return base

    def assignments(self, run: SweepPoint) -> tuple[tuple[str, Any], ...]:
        """Every ``(key, value)`` of a run: the fixed ones, then its varied ones."""
        return (*self.fixed, *run.values)

    def axes_for(self, controller: str) -> tuple[Axis, ...]:
        """The axes that matter to a controller: all but other laws' gains.

        Varying ``smc.k2`` does not change a PPSMC run, so PPSMC runs only
        over the other axes (and its rows leave ``smc.k2`` empty).
        """
        return tuple(a for a in self.axes if _concerns(a.key, controller))

    @property
    def size(self) -> int:
        """Number of runs: per controller, the product of its axes' sizes."""
        return self.samples * sum(
            math.prod(len(a.values) for a in self.axes_for(name))
            for name in self.controllers
        )

    def runs(self) -> list[SweepPoint]:
        """Every run: controllers outermost, the grid in axis order, the draws.

        Raises:
            URDFLoadError: the robot cannot be found (its contents make the ids).
        """
        return list(self.iter_runs())

    def iter_runs(self) -> Iterator[SweepPoint]:
        """The runs of :meth:`runs`, one at a time (nothing is kept)."""
        index = 0
        for name in self.controllers:
            axes = self.axes_for(name)
            draws = self.draws(name) if self.monte_carlo else [()]
            for point in itertools.product(*(a.values for a in axes)):
                grid = tuple(zip((a.key for a in axes), point))
                for i, drawn in enumerate(draws):
                    values = (*grid, *drawn)
                    sample = i if self.monte_carlo else None
                    run_id = self.run_id(name, values, sample)
                    yield SweepPoint(index, run_id, name, values, sample)
                    index += 1

    @functools.cached_property
    def robot_identity(self) -> dict[str, object]:
        """What identifies the robot in run ids: its URDF's SHA-256, frame, locks.

        Raises:
            URDFLoadError: the robot cannot be found.
        """
        source = resolve_robot(self.robot, self.ee_frame, self.lock, self.package_dirs)
        digest = hashlib.sha256(source.urdf.read_bytes()).hexdigest()
        return {"urdf_sha256": digest, "frame": source.frame, "lock": list(source.lock)}

    def run_id(
        self,
        controller: str,
        values: Sequence[tuple[str, Any]],
        sample: int | None = None,
    ) -> str:
        """The id of a run: robot contents, controller, canonical values, draw."""
        identity: dict[str, object] = {
            "robot": self.robot_identity,
            "controller": controller,
            "values": [[k, canonical(v)] for k, v in (*self.fixed, *values)],
        }
        if sample is not None:
            identity["sample"] = sample
        text = json.dumps(identity, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


#: Most grid points :func:`check_keys_matter` looks at for one key.
_MATTER_POINTS = 256


def _changes_something(spec: SweepSpec, base: Scenario, key: str) -> bool:
    """Whether ``key`` changes a run at some point of the axes that decide it.

    A key decided by a drawn key may matter (a draw is not known here); a
    point whose values are refused is left to the planning, which names it.
    """
    deciders = IDLE_DECIDED_BY.get(key)
    if deciders is None or any(k in spec.sampled_keys for k in deciders):
        return True
    axes = [a for a in spec.axes if a.key in deciders]
    if math.prod(len(a.values) for a in axes) > _MATTER_POINTS:
        return True
    for point in itertools.product(*(a.values for a in axes)):
        values = (*spec.fixed, *zip((a.key for a in axes), point))
        try:
            scenario = with_parameters(base, values)
        except ParameterError:
            return True
        if key not in idle_keys(scenario):
            return True
    return False


def check_keys_matter(spec: SweepSpec, base: Scenario) -> None:
    """Refuse a varied or drawn key that changes no run of the sweep.

    As a law's gain no listed law takes (checked by :class:`SweepSpec`): a
    key that is idle (:func:`~toolkit.study.parameters.idle_keys`) at every
    point of the axes that decide it, with the fixed values.

    Raises:
        InvalidParameter: naming the key and why it changes nothing.
    """
    for key in (*spec.varied_keys, *spec.sampled_keys):
        if _changes_something(spec, base, key):
            continue
        try:
            scenario = with_parameters(base, spec.fixed)
        except ParameterError:
            return  # a bad fixed value: the planning names it
        why = idle_keys(scenario)[key]
        raise InvalidParameter(
            f"{key} changes none of the sweep's runs: {why}, or drop the key"
        )


def scenario_of(spec: SweepSpec, base: Scenario, run: SweepPoint) -> Scenario:
    """The scenario of one run: ``base`` with the run's values applied.

    Raises:
        ParameterError: a value its object rejects, naming the key.
    """
    return with_parameters(base, spec.assignments(run))


def spec_document(spec: SweepSpec) -> dict[str, Any]:
    """The spec as JSON (``sweep.json``): every value in canonical form.

    Reading it back (``--spec``) gives the same spec, hence the same run ids.
    """
    return {
        "format": FORMAT,
        "robot": spec.robot,
        "ee_frame": spec.ee_frame,
        "lock": None if spec.lock is None else list(spec.lock),
        "package_dirs": list(spec.package_dirs),
        "controllers": list(spec.controllers),
        "set": [{key: canonical(value)} for key, value in spec.fixed],
        "grid": {a.key: [canonical(v) for v in a.values] for a in spec.axes},
        "sample": {
            d.key: {"distribution": d.distribution, "a": d.a, "b": d.b}
            for d in spec.distributions
        },
        "samples": spec.samples,
        "seed": spec.seed,
    }


def check_values(spec: SweepSpec, base: Scenario, runs: Iterable[SweepPoint]) -> None:
    """Apply every run's values once, so a bad value fails before any run.

    Raises:
        ParameterError: the first bad value, naming its key.
    """
    for run in runs:
        scenario_of(spec, base, run)


def check_axis_values(spec: SweepSpec, base: Scenario) -> None:
    """Apply each axis value (and the first draw) once, on the fixed values.

    The quick check of a dry run: one application per value, not per run:
    each value beside the first value of every other axis (the grid's first
    point, so ``path.size`` is checked on the ``path.kind`` the grid sets).
    A value that is refused only beside another value of another axis is
    found when the runs are planned.

    Raises:
        ParameterError: the first bad value, naming its key.
    """
    with_parameters(base, spec.fixed)
    checked: set[str] = set()
    for name in spec.controllers:
        axes = spec.axes_for(name)
        first = [(a.key, a.values[0]) for a in axes]
        for i, axis in enumerate(axes):
            for value in axis.values:
                point = (*first[:i], (axis.key, value), *first[i + 1 :])
                text = canonical_text([[k, canonical(v)] for k, v in point])
                if text not in checked:
                    checked.add(text)
                    with_parameters(base, (*spec.fixed, *point))
    if spec.monte_carlo:
        for name in spec.controllers:
            mine = spec.distributions_for(name)
            first = [(d.key, d.draw(spec.seed, 0)) for d in mine]
            with_parameters(base, (*spec.fixed, *first))
