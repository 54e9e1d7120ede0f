"""The live view's protocol without a browser (neurosim/view/PROTOCOL.md).

Sessions are driven through the starlette test client's websockets, as the page drives them;
the stalled client runs against a real uvicorn server (the test client's in-memory socket
never pushes back).
"""

from __future__ import annotations

import base64
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import tracemalloc
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")
from starlette.testclient import TestClient  # noqa: E402
from starlette.websockets import WebSocketDisconnect  # noqa: E402

from neurosim.cli import main  # noqa: E402
from neurosim.runner import run  # noqa: E402
from neurosim.spec import load, loads  # noqa: E402
from neurosim.trace import Trace  # noqa: E402
from neurosim.view.command import listen, serve  # noqa: E402
from neurosim.view.live import LiveSession  # noqa: E402
from neurosim.view.replay import ReplaySession  # noqa: E402
from neurosim.view.server import make_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RING = str(ROOT / "systems/examples/wta_ring.yaml")
TOKEN = "t0ken"
pytestmark = pytest.mark.timeout(120)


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


# --- access ---------------------------------------------------------------------------------


def test_no_token_is_refused() -> None:
    s = LiveSession(load(RING), RING)
    client = TestClient(make_app(s, TOKEN, {"testserver"}))
    for url in ("/", "/api/system", "/api/yaml", "/?token=wrong", "/api/system?token=x"):
        assert client.get(url).status_code == 403, url
    assert client.get(f"/api/system?token={TOKEN}").status_code == 200
    for url in ("/ws", "/ws?token=wrong"):
        with pytest.raises(WebSocketDisconnect) as exc, client.websocket_connect(url):
            pass
        assert exc.value.code == 1008


def test_wrong_origin_is_refused() -> None:
    s = LiveSession(load(RING), RING)
    client = TestClient(make_app(s, TOKEN, {"testserver"}))
    for origin in ("http://evil.example", "https://testserver", "http://testserver:1"):
        with pytest.raises(WebSocketDisconnect) as exc, client.websocket_connect(
                f"/ws?token={TOKEN}", headers={"origin": origin}):
            pass
        assert exc.value.code == 1008, origin
    s.start()
    try:
        with client.websocket_connect(f"/ws?token={TOKEN}",
                                      headers={"origin": "http://testserver"}) as ws:
            assert Page(ws).ok(cmd="status")["ok"]
    finally:
        s.stop()


def test_malformed_and_unknown_messages_are_answered_and_change_nothing() -> None:
    with page() as (p, s, _):
        p.ok(cmd="step", n=3)
        bad = ["{not json", "[1, 2]", "42", json.dumps({"cmd": "fly"}), json.dumps({"n": 1}),
               json.dumps({"cmd": "step", "n": -1}), json.dumps({"cmd": "step", "n": "5"}),
               json.dumps({"cmd": "speed", "ticks_per_s": -1}),
               json.dumps({"cmd": "set", "path": "processes.ring.groups.ring.neuron.slope",
                           "value": "big"}),
               json.dumps({"cmd": "clamp", "group": "nope"}),
               json.dumps({"cmd": "clamp", "group": "ring", "cells": [[99, 0]]}),
               json.dumps({"cmd": "unclamp", "clamp_id": 7}),
               json.dumps({"cmd": "subscribe", "fields": ["groups/ring/nope"]}),
               json.dumps({"cmd": "seek", "tick": 0}), "[" * 100_000,
               json.dumps({"cmd": "clamp", "group": "ring", "value": float("nan")})]
        for text in bad:
            reply = p.send(text)
            assert reply["type"] == "reply" and reply["ok"] is False and reply["error"], text
        p.ws.send_bytes(b"\x00\x01")
        while (reply := p._take()) is None:
            pass
        assert reply["ok"] is False
        st = p.status()
        assert st["tick"] == 3 and not st["running"] and st["clamps"] == []
        assert p.cmd(cmd="fly", id="x")["id"] == "x"


# --- run controls ---------------------------------------------------------------------------


def test_pause_and_step() -> None:
    with page(overrides=("ticks=100000",)) as (p, s, _):
        p.ok(cmd="speed", ticks_per_s=2000)
        p.ok(cmd="run")
        time.sleep(0.3)
        p.ok(cmd="pause")
        t0 = p.status()["tick"]
        assert t0 > 0
        time.sleep(0.2)
        assert p.status()["tick"] == t0  # paused: nothing runs
        assert p.ok(cmd="step", n=5)["ticks"] == 5
        assert p.status()["tick"] == t0 + 5
        p.ok(cmd="step")
        assert p.status()["tick"] == t0 + 6
        header, _ = p.frame(after=t0 + 5)
        assert header["tick"] == t0 + 6


