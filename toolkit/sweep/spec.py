"""What a sweep runs: controllers × a grid of ``--set`` values, validated up front.

A :class:`SweepSpec` names the robot, the controllers, the assignments every
run shares (``fixed``) and the axes of the grid (:class:`Axis`: one ``--set``
key and its values). Values stay the text of ``--set`` (``"5,8"``,
``"sin:1/0.5"``): that text is the run's portable description, shipped to
workers and written to the results table; :func:`plan` applies it with
:func:`~toolkit.cli.parsing.apply_overrides` once per run on the driver, so a
bad value is refused before anything is simulated.

Monte Carlo: each :class:`Sample` names a ``--set`` key and a distribution
(``uniform:LO:HI``, ``normal:MEAN:STD``, ``loguniform:LO:HI``); with
``samples=N`` every grid point runs N draws. Draw ``i`` of key ``k`` comes
from its own stream, seeded by ``(seed, i, k)``: the same spec gives the
same values, whatever the order of the keys or the grid, and every grid
point and controller sees the same N conditions (common random numbers, so
differences between them are not sampling noise). Integer keys
(``scenario.seed``, ``scenario.substeps``) are drawn as integers.

A run's id is a hash of the robot, the controller and its assignments in
order (drawn values included, and the draw's index in a Monte Carlo sweep):
the same spec gives the same ids, which is what makes a sweep resumable.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..cli.parsing import (
    CIRCLE_KEYS,
    SCENARIO_KEYS,
    apply_overrides,
    gain_keys,
    valid_keys,
)
from ..control.registry import controller_class
from ..exceptions import InvalidParameter
from ..study.scenario import Scenario, robot_scenario

#: Most runs a sweep may hold.
MAX_RUNS = 1_000_000


def _key(assignment: str) -> str:
    return assignment.partition("=")[0].strip()


def _check_key(key: str, where: str) -> None:
    if key not in valid_keys():
        raise InvalidParameter(f"{where}: unknown --set key '{key}' (see --list-keys)")


def _gains_owner(key: str) -> str | None:
    """The controller whose gains a key sets, or None (circle, scenario)."""
    group = key.partition(".")[0]
    if group in ("circle", "scenario"):
        return None
    return controller_class(group).name


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: a ``--set`` key and the values it takes.

    Attributes:
        key: A ``--set`` key (``smc.k2``, ``circle.radius``, ...).
        values: Its values as ``--set`` text, at least one, no repeats.
    """

    key: str
    values: tuple[str, ...]

    def __post_init__(self):
        """Validate: a known key, non-empty distinct values."""
        _check_key(self.key, f"--grid {self.key}")
        values = tuple(str(v).strip() for v in self.values)
        if not values or not all(values):
            raise InvalidParameter(
                f"--grid {self.key}: give at least one non-empty value"
            )
        if len(set(values)) != len(values):
            raise InvalidParameter(
                f"--grid {self.key}: repeated value in {';'.join(values)}"
            )
        object.__setattr__(self, "values", values)


def _grid_values(text: str, key: str) -> tuple[str, ...]:
    """``V1,V2,...``, ``V1;V2;...`` (vector values), ``LO:HI:N``, ``log:LO:HI:N``."""
    log = text.startswith("log:")
    fields = text[4:].split(":") if log else text.split(":")
    if len(fields) == 3 and (log or _numbers(fields)):
        try:
            start, stop, count = float(fields[0]), float(fields[1]), int(fields[2])
        except ValueError:
            raise InvalidParameter(
                f"--grid {key}={text}: expected {'log:' if log else ''}LO:HI:N "
                "(numbers, N an integer >= 1)"
            ) from None
        ok = math.isfinite(start) and math.isfinite(stop) and count >= 1
        if log:
            ok = ok and start > 0 and stop > 0
        if not ok:
            raise InvalidParameter(
                f"--grid {key}={text}: needs finite "
                f"{'positive ' if log else ''}bounds and N >= 1"
            )
        if log:
            points = np.geomspace(start, stop, count)
        else:
            points = np.linspace(start, stop, count)
        return tuple(f"{x:.12g}" for x in points)
    separator = ";" if ";" in text else ","
    return tuple(v.strip() for v in text.split(separator))


