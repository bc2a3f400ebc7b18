"""Where chunks run: in this process, on a local Dask cluster, or a scheduler.

:func:`dask_client` gives a ``distributed.Client``: to a scheduler already
running at an address (``tcp://HOST:PORT``; refused within
``timeout`` seconds when nobody answers), or to a :class:`LocalCluster` of
single-threaded worker processes it starts on 127.0.0.1 (no dashboard, no
fixed port: the scheduler's HTTP routes take a free loopback port) and
stops on exit. Its workers import the toolkit from the folder this process
imports it from (the folder is put first on their ``PYTHONPATH``).
:func:`execute` submits every chunk and hands each finished chunk's rows to
a callback as it arrives, in completion order.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ..exceptions import MissingDependency, SchedulerUnreachable, SweepError
from .chunks import Chunk
from .results import LOST, failed_row
from .runner import run_chunk

#: Called with each finished chunk and its rows.
OnChunk = Callable[[Chunk, list[dict]], None]

#: Makes the context the local cluster starts in (a program's signal guard).
Starting = Callable[[], contextlib.AbstractContextManager[Any]]


def toolkit_root() -> str:
    """The folder the ``toolkit`` package is imported from."""
    return str(Path(__file__).resolve().parents[2])


def worker_environment() -> dict[str, str]:
    """Environment of local workers: this toolkit first on ``PYTHONPATH``."""
    existing = os.environ.get("PYTHONPATH", "")
    parts = [toolkit_root(), *(p for p in existing.split(os.pathsep) if p)]
    return {"PYTHONPATH": os.pathsep.join(dict.fromkeys(parts))}


def max_workers() -> int:
    """Most local worker processes: 4 per CPU (each holds a few open files)."""
    return 4 * (os.cpu_count() or 1)


#: Loggers of Dask that talk on shutdown (worker deaths, closed comms).
QUIET_LOGGERS = ("distributed", "tornado", "asyncio")


@contextlib.contextmanager
def quiet_dask() -> Iterator[None]:
    """Silence Dask's loggers below CRITICAL while the client lives."""
    saved = {}
    for name in QUIET_LOGGERS:
        logger = logging.getLogger(name)
        saved[name] = logger.level
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for name, level in saved.items():
            logging.getLogger(name).setLevel(level)


def _connect(distributed: Any, scheduler: str, timeout: float) -> Any:
    """A client of ``scheduler``, or SchedulerUnreachable after ``timeout``.

    The connection is made in a thread: a server that accepts the socket
    but does not speak Dask's protocol (an HTTP server on the port) makes
    ``Client`` wait forever, whatever its own timeout.
    """
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = distributed.Client(scheduler, timeout=timeout)
        except BaseException as err:  # handed to the caller's thread
            box["error"] = err

    thread = threading.Thread(target=connect, daemon=True, name="dask-connect")
    thread.start()
    thread.join(timeout + 1.0)
    if thread.is_alive():
        raise SchedulerUnreachable(
            scheduler,
            f"no Dask scheduler answered within {timeout:g} s (something listens "
            "there, but not a Dask scheduler)",
        )
    err = box.get("error")
    if isinstance(err, (OSError, TimeoutError, ValueError)):
        raise SchedulerUnreachable(
            scheduler,
            f"no Dask scheduler answered within {timeout:g} s "
            f"({type(err).__name__}: {' '.join(str(err).split())})",
        )
    if err is not None:
        raise err
    return box["client"]


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise MissingDependency(
            "Dask is not installed: pip install 'smc-toolkit[sweep]', or run in "
            "this process",
            fix=("workers", "0"),
        ) from None
    return distributed