def test_frames_carry_the_subscribed_fields() -> None:
    with page() as (p, s, _):
        p.ok(cmd="subscribe", fields=["groups/ring/act", "groups/pool/act"])
        p.ok(cmd="step", n=10)
        header, fields = p.frame(after=9)
        assert header["tick"] == 10
        assert {f["name"]: f["shape"] for f in header["fields"]} == {
            "groups/ring/act": [24, 1], "groups/pool/act": [1, 1]}
        ring = s.built.groups["ring"].states["act"]
        assert np.array_equal(fields["groups/ring/act"], ring.astype(np.float32))


def test_stopping_the_server_closes_the_recording(tmp_path: Path) -> None:
    out = tmp_path / "part.h5"
    with page() as (p, s, _):
        p.ok(cmd="record", on=True, path=str(out))
        p.ok(cmd="step", n=12)
        assert p.status()["recording"] == str(out)
    with Trace(out) as tr:  # the page context stopped the session, as Ctrl-C does
        assert tr.attrs["status"] == "stopped" and len(tr) == 12


def test_live_run_without_changes_equals_run(tmp_path: Path) -> None:
    ref = tmp_path / "ref.h5"
    run(load(RING), ref)
    live = tmp_path / "live.h5"
    with page() as (p, s, _):
        assert p.ok(cmd="record", on=True, path=str(live))["path"] == str(live)
        p.ok(cmd="step", n=7)  # steps and runs in any pieces give the same run
        p.ok(cmd="run")
        st = wait_finished(p)
        assert st["tick"] == 300 and st["recording"] is None
    assert_same_trace(ref, live)
    with Trace(live) as tr:
        assert tr.attrs["status"] == "complete"


# --- parameters -----------------------------------------------------------------------------


MIDPOINT = "processes.ring.groups.ring.neuron.midpoint"


def test_parameter_change_takes_effect_on_the_next_tick_and_shows_in_the_trace(
        tmp_path: Path) -> None:
    ref = tmp_path / "ref.h5"
    run(load(RING), ref)
    live = tmp_path / "live.h5"
    with page() as (p, s, client):
        p.ok(cmd="record", on=True, path=str(live))
        p.ok(cmd="step", n=50)
        assert p.ok(cmd="set", path=MIDPOINT, value=0.4)["live"] is True
        params = {q["path"]: q for q in client.get(f"/api/system?token={TOKEN}").json()[
            "parameters"]}
        assert params[MIDPOINT]["value"] == 0.4
        assert p.status()["tick"] == 50
        p.ok(cmd="step", n=20)
        p.ok(cmd="record", on=False)
        text = client.get(f"/api/yaml?token={TOKEN}").text
    with Trace(ref) as a, Trace(live) as b:
        ra, rb = a.group("ring", "act"), b.group("ring", "act")
        va, vb = a.group("ring", "vm"), b.group("ring", "vm")
        assert len(rb) == 70
        assert np.array_equal(ra[:50], rb[:50])  # ticks 0..49 ran before the change
        assert np.array_equal(va[50], vb[50])  # the state carried over exactly ...
        assert not np.array_equal(ra[50], rb[50])  # ... and tick 50 used the new midpoint
        assert b.attrs["status"] == "stopped"
    # the export is a system file the loader takes, with the change
    assert loads(text, base=ROOT / "systems/examples").processes["ring"].groups[
        "ring"].neuron_type.params.midpoint == 0.4
    out = tmp_path / "edited.yaml"
    out.write_text(text)
    assert main(["validate", str(out)]) == 0


def test_bad_parameter_is_refused_with_the_validation_message() -> None:
    with page() as (p, s, _):
        p.ok(cmd="step", n=5)
        before = s.built.pool.copy()
        reply = p.cmd(cmd="set", path="processes.ring.groups.ring.neuron.persistence",
                      value=-0.5)
        assert not reply["ok"]
        assert "greater than or equal to 0" in reply["error"]
        assert "processes.ring.groups.ring.neuron.persistence" in reply["error"]
        reply = p.cmd(cmd="set", path="processes.ring.groups.ring.neuron.persistance", value=1)
        assert "did you mean" in reply["error"]
        assert np.array_equal(s.built.pool, before) and p.status()["version"] == 1


