"""Meshcat's ZMQ/web server, bound to one interface (loopback by default).

meshcat 0.3.2 binds its ZMQ socket to 127.0.0.1 but its HTTP/websocket
server to every interface (``app.listen(port)`` in
``meshcat/servers/zmqserver.py``), although the URL it prints says
127.0.0.1. This wrapper passes the address to ``listen`` so the viewer is
reachable only where asked. Run as::

    python -m toolkit.meshcat_server [--host 127.0.0.1]

It prints ``zmq_url=...`` and ``web_url=...`` like ``meshcat-server``.
"""

from __future__ import annotations

import argparse
import signal
import sys


def main(argv: list[str] | None = None) -> None:
    """Start the bridge on the chosen host and serve until terminated."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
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
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
