"""Parameter sweeps: controllers × a grid of ``--set`` values, run as batches.

:class:`SweepSpec` says what to run (a grid, and Monte Carlo draws of
:class:`Sample` keys); :func:`make_chunks` groups the runs into
batches; :func:`execute` runs them in this process or on Dask
(:func:`dask_client`); :class:`ResultStore` keeps one tidy row per run, per
chunk, resumable by run id. See ``docs/sweeps.md``.
"""

from .chunks import Chunk, make_chunks
from .exceptions import MissingDependency, SchedulerUnreachable, SweepError
from .execution import dask_client, execute
from .results import ResultStore, columns, metric_columns
from .runner import run_chunk
from .spec import (
    Axis,
    RunSpec,
    Sample,
    SweepSpec,
    parse_axis,
    parse_sample,
    scenario_of,
)

__all__ = [
    "Axis",
    "Chunk",
    "MissingDependency",
    "ResultStore",
    "RunSpec",
    "Sample",
    "SchedulerUnreachable",
    "SweepError",
    "SweepSpec",
    "columns",
    "dask_client",
    "execute",
    "make_chunks",
    "metric_columns",
    "parse_axis",
    "parse_sample",
    "run_chunk",
    "scenario_of",
]
