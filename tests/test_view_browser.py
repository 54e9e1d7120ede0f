"""The live view's page in a real headless browser: Debian's chromium driven by Playwright.

``neurosim view`` runs as a subprocess, as a user starts it; the page is loaded from the URL it
prints. What the page does is checked against the server itself: a second websocket (no browser
Origin, the token) asks the server for its status, and ``/api/system`` for its parameters.

Set ``NEUROSIM_VIEW_SCREENSHOT`` to a path to write the screenshot there (the README's
``docs/images/view.png`` is made so); by default it goes to a temporary directory.
"""

from __future__ import annotations

import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

import pytest

from neurosim.trace import Trace

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
if not Path(CHROMIUM).exists():
    pytest.skip("chromium is not installed (apt-get install chromium)", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api")
httpx = pytest.importorskip("httpx")
ws_client = pytest.importorskip("websockets.sync.client")

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = "systems/synthant.yaml"
# never a browser download: the system's chromium, without anything that reaches the network
BROWSER_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync"]
URL = re.compile(r"https?://\S+[?&]token=\S+")


class Server:
    """A ``neurosim view`` subprocess; its output is drained by a thread so it never blocks."""

    def __init__(self, *args: str):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "neurosim", "view", *args, "--no-browser", "--port", "0"],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._drain, daemon=True).start()
        self.url = self._wait_for_url(120.0)
        parts = urlsplit(self.url)
        self.base = f"{parts.scheme}://{parts.netloc}"
        self.token = parse_qs(parts.query)["token"][0]

    def _drain(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.output.append(line)
            self.lines.put(line)

    def _wait_for_url(self, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            m = URL.search(line)
            if m:
                return m.group(0)
        self.stop()
        raise AssertionError("neurosim view printed no URL:\n" + "".join(self.output))

    def get(self, path: str) -> httpx.Response:
        r = httpx.get(f"{self.base}{path}", params={"token": self.token}, timeout=30)
        r.raise_for_status()
        return r

    def status(self) -> dict[str, Any]:
        """The server's own status, asked on a socket of the test's (not the page's)."""
        ws_url = self.base.replace("http", "ws", 1) + f"/ws?token={self.token}"
        with ws_client.connect(ws_url, open_timeout=10) as ws:
            ws.send(json.dumps({"cmd": "status", "id": "test"}))
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                msg = ws.recv(timeout=10)
                if isinstance(msg, str) and json.loads(msg).get("type") == "status":
                    return json.loads(msg)
        raise AssertionError("no status message from the server")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def until(check: Callable[[], Any], timeout: float = 60.0, what: str = "") -> Any:
    """Poll ``check`` until it returns something true; fail after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what or check}")


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        yield b
        b.close()


def open_page(browser: Any, server: Server) -> Any:
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.set_default_timeout(60_000)  # a loaded machine (CI shares its cores) is slow, not wrong
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.errors = errors
    page.goto(server.url)
    page.wait_for_selector("#connection.on")
    return page


@pytest.fixture(scope="module")
def live(browser: Any) -> Iterator[tuple[Server, Any]]:
    server = Server(SYSTEM)
    page = open_page(browser, server)
    yield server, page
    page.close()
    server.stop()
    assert not page.errors, page.errors


def pause(server: Server, page: Any) -> int:
    """Pause from the page; the server's tick once it stands still."""
    page.click("#btn-pause")
    until(lambda: not server.status()["running"], what="the server to pause")
    return int(server.status()["tick"])


def test_arena_canvas_changes_between_frames(live: tuple[Server, Any]) -> None:
    server, page = live
    page.click("#btn-run")
    canvas = page.locator(".arena canvas")
    first_tick = until(lambda: canvas.get_attribute("data-tick") not in (None, "-1")
                       and canvas.get_attribute("data-tick"), what="a frame drawn")
    first = canvas.evaluate("c => c.toDataURL()")
    # the robot moves and its path grows: a later frame has other pixels
    until(lambda: canvas.evaluate("c => c.toDataURL()") != first, what="the arena to change")
    assert int(canvas.get_attribute("data-tick")) > int(first_tick)
    pause(server, page)  # ten episodes at full speed take seconds; a finished run takes no steps


def test_diagram_draws_every_connection_by_its_kind(live: tuple[Server, Any]) -> None:
    server, page = live
    system = server.get("/api/system").json()
    chips = page.eval_on_selector_all("#diagram g.group", "gs => gs.map(g => g.dataset.group)")
    assert sorted(chips) == sorted(g["name"] for g in system["groups"])
    heads = page.eval_on_selector_all(
        "#diagram path.wire", "ps => ps.map(p => p.getAttribute('marker-end'))")
    assert sorted(heads) == sorted(f"url(#head-{c['kind']})" for c in system["connections"])
    assert {"excitatory", "inhibitory"} <= {c["kind"] for c in system["connections"]}


def test_pause_stops_the_servers_tick(live: tuple[Server, Any]) -> None:
    server, page = live
    page.click("#btn-run")
    until(lambda: server.status()["running"], what="the server to run")
    tick = pause(server, page)
    time.sleep(1.0)
    assert server.status()["tick"] == tick
    page.wait_for_function("t => document.querySelector('#st-tick').textContent == t",
                           arg=str(tick))
    assert page.text_content("#st-running") == "paused"


def test_step_advances_the_tick_by_one(live: tuple[Server, Any]) -> None:
    server, page = live
    tick = pause(server, page)
    page.click("#btn-step")
    until(lambda: server.status()["tick"] == tick + 1, what=f"tick {tick + 1}")
    time.sleep(0.5)
    assert server.status()["tick"] == tick + 1
    page.fill("#step-n", "5")
    page.click("#btn-step-n")
    until(lambda: server.status()["tick"] == tick + 6, what=f"tick {tick + 6}")


def _live_parameter(server: Server, name: str) -> dict[str, Any]:
    params = server.get("/api/system").json()["parameters"]
    return next(p for p in params if p["live"] and p["path"].endswith(name))


def test_parameter_control_changes_the_server(live: tuple[Server, Any]) -> None:
    server, page = live
    pause(server, page)
    p = _live_parameter(server, ".neuron.persistence")
    new = round(float(p["value"]) / 2 + 0.1, 3)
    page.fill("#param-filter", p["path"])  # opens the owner's section
    box = page.locator(f'#params input[data-path="{p["path"]}"]')
    box.fill(str(new))
    box.press("Enter")
    page.wait_for_selector(f'#params input[data-path="{p["path"]}"].changed')
    assert _live_parameter(server, p["path"])["value"] == pytest.approx(new)
    assert f"persistence: {new}" in server.get("/api/yaml").text
    with page.expect_download() as download:
        page.click("#btn-yaml")
    assert download.value.suggested_filename == "synthant-view.yaml"
    assert Path(download.value.path()).read_text() == server.get("/api/yaml").text

    # a value the YAML refuses: the message is shown, the server keeps the value in force
    box.fill("-3")
    box.press("Enter")
    page.wait_for_selector("#param-error:not([hidden])")
    assert "persistence" in page.text_content("#param-error")
    assert box.input_value() == str(new)
    assert _live_parameter(server, p["path"])["value"] == pytest.approx(new)


def test_painted_clamp_drives_the_groups_act(live: tuple[Server, Any]) -> None:
    server, page = live
    pause(server, page)
    page.click('#diagram g.group[data-group="motor"]')
    card = page.locator('.card[data-group="motor"]')
    space = card.locator("canvas.space")
    space.click(position={"x": 18, "y": 18})  # cell 0 of the 4 x 1 lattice (28 px cells)
    assert card.locator("button.apply").text_content() == "apply to 1 painted cell"
    card.locator('select[aria-label="clamp mode"]').select_option("clamp")
    card.locator('input[aria-label="clamp value"]').fill("0.75")
    card.locator("button.apply").click()
    page.wait_for_selector("#clamps button[data-clamp]")
    clamps = server.status()["clamps"]
    assert [(c["group"], c["mode"], c["until"]) for c in clamps] == [("motor", "clamp", None)]

    page.click("#btn-step")
    space.hover(position={"x": 18, "y": 18})
    card.locator(".readout").filter(has_text="cell 0 (x 0, y 0): 0.7500").wait_for()

    page.click("#clamps button[data-clamp]")
    page.wait_for_selector("#clamps li.hint")
    assert server.status()["clamps"] == []


def test_screenshot(live: tuple[Server, Any], tmp_path: Path) -> None:
    server, page = live
    for group in ("hda_global", "motor"):
        if not page.locator(f'.card[data-group="{group}"]').count():
            page.click(f'#diagram g.group[data-group="{group}"]')
    # 300 ticks/s: a frame every ~10 ticks, so the drawn path follows the robot's turns
    page.fill("#speed", "300")
    page.press("#speed", "Enter")
    until(lambda: server.status()["speed"]["ticks_per_s"] == 300, what="speed 300")
    start = int(server.status()["tick"])
    page.click("#btn-run")
    until(lambda: server.status()["tick"] > start + 1200, timeout=60, what="1200 ticks")
    out = Path(os.environ.get("NEUROSIM_VIEW_SCREENSHOT", tmp_path / "view.png"))
    page.screenshot(path=str(out), full_page=False)
    pause(server, page)
    page.fill("#speed", "0")
    page.press("#speed", "Enter")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


def test_record_from_the_page_then_replay_it(live: tuple[Server, Any], browser: Any,
                                             tmp_path: Path) -> None:
    server, page = live
    start = pause(server, page)
    out = tmp_path / "from-the-page.h5"
    page.fill("#record-path", str(out))
    page.click("#btn-record")
    page.wait_for_selector("#btn-record.active")
    assert page.text_content("#record-state") == f"recording to {out}"
    assert server.status()["recording"] == str(out)
    page.fill("#step-n", "40")
    page.click("#btn-step-n")
    until(lambda: server.status()["tick"] == start + 40, what=f"tick {start + 40}")
    page.click("#btn-record")
    page.wait_for_selector("#btn-record:not(.active)")
    assert page.text_content("#record-state") == f"written: {out}"
    assert server.status()["recording"] is None

    with Trace(out) as tr:
        assert len(tr.ticks) == 40 and int(tr.ticks[-1]) == start + 39

    # the same page over the trace: seek instead of parameters, clamps and recording
    replay = Server(str(out))
    try:
        rpage = open_page(browser, replay)
        assert rpage.text_content("#mode") == "replay"
        for part in ("#params-panel", "#clamps-panel", "#recording", "#btn-reset"):
            assert rpage.locator(part).is_hidden(), part
        assert rpage.locator("#seek").is_visible()
        target = start + 20
        rpage.eval_on_selector(
            "#seek", "(s, t) => { s.value = t; s.dispatchEvent(new Event('change')); }", target)
        until(lambda: abs(replay.status()["tick"] - target) <= 1, what="the seek")
        canvas = rpage.locator(".arena canvas")
        until(lambda: canvas.get_attribute("data-tick") not in (None, "-1"), what="a frame drawn")
        assert not rpage.errors, rpage.errors
        rpage.close()
    finally:
        replay.stop()