def _numbers(fields: Sequence[str]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True


def parse_axis(text: str) -> Axis:
    """An axis from ``KEY=V1,V2,...``, ``KEY=V1;V2`` or ``KEY=LO:HI:N``.

    Raises:
        InvalidParameter: one line naming the option and the expected form.
    """
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not values.strip():
        raise InvalidParameter(
            f"--grid expects KEY=V1,V2,... or KEY=LO:HI:N, got '{text}'"
        )
    return Axis(key, _grid_values(values.strip(), key))


#: Distributions a ``--sample`` may name, with the form of their parameters.
DISTRIBUTIONS = {
    "uniform": "uniform:LO:HI",
    "normal": "normal:MEAN:STD",
    "loguniform": "loguniform:LO:HI",
}


def key_kind(key: str) -> str:
    """The kind of value a ``--set`` key takes (``number``, ``vector``, ...)."""
    group, _, name = key.partition(".")
    if group == "circle":
        return CIRCLE_KEYS[name]
    if group == "scenario":
        return SCENARIO_KEYS[name][1]
    return gain_keys()[key]


@dataclass(frozen=True)
class Sample:
    """One Monte Carlo key: a ``--set`` key and the distribution it is drawn from.

    Attributes:
        key: A numeric ``--set`` key (a number, an integer, or a per-joint
            vector, which gets one drawn value for every joint).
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
        where = f"--sample {self.key}={self.text}"
        _check_key(self.key, f"--sample {self.key}")
        kind = key_kind(self.key)
        if kind not in ("number", "integer", "vector"):
            raise InvalidParameter(
                f"--sample {self.key}: cannot be sampled (takes {kind} values); "
                "numeric keys only"
            )
        if self.distribution not in DISTRIBUTIONS:
            raise InvalidParameter(
                f"{where}: unknown distribution '{self.distribution}'; use "
                f"{', '.join(DISTRIBUTIONS.values())}"
            )
        a, b = float(self.a), float(self.b)
        if not (math.isfinite(a) and math.isfinite(b)):
            raise InvalidParameter(f"{where}: parameters must be finite")
        if self.distribution == "normal":
            if b < 0:
                raise InvalidParameter(f"{where}: STD must be >= 0, got {b:g}")
        elif not a < b:
            raise InvalidParameter(f"{where}: need LO < HI, got {a:g}:{b:g}")
        elif self.distribution == "loguniform" and a <= 0:
            raise InvalidParameter(f"{where}: loguniform needs LO > 0, got {a:g}")
        if self.integer and self.distribution != "normal":
            if math.floor(b) < math.ceil(a):
                raise InvalidParameter(f"{where}: no integer between {a:g} and {b:g}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def text(self) -> str:
        """The distribution as ``--sample`` writes it (``uniform:1:2``)."""
        return f"{self.distribution}:{self.a:g}:{self.b:g}"

    @property
    def integer(self) -> bool:
        """Whether the key takes integers (its draws are integers)."""
        return key_kind(self.key) == "integer"

    def draw(self, seed: int, index: int) -> str:
        """Draw ``index`` of this key under ``seed``, as ``--set`` text.

        The stream is seeded by (seed, index, CRC-32 of the key): a draw does
        not depend on the other keys or on the order anything is listed in.
        Floats are written with ``repr`` (they round-trip exactly).
        """
        tag = zlib.crc32(self.key.encode())
        rng = np.random.default_rng([seed, index, tag])
        if self.integer and self.distribution == "uniform":
            lo, hi = math.ceil(self.a), math.floor(self.b)
            return str(int(rng.integers(lo, hi, endpoint=True)))
        if self.distribution == "uniform":
            x = rng.uniform(self.a, self.b)
        elif self.distribution == "normal":
            x = rng.normal(self.a, self.b)
        else:
            x = math.exp(rng.uniform(math.log(self.a), math.log(self.b)))
        if self.integer:
            return str(int(round(x)))
        return repr(float(x))


def parse_sample(text: str) -> Sample:
    """A :class:`Sample` from ``KEY=uniform:LO:HI`` (or ``normal``, ``loguniform``).

    Raises:
        InvalidParameter: one line naming the option and the expected form.
    """
    key, sep, body = text.partition("=")
    key = key.strip()
    fields = body.strip().split(":")
    form = ", ".join(f"KEY={f}" for f in DISTRIBUTIONS.values())
    if not sep or not key or len(fields) != 3:
        raise InvalidParameter(f"--sample expects {form}, got '{text}'")
    name = fields[0].strip()
    if name not in DISTRIBUTIONS:
        _check_key(key, f"--sample {key}")
        raise InvalidParameter(
            f"--sample {text}: unknown distribution '{name}'; use {form}"
        )
    try:
        a, b = float(fields[1]), float(fields[2])
    except ValueError:
        raise InvalidParameter(
            f"--sample {text}: expected {DISTRIBUTIONS[name]} (numbers)"
        ) from None
    return Sample(key, name, a, b)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep, as text that any worker can apply.

    Attributes:
        index: Position in the sweep's order (controllers, then the grid).
        run_id: Stable id (16 hex digits) of robot, controller, assignments.
        controller: Controller name.
        values: The varied ``(key, value)`` pairs of this run, in axis order,
            then the drawn ones in ``--sample`` order.
        sample: Index of the Monte Carlo draw (0 to N - 1), or None.
    """

    index: int
    run_id: str
    controller: str
    values: tuple[tuple[str, str], ...]
    sample: int | None = None


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: every controller on every point of the grid.

    Attributes:
        controllers: Controller names (``smc``, ``ppsmc``, ...), no repeats.
        axes: The grid's axes; their product is the set of points (none: one
            point, the fixed scenario).
        fixed: ``KEY=VALUE`` assignments applied to every run first (the
            ``--set`` options), keys distinct from the axes'.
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
    fixed: tuple[str, ...] = ()
    robot: str = "planar_2dof"
    ee_frame: str | None = None
    lock: tuple[str, ...] | None = None
    package_dirs: tuple[str, ...] = ()
    distributions: tuple[Sample, ...] = ()
    samples: int = 1
    seed: int = 0

    def __post_init__(self):
        """Validate names, keys and size; no value is applied yet (see plan)."""
        controllers = tuple(self.controllers)
        if not controllers:
            raise InvalidParameter("a sweep needs at least one controller (--ctrl)")
        for name in controllers:
            controller_class(name)
        if len(set(controllers)) != len(controllers):
            raise InvalidParameter(f"--ctrl: repeated controller in {controllers}")
        axes = tuple(self.axes)
        keys = [a.key for a in axes]
        if len(set(keys)) != len(keys):
            raise InvalidParameter(f"--grid: key given twice in {', '.join(keys)}")
        fixed = tuple(str(a).strip() for a in self.fixed)
        for assignment in fixed:
            key, sep, value = assignment.partition("=")
            if not sep or not value.strip():
                raise InvalidParameter(f"--set expects KEY=VALUE, got '{assignment}'")
            _check_key(key.strip(), f"--set {assignment}")
            if key.strip() in keys:
                raise InvalidParameter(
                    f"--set {assignment}: {key.strip()} is also varied (--grid)"
                )
        distributions = tuple(self.distributions)
        drawn = [d.key for d in distributions]
        if len(set(drawn)) != len(drawn):
            raise InvalidParameter(f"--sample: key given twice in {', '.join(drawn)}")
        fixed_keys = {_key(a) for a in fixed}
        for key in drawn:
            if key in keys:
                raise InvalidParameter(f"--sample {key}: also varied (--grid)")
            if key in fixed_keys:
                raise InvalidParameter(f"--sample {key}: also fixed (--set)")
        for name, value in (("samples", self.samples), ("seed", self.seed)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidParameter(f"--{name} must be an integer, got {value!r}")
        if self.samples < 1:
            raise InvalidParameter(f"--samples must be >= 1, got {self.samples}")
        if self.seed < 0:
            raise InvalidParameter(f"--seed must be >= 0, got {self.seed}")
        if self.samples > 1 and not distributions:
            raise InvalidParameter("--samples needs at least one --sample KEY=DIST")
        object.__setattr__(self, "distributions", distributions)
        if not self.robot or not str(self.robot).strip():
            raise InvalidParameter("--robot: give a robot name or URDF path")
        object.__setattr__(self, "controllers", controllers)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "fixed", fixed)
        object.__setattr__(self, "package_dirs", tuple(self.package_dirs))
        if self.lock is not None:
            object.__setattr__(self, "lock", tuple(self.lock))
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
        """Whether runs are drawn (``--sample``): rows then carry ``sample``."""
        return bool(self.distributions)

    def distributions_for(self, controller: str) -> tuple[Sample, ...]:
        """The drawn keys that matter to a controller (as :meth:`axes_for`)."""
        own = controller_class(controller).name
        return tuple(
            d for d in self.distributions if _gains_owner(d.key) in (None, own)
        )

    def draws(self, controller: str) -> list[tuple[tuple[str, str], ...]]:
        """The N draws a controller's grid points take, as ``(key, text)``."""
        mine = self.distributions_for(controller)
        return [
            tuple((d.key, d.draw(self.seed, i)) for d in mine)
            for i in range(self.samples)
        ]

    def base_scenario(self) -> Scenario:
        """The robot's circle-tracking scenario, before any assignment.

        Raises:
            URDFLoadError, FrameNotFound, InvalidParameter: see
                :func:`~toolkit.study.robot_scenario`.
        """
        return robot_scenario(self.robot, self.ee_frame, self.lock, self.package_dirs)

    def assignments(self, run: RunSpec) -> list[str]:
        """Every ``KEY=VALUE`` of a run: the fixed ones, then its varied ones."""
        return [*self.fixed, *(f"{k}={v}" for k, v in run.values)]

    def axes_for(self, controller: str) -> tuple[Axis, ...]:
        """The axes that matter to a controller: all but other laws' gains.

        Varying ``smc.k2`` does not change a PPSMC run, so PPSMC runs only
        over the other axes (and its rows leave ``smc.k2`` empty).
        """
        own = controller_class(controller).name
        return tuple(a for a in self.axes if _gains_owner(a.key) in (None, own))

    @property
    def size(self) -> int:
        """Number of runs: per controller, the product of its axes' sizes."""
        return self.samples * sum(
            math.prod(len(a.values) for a in self.axes_for(name))
            for name in self.controllers
        )

    def runs(self) -> list[RunSpec]:
        """Every run: controllers outermost, the grid in axis order, the draws."""
        runs: list[RunSpec] = []
        for name in self.controllers:
            axes = self.axes_for(name)
            draws = self.draws(name) if self.monte_carlo else [()]
            for point in itertools.product(*(a.values for a in axes)):
                grid = tuple(zip((a.key for a in axes), point))
                for i, drawn in enumerate(draws):
                    values = (*grid, *drawn)
                    sample = i if self.monte_carlo else None
                    run_id = self._run_id(name, values, sample)
                    runs.append(RunSpec(len(runs), run_id, name, values, sample))
        return runs

    def _run_id(
        self,
        controller: str,
        values: tuple[tuple[str, str], ...],
        sample: int | None = None,
    ) -> str:
        identity: dict[str, object] = {
            "robot": [self.robot, self.ee_frame, self.lock, self.package_dirs],
            "controller": controller,
            "set": [*self.fixed, *(f"{k}={v}" for k, v in values)],
        }
        if sample is not None:
            identity["sample"] = sample
        text = json.dumps(identity, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def scenario_of(spec: SweepSpec, base: Scenario, run: RunSpec) -> Scenario:
    """The scenario of one run: ``base`` with the run's assignments applied.

    Raises:
        InvalidParameter: a value that does not parse or that its object
            rejects, naming the key and the value.
    """
    return apply_overrides(base, spec.assignments(run))


def spec_from_document(document: dict, where: str = "spec") -> dict[str, object]:
    """Keyword arguments of :class:`SweepSpec` from a JSON spec document.

    The document holds ``controllers`` (list), ``grid`` (object: key -> list
    of values, numbers or text, or one ``lin:...``/``log:...`` text),
    ``set`` (list of ``KEY=VALUE``), ``sample`` (object: key -> distribution
    text, ``"uniform:LO:HI"``), ``samples`` and ``seed`` (integers), and
    optionally ``robot``, ``ee_frame``, ``lock`` and ``package_dirs``.

    Raises:
        InvalidParameter: an unknown field or a value of the wrong type.
    """
    known = {
        "controllers",
        "grid",
        "set",
        "sample",
        "samples",
        "seed",
        "robot",
        "ee_frame",
        "lock",
        "package_dirs",
    }
    if not isinstance(document, dict):
        raise InvalidParameter(f"{where}: expected a JSON object")
    unknown = sorted(set(document) - known)
    if unknown:
        raise InvalidParameter(
            f"{where}: unknown field(s) {', '.join(unknown)}; known: "
            f"{', '.join(sorted(known))}"
        )
    kwargs: dict[str, object] = {}

    def texts(value: object, name: str) -> tuple[str, ...]:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise InvalidParameter(f"{where}: {name} must be a list")
        return tuple(_text(v, f"{where}: {name}") for v in value)

    if "controllers" in document:
        kwargs["controllers"] = texts(document["controllers"], "controllers")
    if "set" in document:
        kwargs["fixed"] = texts(document["set"], "set")
    if "grid" in document:
        grid = document["grid"]
        if not isinstance(grid, dict):
            raise InvalidParameter(f"{where}: grid must be an object key -> values")
        axes = []
        for key, values in grid.items():
            if isinstance(values, str):
                axes.append(Axis(key, _grid_values(values, key)))
            else:
                axes.append(Axis(key, texts(values, f"grid.{key}")))
        kwargs["axes"] = tuple(axes)
    if "sample" in document:
        sample = document["sample"]
        if not isinstance(sample, dict) or not all(
            isinstance(v, str) for v in sample.values()
        ):
            raise InvalidParameter(
                f'{where}: sample must be an object key -> "uniform:LO:HI"'
            )
        kwargs["distributions"] = tuple(
            parse_sample(f"{k}={v}") for k, v in sample.items()
        )
    for name in ("samples", "seed"):
        if name in document:
            value = document[name]
            if isinstance(value, bool) or not isinstance(value, int):
                raise InvalidParameter(f"{where}: {name} must be an integer")
            kwargs[name] = value
    for name in ("robot", "ee_frame"):
        if name in document:
            kwargs[name] = _text(document[name], f"{where}: {name}")
    for name in ("lock", "package_dirs"):
        if name in document:
            kwargs[name] = texts(document[name], name)
    return kwargs


def _text(value: object, where: str) -> str:
    """A JSON value as ``--set`` text: numbers, text, lists of numbers."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    ):
        return ",".join(repr(v) for v in value)
    raise InvalidParameter(f"{where}: expected a number, text or list of numbers")


def check_values(spec: SweepSpec, base: Scenario, runs: Iterable[RunSpec]) -> None:
    """Apply every run's assignments once, so a bad value fails before any run.

    Raises:
        InvalidParameter: the first bad value, naming its key.
    """
    for run in runs:
        scenario_of(spec, base, run)
