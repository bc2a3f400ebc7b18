"""The parameter schema: every key a scenario can be changed by, typed.

The schema is derived from the dataclass fields of the scenario's parts
(:class:`~toolkit.task.Circle`, :class:`~toolkit.task.timing.Timing`,
:class:`~toolkit.study.scenario.Start`,
:class:`~toolkit.sim.conditions.Conditions`,
:class:`~toolkit.sim.sensing.Sensing`) and from the field metadata of
every controller's :class:`~toolkit.control.gains.Gains`: ``smc.k2``,
``circle.radius``, ``scenario.payload``, ... map to a :class:`Parameter`
(kind, unit, where it lives). :func:`with_parameters` applies typed values
(``{"smc.k2": (5.0, 8.0), "circle.radius": 0.08}``) to a scenario;
:func:`canonical` gives a value's exact JSON form (what run ids hash and
``sweep.json`` stores) and :func:`from_canonical` reads it back.

No text grammar lives here: ``--set KEY=TEXT`` is parsed by the command line
(:mod:`toolkit.cli.parsing`), which then calls :func:`with_parameters`.
Errors are :class:`ParameterError`: they name the key, never an option.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ..control.controller import Controller
from ..control.registry import ALIASES, CONTROLLERS
from ..exceptions import InvalidParameter, ToolkitError
from ..sim.conditions import Conditions
from ..sim.disturbances import DisturbanceValue, PaperDisturbance, Sinusoid, Step, Sum
from ..sim.sensing import Sensing
from ..task.paths.circle import Circle
from ..task.paths.lemniscate import Lemniscate
from ..task.paths.line import Line
from ..task.paths.placement import placed_from
from ..task.paths.waypoints import Waypoints
from ..task.timing import Timing
from .scenario import Observer, Scenario, Start, with_path

#: Kinds of value a parameter takes.
KINDS = ("vector", "number", "integer", "boolean", "string", "disturbance")

#: Kinds whose values are numbers (they can be sampled and tuned).
NUMERIC_KINDS = ("vector", "number", "integer")

#: Units of the scenario parts' fields (the gains carry theirs as metadata).
UNITS: Mapping[str, str] = MappingProxyType(
    {
        "circle.center": "m",
        "circle.radius": "m",
        "circle.frequency": "Hz",
        "circle.axis_u": "",
        "circle.axis_w": "",
        "circle.phase": "rad",
        "circle.normal": "",
        "path.kind": "",
        "path.orientation": "",
        "path.rpy": "rad",
        "path.center": "m",
        "path.axis_u": "",
        "path.axis_w": "",
        "path.size": "m",
        "path.period": "s",
        "path.curve": "",
        "path.start": "m",
        "path.goal": "m",
        "path.duration": "s",
        "path.speed": "m/s",
        "path.accel": "m/s^2",
        "path.radius": "m",
        "path.frequency": "Hz",
        "path.phase": "rad",
        "scenario.q0": "rad",
        "scenario.v0": "rad/s",
        "scenario.posture": "rad",
        "scenario.start_offset": "m",
        "scenario.duration": "s",
        "scenario.dt": "s",
        "scenario.substeps": "",
        "scenario.disturbance": "N m",
        "scenario.mass_scale": "",
        "scenario.payload": "kg",
        "scenario.noise_q": "rad",
        "scenario.noise_v": "rad/s",
        "scenario.seed": "",
        "scenario.torque_limit": "N m",
        "scenario.saturate": "",
        "scenario.friction_viscous": "N m s/rad",
        "scenario.friction_coulomb": "N m",
        "observer.gain": "1/s",
        "sensing.velocity": "",
        "sensing.levant_lipschitz": "rad/s^3",
        "sensing.fd_cutoff": "Hz",
    }
)

#: Kind of a gains field, by the kind its field helper declares.
_GAIN_KINDS = {
    "positive": "vector",
    "fraction": "vector",
    "odd": "integer",
    "number": "number",
    "law": "string",
}


@dataclass(frozen=True)
class Parameter:
    """One key of the schema.

    Attributes:
        key: ``group.name`` (``smc.k2``, ``circle.radius``, ``scenario.dt``).
        kind: One of :data:`KINDS`.
        unit: Unit of its values (``""``: dimensionless or not known).
        part: Where it lives: ``gains``, ``observer``, ``circle``, ``path``,
            ``start``, ``timing``, ``conditions`` or ``sensing``.
        name: The field (``k2``), or ``normal`` for the circle's plane.
        controller: The controller whose gains it sets (canonical name), or
            None.
    """

    key: str
    kind: str
    unit: str
    part: str
    name: str
    controller: str | None = None

    @property
    def numeric(self) -> bool:
        """Whether its values are numbers (sampled, tuned, plotted)."""
        return self.kind in NUMERIC_KINDS

    @property
    def shapes_reference(self) -> bool:
        """Whether it changes the IK reference, the start or the time grid."""
        return self.part in ("circle", "path", "start", "timing")

    def check(self, value: Any) -> Any:
        """``value`` in the canonical type of this key's kind.

        A vector is a tuple of floats (a lone number is one value for every
        joint), a number a float, an integer an int, a disturbance a
        :data:`~toolkit.sim.disturbances.DisturbanceValue` or None.

        Raises:
            ParameterError: a value of the wrong type, or not finite.
        """
        try:
            return _CHECKS[self.kind](value)
        except (TypeError, ValueError):
            raise ParameterError(
                self.key, value, f"expected {_EXPECTED[self.kind]}"
            ) from None


class ParameterError(InvalidParameter):
    """A parameter value its key or its object rejects.

    Attributes:
        key: The key (``smc.k2``).
        value: The value given.
        reason: What is wrong, without the key.
    """

    def __init__(self, key: str, value: Any, reason: str):
        """Store the key, the value and the reason."""
        self.key = key
        self.value = value
        self.reason = reason
        super().__init__(f"{key}={shown(value)}: {reason}")

    def __reduce__(self):
        """Pickle with the constructor's arguments (errors cross processes)."""
        return (type(self), (self.key, self.value, self.reason))


