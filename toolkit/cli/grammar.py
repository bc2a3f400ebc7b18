"""The text grammars of the sweep and tuning options, and of ``--spec`` files.

``--grid KEY=V1,V2,...`` (``V1;V2`` for vector values, ``LO:HI:N``,
``log:LO:HI:N``), ``--sample KEY=uniform:LO:HI`` (``normal:MEAN:STD``,
``loguniform:LO:HI``), ``--tune KEY=LOW:HIGH``, and the JSON document of
``--spec`` (hand-written text values, or a sweep's own ``sweep.json`` with
canonical typed values) become the typed objects of :mod:`toolkit.sweep`
here; the library parses no text. Errors name the option.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..exceptions import InvalidParameter
from ..study.parameters import from_canonical, parameters
from ..sweep.spec import DISTRIBUTIONS, FORMAT, Axis, Sample, spaced
from ..sweep.tuning import Bound
from .parsing import parse_assignment, parse_text, unknown_key

#: ``--sample`` forms, by distribution.
SAMPLE_FORMS = {name: f"{name}:{a}:{b}" for name, (a, b) in DISTRIBUTIONS.items()}


def _with_option(option: str, make: Callable[[], Any]) -> Any:
    """``make()``, its library error prefixed by the option."""
    try:
        return make()
    except InvalidParameter as err:
        raise InvalidParameter(f"{option} {err}") from None


def _known(key: str, option: str) -> None:
    if key not in parameters():
        raise unknown_key(key, option)


def _numbers(fields: Sequence[str]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True


def _spaced_values(text: str, key: str) -> tuple[float, ...] | None:
    """``LO:HI:N`` or ``log:LO:HI:N`` as numbers, or None for another form."""
    log = text.startswith("log:")
    fields = text[4:].split(":") if log else text.split(":")
    if len(fields) != 3 or not (log or _numbers(fields)):
        return None
    try:
        start, stop, count = float(fields[0]), float(fields[1]), int(fields[2])
    except ValueError:
        raise InvalidParameter(
            f"--grid {key}={text}: expected {'log:' if log else ''}LO:HI:N "
            "(numbers, N an integer >= 1)"
        ) from None
    return _with_option(
        f"--grid {key}={text}:", lambda: spaced(start, stop, count, log)
    )


def grid_values(text: str, key: str) -> tuple[Any, ...]:
    """The typed values of ``--grid KEY=TEXT`` (see the module docstring).

    Raises:
        InvalidParameter: an unknown key or a value that does not parse.
    """
    _known(key, "--grid")
    numbers = _spaced_values(text, key)
    if numbers is not None:
        return numbers
    separator = ";" if ";" in text else ","
    values = [v.strip() for v in text.split(separator)]
    if not all(values):
        raise InvalidParameter(f"--grid {key}: give at least one non-empty value")
    return tuple(parse_text(key, v, "--grid") for v in values)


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
    typed = grid_values(values.strip(), key)
    return _with_option("--grid", lambda: Axis(key, typed))


def parse_sample(text: str) -> Sample:
    """A :class:`~toolkit.sweep.Sample` from ``KEY=uniform:LO:HI`` (or ...).

    Raises:
        InvalidParameter: one line naming the option and the expected form.
    """
    key, sep, body = text.partition("=")
    key = key.strip()
    fields = body.strip().split(":")
    form = ", ".join(f"KEY={f}" for f in SAMPLE_FORMS.values())
    if not sep or not key or len(fields) != 3:
        raise InvalidParameter(f"--sample expects {form}, got '{text}'")
    name = fields[0].strip()
    _known(key, "--sample")
    if name not in DISTRIBUTIONS:
        raise InvalidParameter(
            f"--sample {text}: unknown distribution '{name}'; use {form}"
        )
    try:
        a, b = float(fields[1]), float(fields[2])
    except ValueError:
        raise InvalidParameter(
            f"--sample {text}: expected {SAMPLE_FORMS[name]} (numbers)"
        ) from None
    try:
        return Sample(key, name, a, b)
    except InvalidParameter as err:
        reason = str(err).removeprefix(f"{key}: ")
        raise InvalidParameter(f"--sample {text.strip()}: {reason}") from None


def sample_text(sample: Sample) -> str:
    """The distribution as ``--sample`` writes it (``uniform:1:2``)."""
    return f"{sample.distribution}:{sample.a:g}:{sample.b:g}"


def parse_bound(text: str) -> Bound:
    """``KEY=LOW:HIGH`` as a :class:`~toolkit.sweep.tuning.Bound`.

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
    return _with_option("--tune", lambda: Bound(key.strip(), *bounds))