def test_module_parameter_waits_for_reset() -> None:
    pytest.importorskip("pymunk")
    path = "processes.arena.module.params.odour.sigma"
    with page(str(ROOT / "systems/synthant.yaml"), ("ticks=200",)) as (p, s, client):
        p.ok(cmd="step", n=3)
        assert p.ok(cmd="set", path=path, value=0.5)["live"] is False
        assert s.built.modules["arena"].module.params.odour.sigma == 0.25  # not yet
        p.ok(cmd="reset")
        assert s.built.modules["arena"].module.params.odour.sigma == 0.5
        assert p.status()["tick"] == 0
        sysj = client.get(f"/api/system?token={TOKEN}").json()
        assert [q["value"] for q in sysj["parameters"] if q["path"] == path] == [0.5]


# --- clamps ---------------------------------------------------------------------------------


def _with_stimuli(tmp_path: Path, stimuli: str) -> Path:
    f = tmp_path / "stim.yaml"
    f.write_text(f"include: [{RING}]\nstimuli:\n{stimuli}")
    return f


def test_clamp_matches_the_equivalent_stimuli_run(tmp_path: Path) -> None:
    values = [0.1 * (i % 7) for i in range(24)]
    ref = tmp_path / "ref.h5"
    stim = _with_stimuli(tmp_path, f"  - {{group: ring, mode: clamp, from_tick: 60, to_tick: 69,"
                                   f" values: {values}}}\n"
                                   "  - {group: pool, mode: add, from_tick: 80, to_tick: 84,"
                                   " values: 0.25}\n")
    run(load(stim), ref)
    live = tmp_path / "live.h5"
    with page() as (p, s, _):
        p.ok(cmd="record", on=True, path=str(live))
        p.ok(cmd="step", n=60)
        k = p.ok(cmd="clamp", group="ring", mode="clamp", value=values, ticks=10)["clamp_id"]
        assert p.status()["clamps"][0]["until"] == 69
        p.ok(cmd="step", n=20)
        p.ok(cmd="clamp", group="pool", cells=[[0, 0]], mode="add", value=0.25, ticks=5)
        p.ok(cmd="unclamp", clamp_id=k)  # over already: nothing changes
        p.ok(cmd="run")
        wait_finished(p)
    assert_same_trace(ref, live)


def test_clamp_of_chosen_cells_until_revoked() -> None:
    with page() as (p, s, _):
        p.ok(cmd="step", n=45)
        k = p.ok(cmd="clamp", group="ring", cells=[[3, 0], [20, 0]], mode="clamp",
                 value=[0.75, 0.5], ticks=None)["clamp_id"]
        act = lambda: s.built.groups["ring"].states["act"]  # noqa: E731 - rebuilt each time
        for _ in range(3):
            p.ok(cmd="step")
            assert act()[3] == 0.75 and act()[20] == 0.5
        p.ok(cmd="unclamp", clamp_id=k)
        p.ok(cmd="step", n=2)
        assert act()[20] != 0.5 and p.status()["clamps"] == []


# --- a stalled page -------------------------------------------------------------------------


