"""The tidy results of a sweep: one row per run, written per chunk, then as CSV.

Columns, in order: ``run_id`` (stable, see :mod:`toolkit.sweep.spec`),
``index`` (position in the sweep), ``controller``, one column per varied
key, in a Monte Carlo sweep ``sample`` (the draw, 0 to N - 1) and one
numeric column per drawn key (the drawn value), ``status`` (``ok``,
``diverged`` or ``failed``), the metrics of the ``--json`` contract
flattened with dots (``rmse.x``, ``max_error.q1``, ``settling_time_s``,
``peak_torque.q1``, ``chattering_index.q1``, ``bound_violations``,
``diverged``, ``diverged_at_s``, ``divergence``, and ``rmse.ee``: see
:data:`EE_RMSE`),
``batch_size`` (runs simulated together) and ``error``/``warning`` text.
Metrics of a diverged or failed run are null.

Parameter columns are typed by the key's kind alone (:func:`stored_type`), so
every chunk of a folder has the same schema whatever the values: numbers
are float64, integers int64, booleans bool, per-joint vectors lists of
float64, names and disturbances text. The table (``results.csv``,
:meth:`ResultStore.table`) shows a vector axis whose every value has one
element as a number (``smc.k2=5,10,20``), any other as text (``5,8``).

A :class:`ResultStore` is a folder: ``chunks/chunk-<id>.parquet`` (one file
per finished chunk, written atomically, so an interrupted sweep keeps every
chunk it finished) and ``results.csv`` (every run of the sweep, by index).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import MissingDependency
from ..outputs import atomic_open
from ..sim.disturbances import DisturbanceValue
from ..study.experiment import Run
from ..study.parameters import parameter
from ..study.report import result_entry
from .spec import SweepPoint, SweepSpec

#: Status of a run that completed, diverged (a result) or could not run.
STATUSES = ("ok", "diverged", "failed")

#: Error text of a run whose chunk was lost (its worker died, again and
#: again): not the run's fault, so a resumed sweep runs it again.
LOST = "chunk failed on its worker"


def is_lost(row: dict[str, Any]) -> bool:
    """Whether a row records a lost chunk rather than the run's own outcome."""
    return row.get("status") == "failed" and str(row.get("error") or "").startswith(
        LOST
    )


#: Reasons a run has no metrics, in the figures' order (see :func:`failure_reason`).
FAILURES = ("bound left", "diverged otherwise", "failed to start")

#: Text of a divergence that left the PPSMC bound
#: (:class:`~toolkit.exceptions.BoundViolation`'s message).
BOUND_LEFT = "left its bound"


def failure_reason(row: dict[str, Any]) -> str | None:
    """Why a run has no metrics: one of :data:`FAILURES`, or None (``ok``).

    ``diverged`` rows split into ``bound left`` (the PPSMC error left its
    bound: a :class:`~toolkit.exceptions.BoundViolation`) and ``diverged
    otherwise`` (non-finite state or torque); ``failed`` rows are ``failed
    to start`` (the run could not be prepared or started).
    """
    status = row["status"]
    if status == "ok":
        return None
    if status == "failed":
        return "failed to start"
    return (
        "bound left"
        if BOUND_LEFT in str(row.get("divergence") or "")
        else ("diverged otherwise")
    )


def failure_rates(
    rows: Sequence[dict[str, Any]], spec: SweepSpec
) -> dict[str, dict[str, float]]:
    """Per controller, the share of its runs of each reason of :data:`FAILURES`.

    Also ``bound touched``: completed (``ok``) runs with ``bound_violations``
    > 0 (the error reached the bound but the run went on). The reasons
    partition the runs that are not ``ok``: they sum with the completed
    share to 1.
    """
    rates = {}
    for name in spec.controllers:
        mine = [r for r in rows if r["controller"] == name]
        count = max(len(mine), 1)
        reasons = [failure_reason(r) for r in mine]
        rates[name] = {kind: reasons.count(kind) / count for kind in FAILURES}
        rates[name]["bound touched"] = (
            sum(
                r["status"] == "ok" and (r.get("bound_violations") or 0) > 0
                for r in mine
            )
            / count
        )
    return rates


