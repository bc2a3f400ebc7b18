"""Paths from CSV files: Cartesian waypoints and joint trajectories.

Waypoints: a header row, then one row per point, columns ``x,y,z`` in [m] in
the robot's base frame, optional ``t`` in [s] (strictly increasing, >= 0:
the time of each point; without it the path is timed by speed and
acceleration limits), optional ``roll,pitch,yaw`` in [rad] (all three, URDF
convention, the frame's orientation at each point). Joints: ``t`` first,
then one column per joint in [rad] (or [m] for a prismatic joint), named as
in the URDF in any order, or ``q1..qN`` in the model's joint order. Blank
lines and lines starting with ``#`` are skipped; columns are separated by
commas. Every refusal is one :class:`~toolkit.exceptions.InvalidParameter`
line naming the file, the row (the header is row 1 when it is the first
line) and, where it applies, the column, and saying how to fix it.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ...exceptions import InvalidParameter
from .joints import MAX_SAMPLES, JointPath
from .waypoints import MAX_DISTANCE, MAX_POINTS, Waypoints

_POSITION = ("x", "y", "z")
_ANGLES = ("roll", "pitch", "yaw")
_WAYPOINT_COLUMNS = "x,y,z [m], optional t [s] and roll,pitch,yaw [rad]"


class _Table:
    """A CSV file's header and numeric rows, with the file lines they came from."""

    def __init__(self, path: Path, header: list[str], header_line: int):
        self.path = path
        self.header = header
        self.header_line = header_line
        self.lines: list[int] = []
        self.values: list[list[float]] = []

    def fail(self, line: int, message: str, column: str | None = None):
        """InvalidParameter naming the file, the row and the column."""
        where = f"{self.path} row {line}"
        if column is not None:
            where += f", column {column}"
        return InvalidParameter(f"{where}: {message}")

    def column(self, name: str) -> np.ndarray:
        """The values of one column, shape (N,)."""
        index = self.header.index(name)
        return np.array([row[index] for row in self.values])


#: The largest CSV file read [bytes]; a larger one (or an endless one such as
#: /dev/zero) is refused after reading this much, before any parsing.
MAX_FILE_BYTES = 16 * 2**20