class StalledSocket:
    """A websocket client that sends commands and never reads: its receive buffer fills."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /ws?token={TOKEN} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                           "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           f"Origin: http://127.0.0.1:{port}\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.sock.recv(1)  # byte by byte: nothing after the headers is read
        assert head.startswith(b"HTTP/1.1 101"), head

    def send(self, msg: dict[str, Any]) -> None:
        data, mask = json.dumps(msg).encode(), os.urandom(4)
        assert len(data) < 126
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(bytes([0x81, 0x80 | len(data)]) + mask + body)

    def close(self) -> None:
        self.sock.close()


def test_stalled_client_keeps_memory_bounded(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"  # 400x400 cells: a 640 kB frame
    big.write_text("neurosim: 1\nticks: 100000000\nprocesses:\n  p:\n    groups:\n"
                   "      g: {shape: [400, 400], neuron: {type: linear_threshold}}\n"
                   "stimuli:\n  - {group: g, mode: add, values: 0.001}\n")
    s = LiveSession(load(big), str(big))
    s.start()
    sock = listen("127.0.0.1", 0)
    port = sock.getsockname()[1]
    app = make_app(s, TOKEN, {f"127.0.0.1:{port}"})
    server = serve(app, sock)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    tracemalloc.start()
    try:
        # a page that subscribes, starts the run and never reads again
        ws = StalledSocket(port)
        ws.send({"cmd": "subscribe", "fields": ["groups/g/act"]})
        ws.send({"cmd": "run"})
        end = time.monotonic() + 60
        while s.tick == 0 and time.monotonic() < end:  # the first run may compile
            time.sleep(0.05)
        time.sleep(2.0)  # the socket buffers fill (a few frames; the kernel's, not ours)
        client = next(iter(app.state.clients.values()))
        base, tick0, sent0 = tracemalloc.get_traced_memory()[0], s.tick, client.sent
        dropped0 = client.dropped_by(s.latest.seq)
        time.sleep(2.0)
        grown = tracemalloc.get_traced_memory()[0] - base
        assert s.running and s.tick > tick0  # the simulation never waits for the page
        # 2 s at 30 frames/s of 640 kB would be 38 MB queued; the stalled socket takes none
        assert sent0 < 15 and client.sent - sent0 <= 1, (sent0, client.sent)
        assert client.dropped_by(s.latest.seq) - dropped0 > 20  # made meanwhile, never sent
        assert grown < 4e6, grown
        ws.close()
    finally:
        tracemalloc.stop()
        server.should_exit = True
        thread.join(10)
        s.stop()


# --- recording, replay, the SyntheticAnt, the command ---------------------------------------


def test_replay_seek_step_and_frames(tmp_path: Path) -> None:
    trace = tmp_path / "ring.h5"
    run(load(RING), trace)
    with page(session=ReplaySession(trace)) as (p, s, client):
        sysj = client.get(f"/api/system?token={TOKEN}").json()
        assert sysj["mode"] == "replay" and sysj["ticks"] == 300
        assert "groups/ring/act" in [f["name"] for f in sysj["fields"]]
        p.ok(cmd="subscribe", fields=["groups/ring/act"])
        assert p.ok(cmd="seek", tick=120)["tick"] == 120
        p.ok(cmd="step", n=3)
        header, fields = p.frame(after=122)
        assert header["tick"] == 123
        with Trace(trace) as tr:
            assert np.array_equal(fields["groups/ring/act"], tr.group("ring", "act")[123])
        assert "live run" in p.cmd(cmd="set", path=MIDPOINT, value=1.0)["error"]
        p.ok(cmd="speed", ticks_per_s=3000)
        p.ok(cmd="run")
        assert wait_finished(p)["tick"] == 299


def test_synthant_live_run_equals_run_with_the_arena_panel(tmp_path: Path) -> None:
    pytest.importorskip("pymunk")
    file = str(ROOT / "systems/synthant.yaml")
    ref = tmp_path / "ref.h5"
    run(load(file, ["ticks=400"]), ref)
    live = tmp_path / "live.h5"
    with page(file, ("ticks=400",)) as (p, s, client):
        panels = client.get(f"/api/system?token={TOKEN}").json()["panels"]
        assert [(q["name"], q["kind"]) for q in panels] == [("arena", "arena")]
        scene = panels[0]["scene"]
        assert len(scene["landmarks"]) == 10 and scene["nest"]["r"] > 0
        p.ok(cmd="subscribe", fields=["groups/motor/act"], panels=["arena"])
        p.ok(cmd="record", on=True, path=str(live))
        p.ok(cmd="step", n=150)
        header, fields = p.frame(after=149)
        pose = header["panels"]["arena"]["pose"]
        assert pose == s.built.modules["arena"].module.pose.tolist()
        assert "search" in header["panels"]["arena"]
        p.ok(cmd="run")
        wait_finished(p)
    assert_same_trace(ref, live)


def test_view_command_serves_until_ctrl_c(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    httpx = pytest.importorskip("httpx")
    bad = tmp_path / "bad.yaml"
    bad.write_text("neurosim: 1\nprocesses:\n  p:\n    groups:\n      g: {shape: -1}\n")
    assert main(["view", str(bad), "--no-browser", "--port", "0"]) == 2  # before serving
    err = capsys.readouterr()
    assert f"{bad}:5:" in err.err and err.out == ""
    proc = subprocess.Popen([sys.executable, "-m", "neurosim", "view", RING, "--no-browser",
                             "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url
        base, token = url.split("/?token=")
        assert httpx.get(f"{base}/api/system?token={token}").json()["name"] == "wta_ring"
        assert httpx.get(f"{base}/api/system").status_code == 403
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
    finally:
        proc.kill()