class UnknownParameter(InvalidParameter):
    """A key the schema does not have; the message lists those it has."""

    def __init__(self, key: str):
        """Store the unknown key."""
        self.key = key
        super().__init__(
            f"unknown key '{key}'; valid keys: {', '.join(valid_keys())}",
            fix=("list_keys", ""),
        )

    def __reduce__(self):
        """Pickle with the constructor's arguments."""
        return (type(self), (self.key,))


_EXPECTED = {
    "vector": "finite numbers (one, or one per joint)",
    "number": "a finite number",
    "integer": "an integer",
    "boolean": "true or false",
    "string": "a name",
    "disturbance": "a disturbance value or none",
}


def _real(value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise TypeError(value)
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(value)
    return number


def _vector(value: Any) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)):
        raise TypeError(value)
    if np.ndim(value) == 0:
        return (_real(value),)
    values = tuple(_real(v) for v in np.asarray(value, dtype=object).reshape(-1))
    if not values:
        raise ValueError(value)
    return values


def _integer(value: Any) -> int:
    number = _real(value)
    if not number.is_integer():
        raise ValueError(value)
    return int(number)


def _boolean(value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(value)
    return bool(value)


def _string(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise TypeError(value)
    return value.strip()


def _disturbance(value: Any) -> DisturbanceValue | None:
    if value is None or isinstance(value, (Sinusoid, Step, PaperDisturbance, Sum)):
        return value
    raise TypeError(value)


_CHECKS = {
    "vector": _vector,
    "number": _real,
    "integer": _integer,
    "boolean": _boolean,
    "string": _string,
    "disturbance": _disturbance,
}


#: Kind of a scenario part's field, by its scalar annotation.
_ANNOTATION_KINDS = {
    "float": "number",
    "int": "integer",
    "bool": "boolean",
    "str": "string",
}


def _field_kind(annotation: object) -> str:
    """The kind of a scenario part's field, from its (string) annotation."""
    text = str(annotation)
    if "Disturbance" in text:
        return "disturbance"
    if text.startswith(("tuple", "np.ndarray")):
        return "vector"
    if text in _ANNOTATION_KINDS:
        return _ANNOTATION_KINDS[text]
    raise AssertionError(f"no kind for a field of type {text}")  # programming error


def _part_parameters(group: str, part: str, cls: type) -> list[Parameter]:
    return [
        Parameter(
            f"{group}.{f.name}",
            _field_kind(f.type),
            UNITS[f"{group}.{f.name}"],
            part,
            f.name,
        )
        for f in dataclasses.fields(cls)
    ]


#: Fields of the path kinds that are keys (a file's points and times are not).
_PATH_FIELDS = (
    (Lemniscate, ("center", "axis_u", "axis_w", "size", "period", "curve")),
    (Line, ("start", "goal", "duration")),
    (Waypoints, ("speed", "accel")),
    (Circle, ("center", "radius", "frequency", "axis_u", "axis_w", "phase")),
)


def _path_parameters() -> list[Parameter]:
    """``path.kind``, ``path.orientation``, ``path.rpy``, then the paths' fields."""
    found = [
        Parameter("path.kind", "string", "", "path", "kind"),
        Parameter("path.orientation", "string", "", "path", "orientation"),
        Parameter("path.rpy", "vector", "rad", "path", "rpy"),
    ]
    seen = set()
    for cls, names in _PATH_FIELDS:
        types = {f.name: f.type for f in dataclasses.fields(cls)}
        for name in names:
            if name not in seen:
                seen.add(name)
                key = f"path.{name}"
                kind = _field_kind(types[name])
                found.append(Parameter(key, kind, UNITS[key], "path", name))
    return found


def parameters() -> Mapping[str, Parameter]:
    """Every key, in ``--list-keys`` order: gains, observer, sensing, circle, ...

    The order is gains, observer, sensing, circle, path, scenario. The
    gains' keys are those of the laws registered now (a law added with
    :func:`~toolkit.control.register` brings its keys).
    """
    return _schema(tuple(CONTROLLERS.items()))


@functools.lru_cache(maxsize=4)
def _schema(
    controllers: tuple[tuple[str, type[Controller]], ...],
) -> Mapping[str, Parameter]:
    table: dict[str, Parameter] = {}
    classes = dict(controllers)
    names = {**{n: n for n in classes}, **ALIASES}
    for name, target in names.items():
        for f in dataclasses.fields(classes[target].gains_type):
            key = f"{name}.{f.name}"
            kind = _GAIN_KINDS[f.metadata["kind"]]
            unit = f.metadata.get("unit", "")
            table[key] = Parameter(key, kind, unit, "gains", f.name, target)
    found = [
        *_part_parameters("observer", "observer", Observer),
        *_part_parameters("sensing", "sensing", Sensing),
        *_part_parameters("circle", "circle", Circle),
        Parameter("circle.normal", "vector", "", "circle", "normal"),
        *_path_parameters(),
        *_part_parameters("scenario", "start", Start),
        *_part_parameters("scenario", "timing", Timing),
        *_part_parameters("scenario", "conditions", Conditions),
    ]
    table.update({p.key: p for p in found})
    return MappingProxyType(table)


def valid_keys() -> list[str]:
    """Every key, in order."""
    return list(parameters())


def parameter(key: str) -> Parameter:
    """The schema entry of a key.

    Raises:
        UnknownParameter: a key the schema does not have.
    """
    found = parameters().get(key) if isinstance(key, str) else None
    if found is None:
        raise UnknownParameter(key if isinstance(key, str) else repr(key))
    return found


def check_value(key: str, value: Any) -> Any:
    """``value`` as the canonical type of ``key`` (see :meth:`Parameter.check`).

    Raises:
        UnknownParameter, ParameterError: naming the key.
    """
    return parameter(key).check(value)


def _circle_value(scenario: Scenario, p: Parameter, value: Any) -> Any:
    """A ``circle.*`` value: the ``path.*`` key of the same name, on a circle.

    A center on the reported axes is made world.
    """
    if scenario.path.kind != Circle.kind:
        raise ParameterError(
            p.key,
            value,
            f"the scenario tracks a {scenario.path.kind} path, not the circle; "
            "use path.* keys",
        )
    if p.name == "center" and len(value) == len(scenario.axes) != 3:
        return tuple(scenario.projection.T @ np.array(value))
    return value


def _apply_circle(scenario: Scenario, batch: _Batch) -> Scenario:
    changes = {p.name: _circle_value(scenario, p, value) for p, value in batch}
    changed = dataclasses.replace(scenario.path, **changes)  # type: ignore[type-var]
    return dataclasses.replace(scenario, path=changed)


def _apply_path_field(scenario: Scenario, batch: _Batch) -> Scenario:
    path = scenario.path
    names = [f.name for f in dataclasses.fields(path)]  # type: ignore[arg-type]
    for p, value in batch:
        if p.name not in names:
            keys = [f"path.{n}" for n in names if f"path.{n}" in parameters()]
            hint = f"its keys: {', '.join(keys) or 'none'}"
            raise ParameterError(
                p.key, value, f"the {path.kind} path has no {p.name}; {hint}"
            )
    changes = {p.name: value for p, value in batch}
    return dataclasses.replace(
        scenario,
        path=dataclasses.replace(path, **changes),  # type: ignore[type-var]
    )


def _apply_alone(scenario: Scenario, p: Parameter, value: Any) -> Scenario:
    """A value that replaces an object (a path kind, a circle's plane)."""
    if p.name == "kind":
        placed = placed_from(scenario.path, scenario.path_placement, value)
        return with_path(scenario, placed)
    if p.name in ("orientation", "rpy"):
        return dataclasses.replace(scenario, orientation=value)
    assert p.key == "circle.normal"  # _ALONE lists no other key
    _circle_value(scenario, p, value)  # the scenario tracks the circle
    circle = scenario.path
    return dataclasses.replace(scenario, path=circle.with_normal(value))  # type: ignore[union-attr]


def _apply_part(scenario: Scenario, batch: _Batch) -> Scenario:
    part = batch[0][0].part
    changes = {p.name: value for p, value in batch}
    changed = dataclasses.replace(getattr(scenario, part), **changes)
    return dataclasses.replace(scenario, **{part: changed})


def _apply_gains(scenario: Scenario, batch: _Batch) -> Scenario:
    controller = batch[0][0].controller
    assert controller is not None  # a gains key has its controller
    changes = {p.name: value for p, value in batch}
    gains = dataclasses.replace(scenario.gains_for(controller), **changes)
    return dataclasses.replace(scenario, gains={**scenario.gains, controller: gains})


#: Typed values of one object, applied together: (parameter, value) pairs.
_Batch = list[tuple[Parameter, Any]]

_APPLY = {
    "circle": _apply_circle,
    "path": _apply_path_field,
    "gains": _apply_gains,
    "start": _apply_part,
    "timing": _apply_part,
    "conditions": _apply_part,
    "observer": _apply_part,
    "sensing": _apply_part,
}

#: Keys that replace a whole object: applied in their place in the order,
#: after the values before them (``path.kind`` places a path like the circle).
_ALONE = ("path.kind", "path.orientation", "path.rpy", "circle.normal")

#: Typed values by key: a mapping, or (key, value) pairs applied in order.
Values = Mapping[str, Any] | Iterable[tuple[str, Any]]


def pairs(values: Values) -> tuple[tuple[str, Any], ...]:
    """``values`` as ``(key, value)`` pairs, in order."""
    if isinstance(values, Mapping):
        return tuple(values.items())
    if not isinstance(values, Iterable) or isinstance(values, (str, bytes)):
        raise InvalidParameter(
            f"values must be a mapping or (key, value) pairs, got {values!r}"
        )
    found = tuple(values)
    for item in found:
        if not isinstance(item, (tuple, list)) or len(item) != 2:
            raise InvalidParameter(
                f"values must be (key, value) pairs, got the item {item!r}"
            )
    return found


def _blamed(batch: _Batch, reason: str) -> tuple[Parameter, Any]:
    """The value an object's refusal is reported with: the last it names."""
    named = [(p, v) for p, v in batch if p.name in reason]
    return (named or batch)[-1]


def _apply_batch(scenario: Scenario, batch: _Batch) -> Scenario:
    try:
        return _APPLY[batch[0][0].part](scenario, batch)
    except ParameterError:
        raise
    except ToolkitError as err:
        p, value = _blamed(batch, str(err))
        raise ParameterError(p.key, value, str(err)) from None


def _object_of(p: Parameter) -> tuple[str, str | None]:
    return (p.part, p.controller)


def with_parameters(scenario: Scenario, values: Values) -> Scenario:
    """The scenario with typed values applied, every object checked once.

    The values of one object (a law's gains, the circle, the path, the
    timing, the conditions, ...) are set together and the object is then
    validated once, so a rule between two of its fields holds whatever the
    order they are given in (``asmc.k_min=15`` then ``asmc.k_max=20``,
    where the defaults have k_max = 10). A later value of a key (or of an
    alias) replaces an earlier one. ``path.kind``, ``path.orientation``,
    ``path.rpy`` and ``circle.normal`` replace a whole object: they take
    effect in their place in the order (a path kind is placed like the
    circle as set before it, and ``path.*`` fields after it set the new
    path's).

    Gains keys (``ppsmc.psi0``) change the gains of that controller (starting
    from the scenario's, else its defaults). A circle center may be given on
    the reported axes (two values for the planar arm: the paper's X, Y) or in
    world coordinates; ``circle.normal`` turns the circle's plane.

    Args:
        scenario: The scenario to change (left untouched).
        values: ``{"smc.k2": (5.0, 8.0), "circle.radius": 0.08}``, or pairs.

    Raises:
        UnknownParameter: a key the schema does not have.
        ParameterError: a value of the wrong type, or one its object
            rejects; the message names the key and the value (of several
            values an object rejects together, the last one its reason
            names).
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameter(f"with_parameters needs a Scenario, got {scenario!r}")
    checked = []
    for key, value in pairs(values):
        p = parameter(key)
        checked.append((p, p.check(value)))
    pending: dict[tuple[str, str | None], _Batch] = {}

    def flushed(scenario: Scenario) -> Scenario:
        for batch in pending.values():
            scenario = _apply_batch(scenario, batch)
        pending.clear()
        return scenario

    for p, typed in checked:
        if p.key not in _ALONE:
            batch = pending.setdefault(_object_of(p), [])
            batch[:] = [(q, v) for q, v in batch if q.name != p.name]
            batch.append((p, typed))
            continue
        scenario = flushed(scenario)
        try:
            scenario = _apply_alone(scenario, p, typed)
        except ParameterError:
            raise
        except ToolkitError as err:
            raise ParameterError(p.key, typed, str(err)) from None
    return flushed(scenario)


#: The keys that decide whether a key of :func:`idle_keys` changes anything.
IDLE_DECIDED_BY: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "sensing.levant_lipschitz": ("sensing.velocity",),
        "sensing.fd_cutoff": ("sensing.velocity",),
        "scenario.noise_v": ("sensing.velocity",),
        "scenario.seed": ("scenario.noise_q", "scenario.noise_v", "sensing.velocity"),
    }
)


def idle_keys(scenario: Scenario) -> dict[str, str]:
    """The keys whose value changes nothing in this scenario: key -> why.

    An estimator's setting when another source gives the velocity (its
    value is never read), the velocity noise when the velocity is estimated
    from q (v is not measured), the noise seed without noise. The keys that
    decide it are :data:`IDLE_DECIDED_BY`'s.
    """
    sensing, conditions = scenario.sensing, scenario.conditions
    found = {
        f"sensing.{name}": (
            f"it sets the {source} velocity estimator, and the velocity here is "
            f"{sensing.velocity}; set sensing.velocity={source}"
        )
        for name, source in sensing.unused_fields().items()
    }
    if not sensing.exact:
        found["scenario.noise_v"] = (
            f"the velocity is estimated from q ({sensing.velocity}), so no "
            "velocity is measured; vary scenario.noise_q"
        )
    noise_v = conditions.noise_v if sensing.exact else 0.0
    if conditions.noise_q == 0.0 and noise_v == 0.0:
        found["scenario.seed"] = (
            "it seeds the measurement noise, and there is none; set "
            "scenario.noise_q (or noise_v)"
        )
    return found


_DISTURBANCES = {cls.__name__: cls for cls in (Sinusoid, Step, PaperDisturbance, Sum)}


def canonical(value: Any) -> Any:
    """A typed value's exact JSON form (what run ids hash, sweep.json holds).

    Floats stay floats (``json`` writes their ``repr``, which round-trips),
    tuples and arrays become lists, a disturbance its type and fields.
    """
    if isinstance(value, (Sinusoid, Step, PaperDisturbance, Sum)):
        document: dict[str, Any] = {"type": type(value).__name__}
        for f in dataclasses.fields(value):
            document[f.name] = canonical(getattr(value, f.name))
        return document
    if isinstance(value, np.ndarray):
        return [canonical(v) for v in value.tolist()]
    if isinstance(value, (tuple, list)):
        return [canonical(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value)
    return value


def canonical_text(value: Any) -> str:
    """:func:`canonical` as compact JSON text (hashable, order-exact)."""
    return json.dumps(canonical(value), sort_keys=True, separators=(",", ":"))


def _disturbance_from(document: Any) -> DisturbanceValue | None:
    if document is None:
        return None
    if not isinstance(document, dict) or document.get("type") not in _DISTURBANCES:
        raise TypeError(document)
    fields = {k: v for k, v in document.items() if k != "type"}
    if document["type"] == "Sum":
        fields["parts"] = tuple(_disturbance_from(p) for p in fields.get("parts", ()))
    return _DISTURBANCES[document["type"]](**fields)


def from_canonical(key: str, document: Any) -> Any:
    """The typed value of ``key`` whose :func:`canonical` form is ``document``.

    Raises:
        UnknownParameter, ParameterError: naming the key.
    """
    p = parameter(key)
    if p.kind == "disturbance":
        try:
            return _disturbance_from(document)
        except (TypeError, ValueError, ToolkitError):
            raise ParameterError(
                key, document, f"expected {_EXPECTED[p.kind]}"
            ) from None
    return p.check(document)


def shown(value: Any) -> str:
    """A value as a one-line message shows it."""
    if isinstance(value, str):
        return value if value.isprintable() else repr(value)
    if isinstance(value, (float, int, np.floating, np.integer)):
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, (tuple, list)):
        return "[" + ",".join(shown(v) for v in value) + "]"
    try:
        return canonical_text(value)
    except TypeError:
        return repr(value)
