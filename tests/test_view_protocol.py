"""The live view's protocol without a browser (neurosim/view/PROTOCOL.md).

Sessions are driven through the starlette test client's websockets, as the page drives them
(helpers in tests/_view.py); tests/test_view_serving.py has the real server's side.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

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
from neurosim.view.live import LiveSession  # noqa: E402
from neurosim.view.server import make_app  # noqa: E402
from tests._view import (  # noqa: E402
    RING,
    ROOT,
    TOKEN,
    Page,
    assert_same_trace,
    page,
    wait_finished,
)

pytestmark = pytest.mark.timeout(120)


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
