"""The local Dask workers of the sweep and tune programs, out of a Ctrl+C's reach.

A terminal's Ctrl+C sends SIGINT to the whole foreground process group: the
program and every worker process of its local Dask cluster. Workers that
take it die printing tracebacks while the program goes on. The programs
start their cluster inside :func:`starting_workers`: SIGINT is blocked in
the calling thread while the cluster starts, so every thread the cluster
creates then (its event loop, the nannies' process watchers) and every
worker process those spawn, restarted ones included, keep it blocked for
good (a signal mask is inherited by new threads and across fork and exec).
The workers never see a Ctrl+C; the program does, once the cluster is up,
and stops them as it closes the cluster. (multiprocessing's resource
tracker unblocks SIGINT in the thread that first starts a process, so it is
started here first, before the mask is set.) A Ctrl+C or SIGTERM that arrives
while the cluster starts is held until it is up (then it can be closed).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


@contextlib.contextmanager
def starting_workers() -> Iterator[None]:
    """Start a local cluster inside this block: its workers ignore Ctrl+C.

    SIGINT is blocked in this thread (and in every thread and process started
    meanwhile) and SIGINT and SIGTERM are recorded while the block runs; on
    exit the previous mask and handlers come back and the first held signal
    is delivered (KeyboardInterrupt, or the SIGTERM handler's exception).
    Off the main thread, or without ``pthread_sigmask``, nothing is held.
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "pthread_sigmask"
    ):
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    held: list[signal.Signals] = []
    previous = {
        number: signal.signal(number, lambda n, _frame: held.append(signal.Signals(n)))
        for number in (signal.SIGINT, signal.SIGTERM)
    }
    # (a Ctrl+C that the kernel hands to another thread, one that was there
    # before, e.g. a BLAS thread, reaches the recording handler instead)
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending one: now
        if held:
            handler = previous[held[0]]
            if callable(handler):
                handler(held[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(held[0])
