"""What the page drives: a session thread that runs ticks and drains a command queue.

:class:`Session` is the part a live run (:mod:`.live`) and a replay (:mod:`.replay`) share: the
thread, the command queue drained between ticks, run / pause / step / speed, the achieved rate,
and the latest :class:`Snapshot` of the subscribed fields and panels, made at most
:data:`FRAME_HZ` times a second. The server never waits on the session and the session never
waits on the server: a socket reads ``latest`` when it can send; whatever was made in between
is dropped (one slot, never a queue).
"""

from __future__ import annotations

import json
import math
import queue
import struct
import threading
import time
from collections.abc import Iterable, Mapping
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FRAME_HZ", "CommandError", "Session", "Snapshot", "encode_frame"]

#: frames per second at most
FRAME_HZ = 30.0
#: wall time one run of ticks aims at when running as fast as possible (commands and frames
#: are seen between runs, so 30 ms keeps up with FRAME_HZ; each run of ticks has a fixed cost:
#: runs of 10 ms gave the SyntheticAnt 85 % of headless `run`'s ticks/s, of 30 ms 95-98 %,
#: tools/bench_view.py)
CHUNK_SECONDS = 0.03
#: the most ticks one run of ticks may take (keeps the page's frames coming)
MAX_CHUNK = 4096


class CommandError(Exception):
    """A command the session refuses: the reply's ``error``; nothing changed."""


@dataclass(frozen=True)
class Snapshot:
    """The state at one tick, as frames carry it (float32 copies, made by the session thread)."""

    seq: int
    tick: int
    time: float
    episode: int
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    panels: dict[str, Any] = field(default_factory=dict)
    #: the shape the page is told of each field (a group's ``[w, h]``; values stay flat)
    shapes: dict[str, list[int]] = field(default_factory=dict)


def encode_frame(snap: Snapshot, fields: Iterable[str], panels: Iterable[str] | None) -> bytes:
    """Return the binary frame of ``snap`` holding ``fields`` and ``panels`` (see PROTOCOL.md).

    Fields or panels the snapshot lacks are left out (a subscription made since).
    """
    entries, parts, offset = [], [], 0
    for name in fields:
        arr = snap.fields.get(name)
        if arr is None:
            continue
        entries.append({"name": name, "shape": snap.shapes.get(name, list(arr.shape)),
                        "offset": offset,
                        "size": int(arr.size)})
        parts.append(arr.astype("<f4", copy=False).tobytes())
        offset += 4 * arr.size
    chosen = snap.panels if panels is None else {k: snap.panels[k] for k in panels
                                                 if k in snap.panels}
    header = json.dumps({"tick": snap.tick, "time": snap.time, "episode": snap.episode,
                         "fields": entries, "panels": chosen},
                        separators=(",", ":"), default=_jsonable).encode()
    pad = b"\0" * (-(4 + len(header)) % 4)
    return b"".join([struct.pack("<I", len(header)), header, pad, *parts])


def _jsonable(v: Any) -> Any:
    """Return numpy scalars and arrays of a panel's state as JSON numbers and lists."""
    if isinstance(v, (np.ndarray, np.generic)):
        return v.tolist()
    raise TypeError(f"not JSON: {type(v).__name__}")