@contextlib.contextmanager
def dask_client(
    scheduler: str | None = None,
    workers: int = 1,
    timeout: float = 5.0,
    starting: Starting | None = None,
) -> Iterator[Any]:
    """A Dask client, closed (and its local cluster stopped) on exit.

    Args:
        scheduler: Address of a running scheduler (``tcp://127.0.0.1:8786``),
            or None to start a local cluster.
        workers: Worker processes of the local cluster (one thread each).
        timeout: Seconds to wait for the scheduler [s].
        starting: Makes the context manager the local cluster is started
            in, e.g. the programs' ``toolkit.cli.workers.starting_workers``
            (its workers ignore a terminal's Ctrl+C, and a Ctrl+C during
            the start is held until the cluster can be closed); an exception
            raised as it exits still closes the cluster. None: no context.

    Dask's loggers are quiet while it lives (a Ctrl+C or a dead worker
    prints no tracebacks from the workers or the comms).

    Raises:
        SchedulerUnreachable: no scheduler answered within ``timeout``
            (including a server there that does not speak Dask's protocol).
        SweepError: the local cluster did not start (a worker process died
            as it started).
        MissingDependency: Dask is not installed.
    """
    distributed = _distributed()
    with quiet_dask():
        if scheduler is not None:
            client = _connect(distributed, scheduler, timeout)
            try:
                yield client
            finally:
                client.close()
            return
        cluster = None
        try:
            with contextlib.nullcontext() if starting is None else starting():
                cluster = _local_cluster(distributed, workers)
            client = distributed.Client(cluster)
            try:
                yield client
            finally:
                client.close()
        finally:
            if cluster is not None:
                cluster.close()


def _local_cluster(distributed: Any, workers: int) -> Any:
    """A LocalCluster of ``workers`` single-threaded processes on 127.0.0.1."""
    try:
        return distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            # no dashboard, and the scheduler's own HTTP routes on a free
            # loopback port: the default claims 8787 (and warns when taken)
            scheduler_kwargs={
                "dashboard": False,
                "dashboard_address": "127.0.0.1:0",
            },
            silence_logs=logging.CRITICAL,
            env=worker_environment(),
        )
    except RuntimeError as err:  # "Nanny failed to start": a worker died
        raise SweepError(
            "the local Dask cluster did not start: a worker process died as it "
            f"started ({' '.join(str(err).split())}); run the command again, or in "
            "this process",
            fix=("workers", "0"),
        ) from None


def _chunk_failed(chunk: Chunk, err: BaseException) -> list[dict]:
    text = f"{LOST}: {type(err).__name__}: {err}"
    return [failed_row(chunk.spec, r, " ".join(text.split())) for r in chunk.runs]


def execute(chunks: Sequence[Chunk], on_chunk: OnChunk, client: Any = None) -> None:
    """Run every chunk; call ``on_chunk(chunk, rows)`` as each one finishes.

    Args:
        chunks: The chunks to run.
        on_chunk: Receives each finished chunk and its rows (one per run).
        client: A Dask client to submit to, or None to run the chunks one
            after the other in this process.

    A chunk whose worker dies is rescheduled by Dask on another worker (up
    to ``distributed.scheduler.allowed-failures`` times, 3 by default). A
    chunk whose task fails as a whole (an exception outside the runs, or
    too many dead workers) gives ``failed`` rows whose error starts with
    :data:`~toolkit.sweep.results.LOST`; the others go on, and a resumed
    sweep runs those again. On an exception
    (Ctrl+C included) the chunks not yet finished are cancelled.
    """
    if client is None:
        for chunk in chunks:
            on_chunk(chunk, run_chunk(chunk))
        return
    distributed = _distributed()
    futures = {
        client.submit(
            run_chunk, chunk, key=f"sweep-chunk-{chunk.chunk_id}", retries=1
        ): chunk
        for chunk in chunks
    }
    try:
        for future in distributed.as_completed(futures):
            chunk = futures.pop(future)
            try:
                rows = future.result()
            except Exception as err:  # the task failed: record its runs
                rows = _chunk_failed(chunk, err)
            on_chunk(chunk, rows)
            future.release()
    finally:
        if futures:
            client.cancel(list(futures))