_PER_LABEL = ("rmse", "max_error")

#: Cartesian RMSE [m]: the norm of the per-axis RMSEs, which is the RMS of
#: the frame's position error norm, sqrt(mean |e|^2). Not in the --json
#: contract (computed from it: sqrt(rmse.x^2 + rmse.y^2 [+ rmse.z^2])).
EE_RMSE = "rmse.ee"


def ee_rmse(rmse: dict[str, float], axes: Sequence[str]) -> float:
    """The Cartesian RMSE [m] from the per-axis RMSEs (see :data:`EE_RMSE`)."""
    return math.sqrt(sum(rmse[a] ** 2 for a in axes))


_PER_JOINT = ("peak_torque", "chattering_index")


def joint_columns(metric: str, nv: int) -> list[str]:
    """The columns of a per-joint metric (``peak_torque.q1``, ...), joint order."""
    return [f"{metric}.q{i + 1}" for i in range(nv)]


def per_joint(row: dict[str, Any], metric: str, nv: int) -> np.ndarray:
    """A per-joint metric of a row, shape (nv,) (NaN where it is null)."""
    values = [row.get(name) for name in joint_columns(metric, nv)]
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def metric_columns(axes: Sequence[str], nv: int) -> list[str]:
    """The metric columns for reported ``axes`` and ``nv`` joints, in order."""
    joints = [f"q{i + 1}" for i in range(nv)]
    labels = [*axes, *joints]
    return [
        *(f"{m}.{label}" for m in _PER_LABEL for label in labels),
        "settling_time_s",
        *(name for m in _PER_JOINT for name in joint_columns(m, nv)),
        "bound_violations",
        "diverged",
        "diverged_at_s",
        "divergence",
        EE_RMSE,
    ]


#: Metric columns that are not numbers (a flag and a text).
_NOT_NUMERIC = ("diverged", "divergence")


def numeric_metrics(axes: Sequence[str], nv: int) -> list[str]:
    """The numeric metric columns (what ``--metric`` may rank or minimise)."""
    return [m for m in metric_columns(axes, nv) if m not in _NOT_NUMERIC]


def _scalar(key: str, values: Iterable[Any]) -> bool:
    """Whether a key's values show as numbers in the table."""
    kind = parameter(key).kind
    if kind == "vector":
        return all(len(v) == 1 for v in values)
    return kind in ("number", "integer")


def numeric_keys(spec: SweepSpec) -> frozenset[str]:
    """Varied keys whose every value shows as a number, and the drawn keys."""
    return frozenset(
        {
            *(a.key for a in spec.axes if _scalar(a.key, a.values)),
            *spec.sampled_keys,
        }
    )


def parameter_keys(spec: SweepSpec) -> tuple[str, ...]:
    """The parameter columns: varied keys, then ``sample`` and drawn keys."""
    if not spec.monte_carlo:
        return spec.varied_keys
    return (*spec.varied_keys, "sample", *spec.sampled_keys)


def _stored(key: str, value: Any) -> Any:
    """A typed value as its chunk column holds it (see :func:`stored_type`).

    A disturbance stays a value here: the :class:`ResultStore` writes its
    text.
    """
    if parameter(key).kind == "vector":
        return [float(x) for x in value]
    return value


def _shown(value: Any, scalar: bool) -> Any:
    """A stored value as the table shows it."""
    if not isinstance(value, list):
        return value
    if scalar:
        return value[0]
    return ",".join(f"{x:.12g}" for x in value)


def _base_row(spec: SweepSpec, run: SweepPoint) -> dict[str, Any]:
    row: dict[str, Any] = {
        "run_id": run.run_id,
        "index": run.index,
        "controller": run.controller,
    }
    if spec.monte_carlo:
        row["sample"] = run.sample
    for key, value in run.values:
        row[key] = _stored(key, value)
    return row


