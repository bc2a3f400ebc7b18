"""Parameter sweeps: controllers × a grid of typed parameter values, run as batches.

:class:`SweepSpec` says what to run (a grid of :class:`Axis` values, and
Monte Carlo draws of :class:`Sample` keys); :func:`make_chunks` groups the
runs into batches; :func:`execute` runs them in this process or on Dask
(:func:`dask_client`); :class:`ResultStore` keeps one tidy row per run, per
chunk, resumable by run id. No text is parsed here: the command line's
grammars (``--grid``, ``--sample``, ``--tune``) live in :mod:`toolkit.cli`.
See ``docs/sweeps.md``.
"""

from ..exceptions import MissingDependency, SchedulerUnreachable, SweepError
from .chunks import Chunk, make_chunks
from .execution import dask_client, execute
from .results import ResultStore, columns, metric_columns
from .runner import run_chunk
from .spec import (
    FORMAT,
    Axis,
    RunSpec,
    Sample,
    SweepPoint,
    SweepSpec,
    scenario_of,
    spaced,
    spec_document,
)

__all__ = [
    "FORMAT",
    "Axis",
    "Chunk",
    "MissingDependency",
    "ResultStore",
    "RunSpec",
    "Sample",
    "SchedulerUnreachable",
    "SweepError",
    "SweepPoint",
    "SweepSpec",
    "columns",
    "dask_client",
    "execute",
    "make_chunks",
    "metric_columns",
    "run_chunk",
    "scenario_of",
    "spaced",
    "spec_document",
]
