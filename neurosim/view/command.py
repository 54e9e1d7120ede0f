"""The ``neurosim view`` command: build as ``run`` does, serve the page, stop on Ctrl-C."""

from __future__ import annotations

import argparse
import ipaddress
import secrets
import socket
import sys
import threading
import webbrowser
from pathlib import Path
from typing import Any

from ..errors import ConfigError, Location

__all__ = ["add_parser", "cmd_view", "listen", "serve"]

EPILOG = """examples:
  neurosim view systems/synthant.yaml                 # opens the page in the browser
  neurosim view systems/examples/wta_ring.yaml --port 0 --no-browser
  neurosim view traces/synthant.h5                    # replay a finished trace

The URL it prints carries the page's access token; anyone with it can steer the run.
exit codes: 0 stopped with Ctrl-C, 2 bad input (nothing was served), 1 failure.
"""

WILDCARDS = ("0.0.0.0", "::", "")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``view`` subcommand to ``neurosim``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``view`` parser.
    """
    p = subparsers.add_parser(
        "view", help="watch and steer a running system in the browser (or replay a trace)",
        description="Build a system exactly as `run` does and serve a live page that shows and "
                    "steers it (run, pause, step, speed, parameters, clamps, recording); given "
                    "a trace (.h5), replay it in the same page.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    from ..cli import system_arguments  # cli imports this module

    system_arguments(p, file_help="system YAML file, or an HDF5 trace to replay")
    p.add_argument("--seed", type=int, metavar="S", help="system seed")
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to serve on (default 127.0.0.1, this machine only)")
    p.add_argument("--port", type=int, default=8765, metavar="P",
                   help="port (default 8765; 0 picks a free one)")
    p.add_argument("--no-browser", action="store_true", help="print the URL, open no browser")
    return p


def _is_trace(path: Path) -> bool:
    return path.suffix.lower() in (".h5", ".hdf5")


def listen(host: str, port: int) -> socket.socket:
    """Return a socket bound to ``host:port`` and listening (port 0: a free port).

    Raises
    ------
    ConfigError
        When it cannot be bound (the port is taken, the host is not this machine's).
    """
    try:
        family = socket.AF_INET6 if ipaddress.ip_address(host or "0.0.0.0").version == 6 \
            else socket.AF_INET
    except ValueError:
        family = socket.AF_INET  # a host name
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
        sock.listen(128)  # connections wait in the backlog until the server accepts them
    except OSError as exc:
        sock.close()
        hint = "; --port 0 picks a free port" if port else ""
        raise ConfigError(f"cannot serve on {host}:{port}: {exc.strerror or exc}{hint}",
                          Location("<command line> --host/--port")) from None
    return sock


def serve(app: Any, sock: socket.socket) -> Any:
    """Return a uvicorn server for ``app`` on ``sock`` (call its ``run(sockets=[sock])``)."""
    import uvicorn

    from .server import MAX_MESSAGE

    config = uvicorn.Config(app, log_level="warning", lifespan="off", ws_max_size=MAX_MESSAGE,
                            timeout_graceful_shutdown=2)
    return uvicorn.Server(config)


def cmd_view(args: argparse.Namespace) -> int:
    """Serve the live view of ``args.file`` until Ctrl-C (``neurosim view``)."""
    try:
        from .server import make_app
    except ImportError as exc:  # the extra is not installed
        raise ConfigError(f"the live view needs its extra: pip install 'neurosim[view]' "
                          f"({exc})") from None
    path = Path(args.file)
    session: Any
    if _is_trace(path):
        from .replay import ReplaySession

        session = ReplaySession(path)
    else:
        from ..build import build
        from ..cli import _load
        from .live import LiveSession

        spec = _load(args, seed=args.seed)
        session = LiveSession(spec, args.file, build(spec))
    sock = listen(args.host, args.port)
    port = sock.getsockname()[1]
    wildcard = args.host in WILDCARDS
    if wildcard:
        print(f"warning: serving on every interface ({args.host or '*'}): anyone who can reach "
              "this machine and has the URL can steer the run", file=sys.stderr)
        shown = socket.gethostname()
        hosts = None
    else:
        shown = f"[{args.host}]" if ":" in args.host else args.host
        hosts = {f"{shown}:{port}"}
        if args.host == "127.0.0.1":
            hosts.add(f"localhost:{port}")
    token = secrets.token_urlsafe(24)
    url = f"http://{shown}:{port}/?token={token}"
    server = serve(make_app(session, token, hosts), sock)
    session.start()
    print(url, flush=True)
    if not args.no_browser:  # a console browser may block: never in the server's way
        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass  # uvicorn stops on Ctrl-C and raises it again once it has
    finally:
        session.stop()
        sock.close()
    return 0