def flatten_entry(entry: dict, prefix: str = "") -> dict[str, Any]:
    """A --json entry with nested keys joined by dots (rmse.x, ...)."""
    flat: dict[str, Any] = {}
    for key, value in entry.items():
        if isinstance(value, dict):
            flat.update(flatten_entry(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def run_row(
    spec: SweepSpec,
    run: SweepPoint,
    result: Run,
    batch_size: int,
    warning: str | None,
    axes: Sequence[str] = (),
) -> dict[str, Any]:
    """The row of a simulated run (``ok`` or ``diverged``).

    ``axes`` are the Cartesian labels whose RMSEs make ``rmse.ee``.
    """
    row = _base_row(spec, run)
    row["status"] = "diverged" if result.result.diverged else "ok"
    entry = flatten_entry(result_entry(result))
    for key, value in entry.items():
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        row[key] = value
    if result.metrics is not None and axes:
        row[EE_RMSE] = ee_rmse(result.metrics.rmse, axes)
    row["batch_size"] = batch_size
    row["error"] = None
    row["warning"] = warning
    return row


def failed_row(spec: SweepSpec, run: SweepPoint, error: str) -> dict[str, Any]:
    """The row of a run that could not be prepared or simulated."""
    row = _base_row(spec, run)
    row["status"] = "failed"
    row["batch_size"] = 0
    row["error"] = error
    row["warning"] = None
    return row


def columns(spec: SweepSpec, axes: Sequence[str], nv: int) -> list[str]:
    """Every column of the sweep's table, in order."""
    return [
        "run_id",
        "index",
        "controller",
        *parameter_keys(spec),
        "status",
        *metric_columns(axes, nv),
        "batch_size",
        "error",
        "warning",
    ]


def _pyarrow() -> Any:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.csv
        import pyarrow.parquet
    except ImportError:
        raise MissingDependency(
            "sweeps need pyarrow: pip install 'smc-toolkit[sweep]'"
        ) from None
    return pyarrow


_TEXT = {"run_id", "controller", "status", "divergence", "error", "warning"}
_INTEGERS = {"index", "bound_violations", "batch_size", "sample"}


def stored_type(key: str) -> Any:
    """The Arrow type of a parameter column in the chunk files: by kind alone."""
    pa = _pyarrow()
    kind = parameter(key).kind
    return {
        "vector": pa.list_(pa.float64()),
        "number": pa.float64(),
        "integer": pa.int64(),
        "boolean": pa.bool_(),
    }.get(kind, pa.string())


def _column_type(spec: SweepSpec, name: str, table: bool) -> Any:
    pa = _pyarrow()
    if name in _TEXT:
        return pa.string()
    if name in _INTEGERS:
        return pa.int64()
    if name == "diverged":
        return pa.bool_()
    if name in spec.varied_keys or name in spec.sampled_keys:
        kind = stored_type(name)
        if table and pa.types.is_list(kind):
            return pa.float64() if name in numeric_keys(spec) else pa.string()
        return kind
    return pa.float64()


def _schema(spec: SweepSpec, names: Sequence[str], table: bool = False) -> Any:
    """The chunk files' schema, or (``table``) the table's."""
    pa = _pyarrow()
    return pa.schema([pa.field(n, _column_type(spec, n, table)) for n in names])


class ResultStore:
    """The folder of a sweep's results (see module docstring).

    Args:
        folder: Output folder (created if missing).
        spec: The sweep whose rows are written.
        names: The table's columns (:func:`columns`).
        disturbance_text: Writes a disturbance value of a varied key as its
            column's text (the programs pass
            :func:`toolkit.cli.parsing.format_disturbance`: the
            ``--disturbance`` form).
    """

    def __init__(
        self,
        folder: Path | str,
        spec: SweepSpec,
        names: Sequence[str],
        *,
        disturbance_text: Callable[[DisturbanceValue], str],
    ):
        """Bind the folder, the sweep, the columns and the disturbances' text."""
        self.folder = Path(folder)
        self.spec = spec
        self.names = list(names)
        self.disturbance_text = disturbance_text
        self._disturbance_keys = [
            k for k in spec.varied_keys if parameter(k).kind == "disturbance"
        ]
        self.chunk_folder = self.folder / "chunks"
        #: Chunk files that could not be read (path -> reason), skipped by
        #: :meth:`read_rows`: their runs count as not done.
        self.unreadable: dict[Path, str] = {}

    def chunk_files(self) -> list[Path]:
        """The finished chunk files, sorted by name."""
        if not self.chunk_folder.is_dir():
            return []
        return sorted(self.chunk_folder.glob("chunk-*.parquet"))

    def read_rows(self) -> dict[str, dict[str, Any]]:
        """Every row already written, by run id.

        A run's outcome (ok, diverged, failed on its own) wins over a row
        that records its chunk as lost (:func:`is_lost`), whatever file
        holds which; otherwise later files win. A file that does not read
        as a chunk of this sweep (empty, truncated, another schema) is
        skipped and noted in :attr:`unreadable`.
        """
        pa = _pyarrow()
        rows: dict[str, dict[str, Any]] = {}
        for path in self.chunk_files():
            try:
                table = pa.parquet.read_table(path)
                if "run_id" not in table.column_names:
                    raise ValueError("no run_id column")
            except (OSError, ValueError, pa.ArrowException) as err:
                self.unreadable[path] = " ".join(str(err).split())[:120]
                continue
            for row in table.to_pylist():
                old = rows.get(row["run_id"])
                if old is not None and is_lost(row) and not is_lost(old):
                    continue
                rows[row["run_id"]] = row
        return rows

    def remove_stale(self) -> list[Path]:
        """Remove temporary files a killed sweep left (``.NAME.*.tmp``).

        :func:`~toolkit.outputs.atomic_open` removes its temporary file on
        any error, but a SIGKILL leaves it: it is never a result (only the
        rename makes one), so a resumed sweep drops it. Returns the files.
        """
        stale = [
            *self.folder.glob(".*.tmp"),
            *(
                self.chunk_folder.glob(".chunk-*.tmp")
                if self.chunk_folder.is_dir()
                else ()
            ),
        ]
        for path in stale:
            path.unlink(missing_ok=True)
        return stale

    def done_ids(self) -> set[str]:
        """Ids of the runs with an outcome: what a resumed sweep skips."""
        return {k for k, row in self.read_rows().items() if not is_lost(row)}

    def write_chunk(self, chunk_id: str, rows: Iterable[dict[str, Any]]) -> Path:
        """Write one chunk's rows atomically; return the file."""
        pa = _pyarrow()
        self.chunk_folder.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pylist(
            [self._complete(self._as_text(r)) for r in rows],
            schema=_schema(self.spec, self.names),
        )
        path = self.chunk_folder / f"chunk-{chunk_id}.parquet"
        with atomic_open(path, "wb") as handle:
            pa.parquet.write_table(table, handle)
        return path

    def _complete(self, row: dict[str, Any]) -> dict[str, Any]:
        return {name: row.get(name) for name in self.names}

    def _as_text(self, row: dict[str, Any]) -> dict[str, Any]:
        """The row with its disturbance values as text (``none`` for None)."""
        row = dict(row)
        for key in self._disturbance_keys:
            if key in row and not isinstance(row[key], str):
                value = row[key]
                row[key] = "none" if value is None else self.disturbance_text(value)
        return row

    def table(self, runs: Sequence[SweepPoint]) -> list[dict[str, Any]]:
        """The rows of ``runs`` that are written, in sweep order, as shown.

        The parameter columns come from the runs themselves (their ids hash
        them), shown as :func:`numeric_keys` says.
        """
        written = self.read_rows()
        numeric = numeric_keys(self.spec)
        keys = [*self.spec.varied_keys, *self.spec.sampled_keys]
        rows = []
        for run in runs:
            if run.run_id not in written:
                continue
            row = self._complete(written[run.run_id])
            stored = self._as_text(_base_row(self.spec, run))
            for key in keys:
                row[key] = _shown(stored.get(key), key in numeric)
            rows.append(row)
        return rows

    def write_csv(
        self, rows: Sequence[dict[str, Any]], name: str = "results.csv"
    ) -> Path:
        """Write ``rows`` as CSV (header = the columns) atomically; return it."""
        pa = _pyarrow()
        table = pa.Table.from_pylist(
            [self._complete(r) for r in rows],
            schema=_schema(self.spec, self.names, table=True),
        )
        path = self.folder / name
        with atomic_open(path, "wb") as handle:
            pa.csv.write_csv(table, handle)
        return path