def _read_text(path: Path, what: str) -> str:
    try:
        with path.open("rb") as file:
            data = file.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InvalidParameter(
            f"{path}: no such file; give the path of a {what} CSV file"
        ) from None
    except OSError as err:
        raise InvalidParameter(
            f"{path}: cannot read it ({err.strerror}); give a readable {what} CSV file"
        ) from None
    if len(data) > MAX_FILE_BYTES:
        raise InvalidParameter(
            f"{path} is larger than {MAX_FILE_BYTES // 2**20} MiB, more than a "
            f"{what} CSV file needs; give a smaller file"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InvalidParameter(
            f"{path} is not a CSV text file (byte {err.start} is not UTF-8 text); "
            f"save the {what} as a UTF-8 CSV file"
        ) from None


def _number(table: _Table, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise table.fail(
            line, f"'{text}' is not a number; write a decimal number", column
        ) from None
    if not math.isfinite(value):
        raise table.fail(line, f"{text} is not finite; give a finite number", column)
    return value


def _read_table(
    path: str | Path, what: str, columns_hint: str, max_rows: int
) -> _Table:
    """Header and rows of numbers; refuses empty, ragged, non-numeric files.

    At most ``max_rows`` data rows: the next one is refused before it is read.
    """
    path = Path(path)
    text = _read_text(path, what)
    reader = csv.reader(io.StringIO(text))
    table = None
    for fields in reader:
        cells = [f.strip() for f in fields]
        if not any(cells) or cells[0].startswith("#"):
            continue
        if table is None:
            table = _header(path, cells, reader.line_num, columns_hint)
            continue
        if len(table.values) == max_rows:
            raise table.fail(
                reader.line_num,
                f"more than {max_rows} {what} rows, the most a file may have; "
                "give fewer rows",
            )
        if len(cells) != len(table.header):
            raise table.fail(
                reader.line_num,
                f"{len(cells)} values for the {len(table.header)} columns "
                f"{','.join(table.header)}; give one value per column",
            )
        table.lines.append(reader.line_num)
        table.values.append(
            [
                _number(table, reader.line_num, name, cell)
                for name, cell in zip(table.header, cells)
            ]
        )
    if table is None:
        raise InvalidParameter(
            f"{path} is empty; write a header row ({columns_hint}) and one row "
            f"per {what} sample"
        )
    if len(table.values) < 2:
        raise InvalidParameter(
            f"{path} has {len(table.values)} data row(s) under its header; give at "
            "least 2"
        )
    return table


def _header(path: Path, cells: list[str], line: int, columns_hint: str) -> _Table:
    table = _Table(path, cells, line)
    for cell in cells:
        try:
            float(cell)
        except ValueError:
            continue
        raise table.fail(
            line, f"no header; the first row names the columns: {columns_hint}"
        )
    seen: set[str] = set()
    for cell in cells:
        if cell in seen:
            raise table.fail(line, f"column '{cell}' appears twice; name each once")
        seen.add(cell)
    return table


def _check_times(table: _Table) -> np.ndarray:
    times = table.column("t")
    lines = table.lines
    if times[0] < 0.0:
        raise table.fail(lines[0], f"time {times[0]:g} s is negative; start at 0", "t")
    for k in range(1, len(times)):
        if times[k] == times[k - 1]:
            raise table.fail(
                lines[k],
                f"time {times[k]:g} s repeats row {lines[k - 1]}; times must increase "
                "strictly (remove the duplicate row)",
                "t",
            )
        if times[k] < times[k - 1]:
            raise table.fail(
                lines[k],
                f"time {times[k]:g} s is before {times[k - 1]:g} s of row "
                f"{lines[k - 1]}; times must increase strictly (sort the rows)",
                "t",
            )
    return times


def read_waypoints(
    path: str | Path, speed: float | None = None, accel: float | None = None
) -> Waypoints:
    """Waypoints from a CSV file (format in the module docstring).

    Args:
        path: The file.
        speed: Largest speed [m/s] when the file has no ``t`` column (None:
            the :class:`~toolkit.task.paths.waypoints.Waypoints` default).
        accel: Largest acceleration [m/s^2], likewise.

    Raises:
        InvalidParameter: one line naming the file, the row and the column.
    """
    table = _read_table(path, "waypoint", _WAYPOINT_COLUMNS, MAX_POINTS)
    _check_waypoint_columns(table)
    points = np.stack([table.column(name) for name in _POSITION], axis=1)
    far = np.argwhere(np.abs(points) > MAX_DISTANCE)
    if far.size:
        k, j = (int(x) for x in far[0])
        raise table.fail(
            table.lines[k],
            f"{points[k, j]:g} m is more than {MAX_DISTANCE:g} m from the base; "
            "give positions in metres in the robot's base frame",
            _POSITION[j],
        )
    rpy = None
    if "roll" in table.header:
        rpy = np.stack([table.column(name) for name in _ANGLES], axis=1)
    limits = {k: v for k, v in (("speed", speed), ("accel", accel)) if v is not None}
    if "t" in table.header:
        if limits:
            raise table.fail(
                table.header_line,
                "the file has a t column, so path.speed and path.accel do not "
                "apply; drop the t column or the limits",
            )
        return Waypoints(points, times=_check_times(table), rpy=rpy)
    for k in range(1, len(points)):
        if np.linalg.norm(points[k] - points[k - 1]) < 1e-9:
            raise table.fail(
                table.lines[k],
                f"the same point as row {table.lines[k - 1]}; remove one, or add a "
                "t column to pause there",
            )
    return Waypoints(points, rpy=rpy, **limits)  # type: ignore[arg-type]


def _check_waypoint_columns(table: _Table) -> None:
    header = [name.lower() for name in table.header]
    table.header = header
    known = set(_POSITION) | set(_ANGLES) | {"t"}
    for name in header:
        if name not in known:
            raise table.fail(
                table.header_line,
                f"unknown column '{name}'; the columns are {_WAYPOINT_COLUMNS}",
            )
    missing = [name for name in _POSITION if name not in header]
    if missing:
        raise table.fail(
            table.header_line,
            f"missing column(s) {', '.join(missing)}; the columns are "
            f"{_WAYPOINT_COLUMNS}",
        )
    angles = [name for name in _ANGLES if name in header]
    if angles and len(angles) < 3:
        absent = [name for name in _ANGLES if name not in header]
        raise table.fail(
            table.header_line,
            f"columns roll, pitch, yaw come together, missing {', '.join(absent)}; "
            "give all three or none",
        )


def read_joint_trajectory(
    path: str | Path,
    joint_names: Sequence[str],
    lower: npt.ArrayLike,
    upper: npt.ArrayLike,
) -> JointPath:
    """A joint trajectory from a CSV file (format in the module docstring).

    Args:
        path: The file.
        joint_names: The model's joints, in order (the columns of q).
        lower: Lower position limits, shape (nj,), -inf where unbounded.
        upper: Upper position limits, shape (nj,), +inf where unbounded.

    Returns:
        The path, its q columns in ``joint_names`` order.

    Raises:
        InvalidParameter: one line naming the file, the row and the column
            (a joint outside its limits: the joint, the value, the limits).
    """
    names = list(joint_names)
    hint = f"t,{','.join(names)} (or t,q1..q{len(names)} in joint order)"
    table = _read_table(path, "joint trajectory", hint, MAX_SAMPLES)
    columns = _joint_columns(table, names, hint)
    times = _check_times(table)
    q = np.stack([table.column(column) for column in columns], axis=1)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    outside = (q < lower) | (q > upper)
    if outside.any():
        k, j = (int(x) for x in np.argwhere(outside)[0])
        raise table.fail(
            table.lines[k],
            f"{q[k, j]:+.4f} rad is outside the limits of joint {names[j]} "
            f"[{lower[j]:+.4f}, {upper[j]:+.4f}] rad; keep every joint within its "
            "URDF limits",
            columns[j],
        )
    joint_path = JointPath(times, q, tuple(names))
    between = joint_path.limit_violation(lower, upper)
    if between is not None:
        k, j, value = between
        raise InvalidParameter(
            f"{table.path} rows {table.lines[k]}-{table.lines[k + 1]}, column "
            f"{columns[j]}: the interpolated joint {names[j]} reaches "
            f"{value:+.4f} rad between them, outside its limits "
            f"[{lower[j]:+.4f}, {upper[j]:+.4f}] rad; add rows between them"
        )
    return joint_path


def _joint_columns(table: _Table, names: list[str], hint: str) -> list[str]:
    """The column of each joint, in ``names`` order."""
    header, line = table.header, table.header_line
    if header[0] != "t":
        raise table.fail(
            line, f"the first column must be t [s], got '{header[0]}'; write {hint}"
        )
    given = header[1:]
    ordered = [f"q{i + 1}" for i in range(len(names))]
    in_order = given[0] == "q1" and not any(g in names for g in given)
    columns = ordered if in_order else names
    for name in given:
        if name not in columns:
            raise table.fail(
                line,
                f"unknown joint '{name}'; the joints are {', '.join(names)} (or "
                f"name the columns q1..q{len(names)} in order)",
            )
    missing = [c for c in columns if c not in given]
    if missing:
        raise table.fail(
            line,
            f"missing joint(s) {', '.join(missing)}; give one column per joint: "
            f"{', '.join(columns)}",
        )
    return columns
