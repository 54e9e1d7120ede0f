// The live view's page: loads the system, opens the socket, and hands status messages and frames
// to the parts of the page. Frames are only stored when they arrive; one animation-frame loop
// draws the latest, so a busy tab draws less often and never falls behind.

import { api, Connection } from "./protocol.js";
import { Controls, command, showMessage } from "./controls.js";
import { drawDiagram } from "./diagram.js";
import { makePanel } from "./arena.js";
import { GroupCard } from "./groups.js";
import { buildParams } from "./params.js";

const $ = (id) => document.getElementById(id);

async function main() {
  let system;
  try {
    system = await api("/api/system");
  } catch (err) {
    document.body.textContent = `neurosim view: ${err.message}`;
    return;
  }
  const live = system.mode === "live";
  document.title = `${system.name} - neurosim view`;
  $("system-name").textContent = system.name;
  $("mode").textContent = live ? "live" : "replay";
  $("mode").title = system.file;
  for (const n of document.querySelectorAll(".live-only")) n.hidden = !live;
  for (const n of document.querySelectorAll(".replay-only")) n.hidden = live;

  const groups = new Map(system.groups.map((g) => [g.name, g]));
  const cards = new Map();
  let dirty = false;
  const panels = new Map();
  for (const p of system.panels || []) panels.set(p.name, makePanel($("panels"), p));

  let refreshParams = null;
  let version;
  const subscribe = () => {
    // only what the server offers (a replay's unrecorded group has no field to ask for)
    const fields = [...new Set([...cards.values()].map((c) => c.field))]
      .filter((f) => app.fields.has(f));
    command(conn, { cmd: "subscribe", fields });
  };
  const conn = new Connection({
    onOpen: () => {
      $("connection").textContent = "connected";
      $("connection").className = "badge on";
      subscribe();
    },
    onClose: (ev) => {
      $("connection").textContent = ev.code === 1008 ? "refused" : "disconnected";
      $("connection").className = "badge off";
    },
    onStatus: (st) => {
      controls.status(st);
      // a rebuild (a change from this page or another) changed /api/system: show its values
      if (refreshParams && st.version !== version) {
        if (version !== undefined) api("/api/system").then((sys) => refreshParams(sys.parameters))
          .catch((err) => showMessage(err.message));
        version = st.version;
      }
    },
    onError: (msg) => showMessage(msg),
    onFrame: (frame) => {
      // time plots need every frame's sample; drawing waits for the next animation frame
      for (const card of cards.values()) card.frame(frame);
      for (const [name, panel] of panels) {
        if (frame.panels && name in frame.panels) panel.update(frame.panels[name], frame.tick, frame.episode);
      }
      dirty = true;
    },
  });
  const controls = new Controls(conn, system);

  const app = {
    conn, live, dt: system.dt, fields: new Set((system.fields || []).map((f) => f.name)),
    onClose: (card) => {
      cards.delete(card.group.name);
      $("plots-hint").hidden = cards.size > 0;
      subscribe();
    },
    onFieldsChanged: () => { if (conn.ws?.readyState === WebSocket.OPEN) subscribe(); },
  };
  const diagram = drawDiagram($("diagram"), system, app.fields, (name) => {
    diagram.select(name);
    if (cards.has(name)) {
      cards.get(name).node.scrollIntoView({ block: "nearest" });
      return;
    }
    cards.set(name, new GroupCard($("plots"), groups.get(name), app));
    $("plots-hint").hidden = true;
    app.onFieldsChanged();
    dirty = true;
  });

  refreshParams = live ? buildParams(conn, system) : null;

  const draw = () => {
    if (dirty) {
      dirty = false;
      for (const panel of panels.values()) panel.draw();
      for (const card of cards.values()) card.draw();
    }
    requestAnimationFrame(draw);
  };
  window.addEventListener("resize", () => { dirty = true; });
  requestAnimationFrame(draw);
}

main();