class Session:
    """The thread running a system (or a trace) for the page.

    Subclasses provide the ticks (:meth:`_advance`), their own commands (:meth:`_command`), the
    fields (:meth:`field_shapes`, :meth:`_values`), the panels (:meth:`_panel_states`), the
    system description (:meth:`system`) and where they are (:attr:`tick` ...).
    """

    mode = ""

    def __init__(self) -> None:
        self._commands: queue.Queue[tuple[dict[str, Any], Future[dict[str, Any]]] | None] = (
            queue.Queue())
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._wanted: dict[int, tuple[frozenset[str], frozenset[str] | None]] = {}
        self.running = False
        self.finished = False
        self.ticks_per_s = 0.0
        self.rate = 0.0
        self.error: str | None = None
        self.latest: Snapshot | None = None
        self._seq = 0
        self._last_snap = -math.inf
        self._anchor = (0.0, 0)  # (wall time, tick) the speed paces from
        self._rate_at = (time.monotonic(), 0)
        self._chunk = 1

    # --- what subclasses provide -----------------------------------------------------------

    @property
    def tick(self) -> int:
        """The next tick to run (live) or the tick shown (replay)."""
        raise NotImplementedError

    @property
    def time(self) -> float:
        """Seconds of simulated time at :attr:`tick`."""
        raise NotImplementedError

    @property
    def episode(self) -> int:
        """The current episode's index."""
        raise NotImplementedError

    def system(self) -> dict[str, Any]:
        """Return ``/api/system``'s JSON."""
        raise NotImplementedError

    def yaml(self) -> str:
        """Return ``/api/yaml``'s text."""
        raise NotImplementedError

    def field_shapes(self) -> dict[str, list[int]]:
        """Return the subscribable fields and their shapes."""
        raise NotImplementedError

    def panel_names(self) -> list[str]:
        """Return the names of the panels."""
        raise NotImplementedError

    def status_extra(self) -> dict[str, Any]:
        """Return the mode's own status entries."""
        return {}

    def _advance(self, n: int) -> int:
        """Run (or play) ``n`` ticks; return how many ran. Sets ``finished`` at the end."""
        raise NotImplementedError

    def _step(self, n: int) -> int:
        """Run exactly ``n`` ticks (fewer when the run ends); return how many ran."""
        done = 0
        while done < n and not self.finished and not self._stop.is_set():
            done += self._advance(min(n - done, MAX_CHUNK))
        return done

    def _values(self, names: Iterable[str]) -> dict[str, np.ndarray]:
        """Return float32 copies of the fields ``names`` at the current tick."""
        raise NotImplementedError

    def _panel_states(self, names: Iterable[str]) -> dict[str, Any]:
        """Return the per-frame state of the panels ``names``."""
        raise NotImplementedError

    def _command(self, cmd: str, msg: Mapping[str, Any]) -> dict[str, Any]:
        """Handle a command of the mode; raise CommandError to refuse it."""
        raise CommandError(f"unknown command '{cmd}'")

    def _close(self) -> None:
        """Release what the session holds (runs on its thread when it stops)."""

    # --- the server's side -----------------------------------------------------------------

    def start(self) -> None:
        """Start the session thread (paused)."""
        self._snapshot()
        self._thread = threading.Thread(target=self._main, name="neurosim-view-session",
                                        daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 30.0) -> None:
        """Stop the thread after its current run of ticks and close what it holds."""
        self._stop.set()
        self._commands.put(None)
        if self._thread is not None:
            self._thread.join(timeout)

    def submit(self, msg: dict[str, Any]) -> Future[dict[str, Any]]:
        """Queue a command for the session thread; the future gives the reply's fields."""
        fut: Future[dict[str, Any]] = Future()
        if self._stop.is_set():
            fut.set_exception(CommandError("the session has stopped"))
        else:
            self._commands.put((msg, fut))
        return fut

    def subscribe(self, client: int, fields: Any, panels: Any) -> None:
        """Set what the frames of socket ``client`` carry; raise CommandError if unknown."""
        if not isinstance(fields, list) or not all(isinstance(f, str) for f in fields):
            raise CommandError("'fields' must be a list of field names")
        if panels is not None and (not isinstance(panels, list)
                                   or not all(isinstance(p, str) for p in panels)):
            raise CommandError("'panels' must be a list of panel names")
        known = self.field_shapes()
        bad = [f for f in fields if f not in known]
        if bad:
            raise CommandError(f"unknown field '{bad[0]}' (/api/system lists the fields)")
        names = self.panel_names()
        badp = [p for p in panels or [] if p not in names]
        if badp:
            raise CommandError(f"unknown panel '{badp[0]}' (panels: {', '.join(names)})")
        with self._lock:
            self._wanted[client] = (frozenset(fields),
                                    None if panels is None else frozenset(panels))
        self._last_snap = -math.inf  # the next frame has them

    def forget(self, client: int) -> None:
        """Drop the subscription of a closed socket."""
        with self._lock:
            self._wanted.pop(client, None)

    def status(self) -> dict[str, Any]:
        """Return the status message."""
        return {"type": "status", "mode": self.mode, "tick": self.tick, "time": self.time,
                "episode": self.episode, "running": self.running, "finished": self.finished,
                "speed": {"ticks_per_s": self.ticks_per_s}, "rate": self.rate,
                "error": self.error, **self.status_extra()}

    # --- the thread ------------------------------------------------------------------------

    def _main(self) -> None:
        try:
            while not self._stop.is_set():
                if self.running and not self.finished:
                    wait = self._run_some()
                else:
                    wait = 0.2
                    self.rate = 0.0
                self._drain(wait)
                self._maybe_snapshot()
        finally:
            self.running = False
            self._close()

    def _drain(self, wait: float) -> None:
        """Handle the queued commands; wait up to ``wait`` s for the first one."""
        try:
            item = self._commands.get(timeout=wait) if wait > 0 else self._commands.get_nowait()
        except queue.Empty:
            return
        while item is not None:
            msg, fut = item
            try:
                fut.set_result(self._dispatch(msg))
            except CommandError as exc:
                fut.set_exception(exc)
            except Exception as exc:  # a failure inside the run: the page sees it, we go on
                self._failed(exc)
                fut.set_exception(CommandError(str(self.error)))
            try:
                item = self._commands.get_nowait()
            except queue.Empty:
                return

    def _run_some(self) -> float:
        """Run the ticks due now; return how long to wait for commands before the next ones."""
        now = time.monotonic()
        if self.ticks_per_s > 0:
            t0, k0 = self._anchor
            due = k0 + int((now - t0) * self.ticks_per_s) - self.tick
            if due <= 0:
                return min(0.05, (self.tick + 1 - k0) / self.ticks_per_s - (now - t0))
            if due > self.ticks_per_s:  # more than a second behind: do not race to catch up
                self._anchor = (now, self.tick)
                due = max(1, int(self.ticks_per_s * CHUNK_SECONDS))
            n = min(due, MAX_CHUNK)
        else:
            n = self._chunk
        start = time.perf_counter()
        try:
            done = self._advance(n)
        except Exception as exc:  # the run failed: stop, and say why in the status
            self._failed(exc)
            return 0.0
        took = time.perf_counter() - start
        if self.ticks_per_s <= 0 and done == n:  # aim at CHUNK_SECONDS per run of ticks
            if took < CHUNK_SECONDS / 2:
                self._chunk = min(MAX_CHUNK, self._chunk * 2)
            elif took > CHUNK_SECONDS * 2:
                self._chunk = max(1, self._chunk // 2)
        self._measure_rate()
        return 0.0

    def _failed(self, exc: Exception) -> None:
        """Stop a run that raised: it is over until a reset (its last tick is half done)."""
        self.running = False
        self.finished = True
        self.error = f"{type(exc).__name__}: {exc}"

    def _measure_rate(self) -> None:
        now = time.monotonic()
        t0, k0 = self._rate_at
        if now - t0 >= 0.5:
            self.rate = (self.tick - k0) / (now - t0)
            self._rate_at = (now, self.tick)

    def _set_running(self, on: bool) -> None:
        self.running = on
        now = time.monotonic()
        self._anchor = (now, self.tick)
        self._rate_at = (now, self.tick)

    def _dispatch(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        cmd = msg.get("cmd")
        if cmd == "run":
            if self.finished:
                raise CommandError("the run is over; reset to start again")
            self._set_running(True)
            return {}
        if cmd == "pause":
            self._set_running(False)
            self._snapshot()
            return {}
        if cmd == "step":
            n = msg.get("n", 1)
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise CommandError("'n' must be an integer >= 1")
            if self.finished:
                raise CommandError("the run is over; reset to start again")
            self._set_running(False)
            done = self._step(n)
            self._snapshot()
            return {"ticks": done}
        if cmd == "speed":
            return self._speed(msg)
        if cmd == "status":
            return {}
        if not isinstance(cmd, str):
            raise CommandError("a command needs \"cmd\": a string")
        reply = self._command(cmd, msg)
        self._snapshot()
        return reply

    def _speed(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        if "ticks_per_s" in msg:
            v = msg["ticks_per_s"]
            if not _number(v) or not v >= 0 or not math.isfinite(v):
                raise CommandError("'ticks_per_s' must be a number >= 0 (0: as fast as possible)")
            self.ticks_per_s = float(v)
        elif "realtime" in msg:
            v = msg["realtime"]
            if not _number(v) or not v > 0 or not math.isfinite(v):
                raise CommandError("'realtime' must be a number > 0")
            self.ticks_per_s = float(v) / self.dt
        else:
            raise CommandError("speed needs 'ticks_per_s' or 'realtime'")
        self._set_running(self.running)
        return {"ticks_per_s": self.ticks_per_s}

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        raise NotImplementedError

    def _maybe_snapshot(self) -> None:
        if time.monotonic() - self._last_snap >= 1.0 / FRAME_HZ:
            if self.latest is None or self.latest.tick != self.tick or self._last_snap < 0:
                self._snapshot()

    def _snapshot(self) -> None:
        """Make the latest snapshot of everything some socket wants (the session thread)."""
        with self._lock:
            wanted = list(self._wanted.values())
        fields = frozenset().union(*(f for f, _ in wanted)) if wanted else frozenset()
        panels: set[str] = set()
        for _, p in wanted:
            panels |= set(self.panel_names()) if p is None else p
        self._seq += 1
        shapes = self.field_shapes()
        self.latest = Snapshot(self._seq, self.tick, self.time, self.episode,
                               self._values(sorted(fields)), self._panel_states(sorted(panels)),
                               {f: shapes[f] for f in fields if f in shapes})
        self._last_snap = time.monotonic()


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)
