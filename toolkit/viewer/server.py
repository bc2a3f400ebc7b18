"""The meshcat server process: host check, start, stop, and its entry point.

meshcat 0.3.2 binds its ZMQ socket to 127.0.0.1 but its HTTP/websocket
server to every interface (``app.listen(port)`` in
``meshcat/servers/zmqserver.py``), although the URL it prints says
127.0.0.1. :func:`main` passes the address to ``listen`` so the viewer is
reachable only where asked. Run as::

    python -m toolkit.viewer.server [--host 127.0.0.1]

It prints ``zmq_url=...`` and ``web_url=...`` like ``meshcat-server``.
:func:`start_server` runs it as a child process that dies with its parent.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time

from ..exceptions import ViewerError

LOOPBACK = "127.0.0.1"
#: Hosts that expose the viewer to this machine only.
LOCAL_HOSTS = (LOOPBACK, "localhost", "::1")
_SERVER_START_TIMEOUT = 20.0  # [s]
_RESOLVE_TIMEOUT = 0.8  # [s]
_PR_SET_PDEATHSIG = 1


def _resolve(host: str) -> list[str]:
    """Addresses of ``host``, within :data:`_RESOLVE_TIMEOUT` seconds."""
    found: list[list[str]] = []
    failure: list[str] = []

    def lookup() -> None:
        try:
            infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
            found.append(sorted({str(info[4][0]) for info in infos}))
        except (OSError, UnicodeError) as err:
            failure.append(str(err))

    thread = threading.Thread(target=lookup, daemon=True)
    thread.start()
    thread.join(_RESOLVE_TIMEOUT)
    if not found:
        reason = failure[0] if failure else "no answer in time"
        raise ViewerError(
            f"viewer host '{host}' does not resolve ({reason}); "
            "use 127.0.0.1 (the default) or an address of this machine",
            fix=("host", LOOPBACK),
        )
    return found[0]


def _is_local(address: str) -> bool:
    """True if a socket can be bound to ``address`` (port 0: no scan)."""
    family = socket.AF_INET6 if ":" in address else socket.AF_INET
    with contextlib.closing(socket.socket(family, socket.SOCK_STREAM)) as sock:
        try:
            sock.bind((address, 0))
        except OSError:
            return False
    return True


def check_host(host: str) -> None:
    """Check that the viewer can listen on ``host``, in well under a second.

    Call it before a long simulation: it resolves the name (with a timeout)
    and binds a socket to each address on port 0, so nothing is scanned.
    ``0.0.0.0`` and ``::`` (every interface) pass.

    Args:
        host: Interface name or address for the viewer's web server.

    Raises:
        ViewerError: the name does not resolve, or an address is not one of
            this machine's; the one-line message names the host and the fix.
    """
    for address in _resolve(host):
        if not _is_local(address):
            raise ViewerError(
                f"viewer host '{host}' ({address}) is not an address of this "
                "machine; use 127.0.0.1 (the default) and an SSH tunnel, or one of "
                "this machine's addresses",
                fix=("host", LOOPBACK),
            )


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Ask Linux to SIGTERM this process when its parent dies."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(
            _PR_SET_PDEATHSIG, signal.SIGTERM
        )


def start_server(host: str = LOOPBACK) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start ``python -m toolkit.viewer.server`` as a child process.

    The server dies with this process (PR_SET_PDEATHSIG on Linux, so even a
    SIGKILL of the parent takes it down) and is killed by
    :func:`stop_server`. A busy port moves to the next one: use the URLs
    returned.

    Args:
        host: Interface the web server listens on.

    Returns:
        (process, zmq_url, web_url).

    Raises:
        ViewerError: the server exits or does not report its URLs in time.
    """
    linux = sys.platform.startswith("linux")
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "toolkit.viewer.server", "--host", host],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=_die_with_parent if linux else None,  # noqa: PLW1509
    )
    assert proc.stdout is not None and proc.stderr is not None
    urls: dict[str, str] = {}
    text = ""
    deadline = time.monotonic() + _SERVER_START_TIMEOUT
    fd = proc.stdout.fileno()
    while len(urls) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            stop_server(proc)
            err = proc.stderr.read().decode(errors="replace").strip()
            last = err.splitlines()[-1] if err else "no output"
            raise ViewerError(f"the meshcat server did not start on {host}: {last}")
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            text += os.read(fd, 4096).decode(errors="replace")
            for line in text.splitlines():
                key, _, value = line.strip().partition("=")
                if key in ("zmq_url", "web_url") and value:
                    urls[key] = value
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen[bytes] | None) -> None:
    """Kill the server process and reap it (idempotent)."""
    if proc is None:
        return
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


def main(argv: list[str] | None = None) -> None:
    """Serve the meshcat bridge on the chosen host until terminated."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--host", default=LOOPBACK)
    args = parser.parse_args(argv)

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    make_app = ZMQWebSocketBridge.make_app

    def make_bound_app(bridge):
        app = make_app(bridge)
        listen = app.listen

        def bound_listen(port, **kwargs):
            return listen(port, address=args.host, **kwargs)

        app.listen = bound_listen
        return app

    ZMQWebSocketBridge.make_app = make_bound_app
    bridge = ZMQWebSocketBridge(host=args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # This is the server program, not library code: it owns its signals.
    # SIGTERM (also its parent's death) ends it at once: it has nothing to
    # flush, and a clean exit can wait on ZMQ's linger for a peer that is gone.
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    main()
