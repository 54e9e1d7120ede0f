"""The HTTP and websocket side of the live view (starlette; see PROTOCOL.md).

One socket is two coroutines: the reader answers each command (in order, one at a time, so a
client that never reads its replies stops being read) and the sender, at most
:data:`~.session.FRAME_HZ` times a second, sends the session's latest snapshot if it is newer
than the socket's last frame, and a status about five times a second. A send that cannot go
out (a slow or stalled tab) holds only that socket's sender; the snapshots made meanwhile are
replaced, never queued, and counted as dropped.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import secrets
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from .session import FRAME_HZ, CommandError, Session, encode_frame

__all__ = ["STATIC", "make_app"]

STATIC = Path(__file__).with_name("static")
#: seconds between status messages
STATUS_EVERY = 0.2
#: the largest command a socket accepts (bytes); the page's are far smaller
MAX_MESSAGE = 1 << 20


class _Client:
    """One socket: its subscription and what it was sent."""

    def __init__(self, cid: int) -> None:
        self.id = cid
        self.fields: list[str] = []
        self.panels: list[str] | None = None
        self.seq = 0  # the snapshot of its last frame
        self.dirty = False  # its subscription changed since
        self.sent = 0
        self.dropped = 0
        self.lock = asyncio.Lock()  # one send at a time

    def dropped_by(self, latest: int) -> int:
        """Return the snapshots it skipped, up to snapshot ``latest`` (a stalled send counts)."""
        return self.dropped + max(0, latest - self.seq - 1) if self.seq else self.dropped


def make_app(session: Session, token: str, hosts: Collection[str] | None = None,
             static: Path = STATIC) -> Starlette:
    """Return the live view's ASGI app for ``session``.

    Parameters
    ----------
    session : Session
        A started :class:`~.live.LiveSession` or :class:`~.replay.ReplaySession`.
    token : str
        The access token every request but ``/static`` must carry (``?token=``).
    hosts : collection of str, optional
        The host names (with ``:port``) the page may be loaded from: a websocket's
        ``Origin`` must be ``http://`` one of them and the request's ``Host``. None: any host
        the request was sent to (a server bound to every interface).
    static : Path
        The page's files.
    """
    ids = itertools.count(1)
    clients: dict[int, _Client] = {}

    def token_ok(params: Any) -> bool:
        given = params.get("token")
        return isinstance(given, str) and secrets.compare_digest(given, token)

    def refused() -> Response:
        return PlainTextResponse("a valid token is required (the URL neurosim view printed)",
                                 status_code=403)

    async def index(request: Request) -> Response:
        if not token_ok(request.query_params):
            return refused()
        return FileResponse(static / "index.html", headers={"Cache-Control": "no-store"})

    async def api_system(request: Request) -> Response:
        if not token_ok(request.query_params):
            return refused()
        return JSONResponse(session.system())

    async def api_yaml(request: Request) -> Response:
        if not token_ok(request.query_params):
            return refused()
        text = await asyncio.to_thread(session.yaml)
        return PlainTextResponse(text, media_type="text/yaml")

    def origin_ok(ws: WebSocket) -> bool:
        origin = ws.headers.get("origin")
        if origin is None:  # not a browser: the token alone decides
            return True
        host = ws.headers.get("host", "")
        parts = urlsplit(origin)
        if parts.scheme != "http" or parts.netloc != host:
            return False
        return hosts is None or host in hosts

    async def socket(ws: WebSocket) -> None:
        if not token_ok(ws.query_params) or not origin_ok(ws):
            await ws.close(code=1008)
            return
        await ws.accept()
        client = _Client(next(ids))
        clients[client.id] = client
        session.subscribe(client.id, [], None)  # until it subscribes: the panels, no fields
        sender = asyncio.create_task(_send_loop(ws, client, session))
        try:
            await _read_loop(ws, client, session)
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            session.forget(client.id)
            clients.pop(client.id, None)

    app = Starlette(routes=[
        Route("/", index), Route("/api/system", api_system), Route("/api/yaml", api_yaml),
        WebSocketRoute("/ws", socket), Mount("/static", StaticFiles(directory=static)),
    ])
    app.state.clients = clients  # for tests and the benchmark: what each socket was sent
    return app


def _dropped(client: _Client, session: Session) -> int:
    snap = session.latest
    return client.dropped_by(snap.seq if snap is not None else 0)


async def _send(ws: WebSocket, client: _Client, text: str | None = None,
                data: bytes | None = None) -> None:
    async with client.lock:
        if data is not None:
            await ws.send_bytes(data)
        else:
            await ws.send_text(text or "")


async def _read_loop(ws: WebSocket, client: _Client, session: Session) -> None:
    while True:
        message = await ws.receive()
        if message["type"] == "websocket.disconnect":
            raise WebSocketDisconnect(message.get("code", 1000))
        reply = await _answer(message, client, session)
        await _send(ws, client, json.dumps(reply))
        status = session.status()
        status["frames_dropped"] = _dropped(client, session)
        await _send(ws, client, json.dumps(status))


async def _answer(message: Mapping[str, Any], client: _Client, session: Session) -> dict[str, Any]:
    """Return the reply to one websocket message (never raises for a bad message)."""
    reply: dict[str, Any] = {"type": "reply", "id": None, "ok": False}
    text = message.get("text")
    if text is None:
        reply["error"] = "commands are text messages (JSON)"
        return reply
    if len(text) > MAX_MESSAGE:
        reply["error"] = f"message too long ({len(text)} characters; at most {MAX_MESSAGE})"
        return reply
    try:
        msg = json.loads(text)
    except (ValueError, RecursionError) as exc:  # RecursionError: nested too deep
        reply["error"] = f"not JSON: {exc}"
        return reply
    if not isinstance(msg, dict):
        reply["error"] = "a command is a JSON object with \"cmd\""
        return reply
    reply["id"] = msg.get("id")
    try:
        if msg.get("cmd") == "subscribe":
            session.subscribe(client.id, msg.get("fields", []), msg.get("panels"))
            client.fields = list(msg.get("fields", []))
            client.panels = msg.get("panels")
            client.dirty = True
            extra: dict[str, Any] = {}
        else:
            extra = await asyncio.wrap_future(session.submit(msg))
    except CommandError as exc:
        reply["error"] = str(exc)
        return reply
    reply.update(extra)
    reply["ok"] = True
    return reply


async def _send_loop(ws: WebSocket, client: _Client, session: Session) -> None:
    try:
        await _frames(ws, client, session)
    except (WebSocketDisconnect, RuntimeError, OSError):
        pass  # the socket closed; its reader ends the connection


async def _frames(ws: WebSocket, client: _Client, session: Session) -> None:
    loop = asyncio.get_running_loop()
    last_status = 0.0
    while True:
        await asyncio.sleep(1.0 / FRAME_HZ)
        snap = session.latest
        if snap is not None and (snap.seq != client.seq or client.dirty):
            if client.seq and snap.seq > client.seq + 1:
                client.dropped += snap.seq - client.seq - 1
            client.seq, client.dirty = snap.seq, False
            await _send(ws, client, data=encode_frame(snap, client.fields, client.panels))
            client.sent += 1
        now = loop.time()
        if now - last_status >= STATUS_EVERY:
            last_status = now
            status = session.status()
            status["frames_dropped"] = _dropped(client, session)
            await _send(ws, client, json.dumps(status))
