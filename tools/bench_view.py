"""Live view benchmark: closed-loop ticks/s with a page attached, against headless ``run``.

The SyntheticAnt (``systems/synthant.yaml``, compiled backend unless ``--backend``) runs
``--ticks`` ticks, no trace, in one process, alternately:

* headless: what :func:`neurosim.runner.run` does with no output, after its build;
* live: a :class:`~neurosim.view.live.LiveSession` at speed 0 (as fast as possible) behind the
  real server (uvicorn on a free port, in a thread), with a page attached: a websocket client
  in a thread subscribed to the arena panel and some fields (``--fields``), reading every
  frame and status. Timed from the ``run`` command until the session has run every tick.

Each is run ``--repeats`` times, interleaved (the load of the machine hits both alike); the
medians and their ratio (live / headless; the goal is 90 % or more) are printed on the wall
clock and on the process's CPU clock (all threads: on a loaded machine the wall clock
mostly measures the other processes), with the frames the page received.

Usage::

    python tools/bench_view.py [--ticks 10000] [--repeats 3] [--backend numpy|compiled]
"""

from __future__ import annotations

import argparse
import json
import statistics
import threading
import time
from pathlib import Path
from typing import Any

from neurosim.build import build
from neurosim.simulator import Simulator
from neurosim.spec import load
from neurosim.view.command import listen, serve
from neurosim.view.live import LiveSession
from neurosim.view.server import make_app

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "systems" / "synthant.yaml"
FIELDS = ["groups/motor/act", "groups/prox/act", "groups/cam_landmark/act",
          "groups/compass/act", "modules/arena/pose"]


def headless(overrides: list[str]) -> tuple[float, float]:
    """Return the wall and CPU seconds of :func:`neurosim.runner.run`'s simulation (no trace).

    What ``run(spec, None)`` does after its build (timed on its own, as the live session
    builds before its timing starts): the simulator's whole run and its finish.
    """
    sim = Simulator(build(load(SYSTEM, overrides)))
    t0, c0 = time.perf_counter(), time.process_time()
    sim.run(None, None)
    sim.finish()
    return time.perf_counter() - t0, time.process_time() - c0


def live(overrides: list[str], fields: list[str]) -> tuple[float, float, float, int]:
    """Return the wall and CPU seconds of the live session with a page attached, the CPU
    seconds of the session's thread alone, and the frames the page received.

    The CPU time is the whole process's: the session's, the server's and the page's threads.
    """
    from websockets.sync.client import connect

    spec = load(SYSTEM, overrides)
    session = LiveSession(spec, str(SYSTEM))
    session.start()
    sock = listen("127.0.0.1", 0)
    port = sock.getsockname()[1]
    app = make_app(session, "bench", {f"127.0.0.1:{port}"})
    server = serve(app, sock)
    srv = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    srv.start()
    frames = [0]
    done = threading.Event()

    def page(ws: Any) -> None:
        try:
            for msg in ws:
                if isinstance(msg, bytes):
                    frames[0] += 1
                if done.is_set():
                    return
        except Exception:  # the socket closes at the end
            return

    try:
        ws = connect(f"ws://127.0.0.1:{port}/ws?token=bench", origin=f"http://127.0.0.1:{port}")
        ws.send(json.dumps({"cmd": "subscribe", "fields": fields, "panels": ["arena"]}))
        reader = threading.Thread(target=page, args=(ws,), daemon=True)
        reader.start()
        time.sleep(0.5)  # the subscription is in place
        assert session._thread is not None and session._thread.ident is not None
        clock = time.pthread_getcpuclockid(session._thread.ident)
        t0, c0 = time.perf_counter(), time.process_time()
        s0 = time.clock_gettime(clock)
        ws.send(json.dumps({"cmd": "run"}))
        while not session.finished:  # seldom: a thread waking often takes the GIL from the run
            time.sleep(0.02)
        took, cpu = time.perf_counter() - t0, time.process_time() - c0
        own = time.clock_gettime(clock) - s0
        done.set()
        ws.close()
        reader.join(5)
    finally:
        server.should_exit = True
        srv.join(10)
        session.stop()
    return took, cpu, own, frames[0]


def main() -> None:
    """Run the benchmark and print the medians and their ratio."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ticks", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--backend", choices=("numpy", "compiled"))
    ap.add_argument("--fields", nargs="*", default=FIELDS)
    args = ap.parse_args()
    overrides = [f"ticks={args.ticks}"] + ([f"backend={args.backend}"] if args.backend else [])
    headless([*overrides[1:], "ticks=200"])  # warm: numba's cache, the plugins, the imports
    h: list[tuple[float, float]] = []
    v: list[tuple[float, float, float]] = []
    f: list[int] = []
    for _ in range(args.repeats):
        h.append(headless(overrides))
        *took, frames = live(overrides, args.fields)
        v.append((took[0], took[1], took[2]))
        f.append(frames)
    print(f"systems/synthant.yaml, {args.ticks} ticks, {args.repeats} repeats (medians); "
          f"the page: {len(args.fields)} fields + the arena panel, frames received "
          f"{', '.join(map(str, f))}")
    for i, clock in enumerate(("wall", "CPU")):
        rh = args.ticks / statistics.median(x[i] for x in h)
        rv = args.ticks / statistics.median(x[i] for x in v)
        print(f"{clock:>4} clock: headless run {rh:7.0f} ticks/s, live with a page {rv:7.0f} "
              f"ticks/s: live / headless {100 * rv / rh:5.1f} %")
    own = args.ticks / statistics.median(x[2] for x in v)
    print(f"the session thread alone: {own:7.0f} ticks/s of its CPU time (the rest of the "
          "live CPU time is the server's and the page's threads)")


if __name__ == "__main__":
    main()