# --- --spec documents -------------------------------------------------------

#: Largest ``--spec`` file read [bytes] (a sweep.json of the largest grid is
#: far smaller).
MAX_SPEC_BYTES = 16 * 2**20

#: Deepest nesting of arrays and objects a ``--spec`` document may have (a
#: spec has at most 4: grid, key, a vector value, its numbers).
MAX_SPEC_DEPTH = 32


def _depth(text: str) -> int:
    """Deepest nesting of ``[`` and ``{`` outside strings (no recursion)."""
    depth = deepest = 0
    in_string = escaped = False
    for char in text:
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def read_spec(path: Path, option: str = "--spec") -> object:
    """The JSON document of a ``--spec`` file, its size and shape bounded.

    Raises:
        InvalidParameter: one line naming the option and the file: a file
            that cannot be read or is not a regular file, larger than
            :data:`MAX_SPEC_BYTES`, not UTF-8, not JSON, or nested deeper
            than :data:`MAX_SPEC_DEPTH`.
    """
    where = f"{option} {path}"
    try:
        if not path.is_file():
            why = "is a folder" if path.is_dir() else "is not a regular file"
            if not path.exists():
                why = "does not exist"
            raise InvalidParameter(f"{where}: {why} (give a JSON file)")
        with path.open("rb") as handle:
            data = handle.read(MAX_SPEC_BYTES + 1)
    except OSError as err:
        raise InvalidParameter(f"{where}: {err.strerror}") from None
    if len(data) > MAX_SPEC_BYTES:
        raise InvalidParameter(
            f"{where}: larger than {MAX_SPEC_BYTES // 2**20} MiB; a spec is a "
            "small JSON file"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InvalidParameter(
            f"{where}: not UTF-8 text (byte {err.start}); save it as UTF-8 JSON"
        ) from None
    if _depth(text) > MAX_SPEC_DEPTH:
        raise InvalidParameter(
            f"{where}: nested deeper than {MAX_SPEC_DEPTH} levels; a spec is "
            "a flat JSON object (controllers, grid, set, ...)"
        )
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InvalidParameter(f"{where}: not JSON ({err})") from None
    except RecursionError:  # the depth check above makes this unreachable
        raise InvalidParameter(f"{where}: nested too deep") from None


KNOWN_FIELDS = (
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
    "format",
)


def _json_value(key: str, value: object, where: str) -> Any:
    """A document's value of ``key``: text as ``--set`` takes it, else canonical."""
    _known(key, where)
    if isinstance(value, str):
        return parse_text(key, value, where)
    if isinstance(value, bool) and parameters()[key].kind == "integer":
        value = int(value)  # old documents wrote true/false as 1/0
    return _with_option(f"{where}:", lambda: from_canonical(key, value))


def _texts(value: object, where: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise InvalidParameter(f"{where} must be a list")
    if not all(isinstance(v, str) for v in value):
        raise InvalidParameter(f"{where} must be a list of text")
    return tuple(value)


def _set_field(value: object, where: str) -> tuple[tuple[str, Any], ...]:
    """``set``: ``["KEY=VALUE", ...]``, ``[{KEY: VALUE}, ...]`` or ``{KEY: VALUE}``."""
    items = list(value.items()) if isinstance(value, dict) else value
    if isinstance(items, str) or not isinstance(items, Sequence):
        raise InvalidParameter(f"{where}: set must be a list")
    out: list[tuple[str, Any]] = []
    for item in items:
        if isinstance(item, str):
            out.append(parse_assignment(item, f"{where}: set"))
        elif isinstance(item, dict) and len(item) == 1:
            ((key, v),) = item.items()
            out.append((key, _json_value(key, v, f"{where}: set {key}")))
        elif isinstance(item, tuple) and len(item) == 2:
            out.append((item[0], _json_value(item[0], item[1], f"{where}: set")))
        else:
            raise InvalidParameter(
                f"{where}: set items are KEY=VALUE text or {{KEY: VALUE}}"
            )
    return tuple(out)


def _grid_field(value: object, where: str) -> tuple[Axis, ...]:
    if not isinstance(value, dict):
        raise InvalidParameter(f"{where}: grid must be an object key -> values")
    axes = []
    for key, values in value.items():
        if isinstance(values, str):
            typed = grid_values(values, key)
        elif isinstance(values, list):
            typed = tuple(_json_value(key, v, f"{where}: grid.{key}") for v in values)
        else:
            raise InvalidParameter(f"{where}: grid.{key} must be a list")
        axes.append(_with_option(f"{where}: grid", functools.partial(Axis, key, typed)))
    return tuple(axes)


def _sample_field(value: object, where: str) -> tuple[Sample, ...]:
    if not isinstance(value, dict):
        raise InvalidParameter(
            f'{where}: sample must be an object key -> "uniform:LO:HI"'
        )
    samples = []
    for key, dist in value.items():
        if isinstance(dist, str):
            samples.append(parse_sample(f"{key}={dist}"))
        elif isinstance(dist, dict) and set(dist) == {"distribution", "a", "b"}:
            make = functools.partial(
                Sample, key, dist["distribution"], dist["a"], dist["b"]
            )
            samples.append(_with_option(f"{where}: sample", make))
        else:
            raise InvalidParameter(
                f'{where}: sample must be an object key -> "uniform:LO:HI"'
            )
    return tuple(samples)


def _integer_field(value: object, name: str, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidParameter(f"{where}: {name} must be an integer")
    return value


def _text_field(value: object, name: str, where: str) -> str | None:
    if value is None and name == "ee_frame":
        return None
    if not isinstance(value, str):
        raise InvalidParameter(f"{where}: {name} must be text")
    return value


_FIELDS: dict[str, tuple[str, Callable[[object, str], Any]]] = {
    "controllers": ("controllers", lambda v, w: _texts(v, f"{w}: controllers")),
    "set": ("fixed", _set_field),
    "grid": ("axes", _grid_field),
    "sample": ("distributions", _sample_field),
    "samples": ("samples", lambda v, w: _integer_field(v, "samples", w)),
    "seed": ("seed", lambda v, w: _integer_field(v, "seed", w)),
    "robot": ("robot", lambda v, w: _text_field(v, "robot", w)),
    "ee_frame": ("ee_frame", lambda v, w: _text_field(v, "ee_frame", w)),
    "lock": (
        "lock",
        lambda v, w: None if v is None else _texts(v, f"{w}: lock"),
    ),
    "package_dirs": ("package_dirs", lambda v, w: _texts(v, f"{w}: package_dirs")),
}


def spec_from_document(document: object, where: str = "spec") -> dict[str, Any]:
    """Keyword arguments of :class:`~toolkit.sweep.SweepSpec` from a JSON spec.

    The document holds ``controllers`` (list), ``grid`` (object: key -> list
    of values, or one ``LO:HI:N``/``log:...`` text), ``set`` (a list of
    ``KEY=VALUE`` text or of ``{KEY: VALUE}``), ``sample`` (object: key ->
    ``"uniform:LO:HI"`` or ``{"distribution", "a", "b"}``), ``samples`` and
    ``seed`` (integers), and optionally ``robot``, ``ee_frame``, ``lock``,
    ``package_dirs`` and ``format``. A value is text as ``--set`` takes it,
    or the canonical JSON of a typed value (numbers, lists of numbers, a
    disturbance object): a sweep's ``sweep.json`` reads back as its spec.

    Raises:
        InvalidParameter: an unknown field, a value of the wrong type, or a
            ``format`` this version does not read.
    """
    if not isinstance(document, dict):
        raise InvalidParameter(f"{where}: expected a JSON object")
    unknown = sorted(set(document) - set(KNOWN_FIELDS))
    if unknown:
        raise InvalidParameter(
            f"{where}: unknown field(s) {', '.join(unknown)}; known: "
            f"{', '.join(sorted(KNOWN_FIELDS))}"
        )
    if document.get("format", FORMAT) != FORMAT:
        raise InvalidParameter(
            f"{where}: format {document['format']!r}; this smc-toolkit reads "
            f"format {FORMAT}"
        )
    kwargs: dict[str, Any] = {}
    for name, (argument, read) in _FIELDS.items():
        if name in document:
            kwargs[argument] = read(document[name], where)
    return kwargs
