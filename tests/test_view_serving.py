"""The live view's server for real: a stalled socket, replay, the SyntheticAnt, the command.

Helpers in tests/_view.py; the protocol's own tests are tests/test_view_protocol.py.
"""

from __future__ import annotations

import base64
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")

from neurosim.cli import main  # noqa: E402
from neurosim.runner import run  # noqa: E402
from neurosim.spec import load  # noqa: E402
from neurosim.trace import Trace  # noqa: E402
from neurosim.view.command import listen, serve  # noqa: E402
from neurosim.view.live import LiveSession  # noqa: E402
from neurosim.view.replay import ReplaySession  # noqa: E402
from neurosim.view.server import make_app  # noqa: E402
from tests._view import (  # noqa: E402
    RING,
    ROOT,
    TOKEN,
    assert_same_trace,
    page,
    wait_finished,
)

pytestmark = pytest.mark.timeout(120)

MIDPOINT = "processes.ring.groups.ring.neuron.midpoint"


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
