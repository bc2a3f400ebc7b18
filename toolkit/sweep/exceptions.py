"""Errors of the sweep runner, all derived from ToolkitError."""

from __future__ import annotations

from ..exceptions import ToolkitError


class SweepError(ToolkitError):
    """Base class of the errors a sweep raises on purpose."""


class SchedulerUnreachable(SweepError):
    """No Dask scheduler answers at the given address within the timeout."""


class MissingDependency(SweepError):
    """An optional package the sweep needs (Dask, pyarrow) is not installed."""
