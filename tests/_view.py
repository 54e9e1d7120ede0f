"""Helpers of the live view's tests: a page speaking the protocol, traces compared."""

from __future__ import annotations

import json
import struct
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from starlette.testclient import TestClient

from neurosim.spec import load
from neurosim.view.live import LiveSession
from neurosim.view.server import make_app

ROOT = Path(__file__).resolve().parents[1]
RING = str(ROOT / "systems/examples/wta_ring.yaml")
TOKEN = "t0ken"


class Page:
    """A websocket client speaking the protocol: commands, replies, frames."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.frames: list[tuple[dict[str, Any], bytes]] = []
        self.statuses: list[dict[str, Any]] = []

    def _take(self) -> dict[str, Any] | None:
        msg = self.ws.receive()
        if msg.get("bytes") is not None:
            self.frames.append(decode(msg["bytes"]))
            return None
        d = json.loads(msg["text"])
        if d["type"] == "status":
            self.statuses.append(d)
            return None
        return d

    def send(self, text: str) -> dict[str, Any]:
        """Send raw text; return the reply."""
        self.ws.send_text(text)
        while (d := self._take()) is None:
            pass
        return d

    def cmd(self, **msg: Any) -> dict[str, Any]:
        return self.send(json.dumps(msg))

    def ok(self, **msg: Any) -> dict[str, Any]:
        reply = self.cmd(**msg)
        assert reply["ok"], reply
        return reply

    def status(self) -> dict[str, Any]:
        self.ok(cmd="status")
        while True:  # the status sent right after the reply
            if self._take() is None and self.statuses:
                return self.statuses[-1]

    def frame(self, after: int = -1) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """Return the next frame of a tick after ``after``, its fields by name."""
        while True:
            self._take()
            for header, payload in self.frames:
                if header["tick"] > after:
                    self.frames.clear()
                    return header, {f["name"]: np.frombuffer(payload, "<f4", f["size"],
                                                             f["offset"])
                                    for f in header["fields"]}


def decode(data: bytes) -> tuple[dict[str, Any], bytes]:
    """Split a binary frame into its header and float32 payload."""
    n = struct.unpack("<I", data[:4])[0]
    header = json.loads(data[4:4 + n])
    start = 4 + n + (-(4 + n) % 4)
    return header, data[start:]


@contextmanager
def page(file: str = RING, overrides: tuple[str, ...] = (), session: Any = None
         ) -> Iterator[tuple[Page, Any, TestClient]]:
    """A started session of ``file``, its app and one connected page."""
    s = session or LiveSession(load(file, list(overrides)), file)
    s.start()
    client = TestClient(make_app(s, TOKEN, {"testserver"}))
    try:
        with client.websocket_connect(f"/ws?token={TOKEN}") as ws:
            yield Page(ws), s, client
    finally:
        s.stop()


def wait_finished(p: Page, limit: float = 60.0) -> dict[str, Any]:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        st = p.status()
        if st["finished"]:
            return st
        time.sleep(0.05)
    raise AssertionError("the run did not finish")


def datasets(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


def assert_same_trace(a: Path, b: Path) -> None:
    da, db = datasets(a), datasets(b)
    assert sorted(da) == sorted(db)
    for k in da:
        nan = da[k].dtype.kind == "f"  # NaN marks what was not there (a removed landmark)
        assert np.array_equal(da[k], db[k], equal_nan=nan), k
