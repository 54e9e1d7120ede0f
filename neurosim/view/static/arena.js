// Module panels: the arena of a `synthant.arena` module (PROTOCOL.md, "Panels"), and a plain
// JSON view for any other kind a plugin module offers.

import { fitCanvas } from "./plots.js";

const MAX_PATH = 60000; // poses kept per episode (x, y pairs): bounded memory on long runs

function hueColour(deg, alpha = 1) {
  return `hsla(${((deg % 360) + 360) % 360}, 75%, 48%, ${alpha})`;
}

function el(tag, cls, parent) {
  const node = document.createElement(tag);
  if (cls) node.className = cls;
  parent?.appendChild(node);
  return node;
}

/** The panel box of a module: a heading and a body. */
function box(container, name, kind) {
  const panel = el("div", `panel ${kind}`, container);
  const h = el("h2", "", panel);
  h.textContent = `${name} `;
  el("span", "hint", h).textContent = kind;
  return panel;
}

export class ArenaPanel {
  constructor(container, name, scene) {
    this.scene = scene;
    const panel = box(container, name, "arena");
    this.canvas = el("canvas", "", panel);
    this.canvas.id = `panel-${name}`;
    const legend = el("div", "legend", panel);
    legend.innerHTML = "<span>&#9679; robot, its path this episode</span>"
      + "<span style=\"color:#c0392b\">&#10010; search target</span>"
      + "<span style=\"color:#8e44ad\">&middot; search anchors</span>"
      + "<span class=\"hint\">dashed: removed landmark</span>";
    this.path = new Float32Array(2 * MAX_PATH);
    this.count = 0;
    this.lastTick = -1;
    this.episode = null;
    this.state = null;
  }

  /** Take a frame's state; the path restarts when the tick goes back or the episode changes. */
  update(state, tick, episode) {
    if (tick < this.lastTick || episode !== this.episode) this.count = 0;
    this.lastTick = tick;
    this.episode = episode;
    this.state = state;
    const pose = state?.pose;
    if (pose && this.count < MAX_PATH) {
      this.path[2 * this.count] = pose[0];
      this.path[2 * this.count + 1] = pose[1];
      this.count += 1;
    }
  }

  draw() {
    const { ctx, w, h } = fitCanvas(this.canvas);
    const s = this.scene;
    const [W, H] = s.size;
    const m = 14;
    const k = Math.min((w - 2 * m) / W, (h - 2 * m) / H);
    const ox = (w - k * W) / 2;
    const oy = (h - k * H) / 2;
    // world y points up, as in the trajectory plots
    const X = (x) => ox + k * x;
    const Y = (y) => oy + k * (H - y);
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = "#fcfcfa";
    ctx.fillRect(X(0), Y(H), k * W, k * H);

    const feeder = s.odour?.source ?? s.feeder?.xy;
    const sigma = s.odour?.sigma;
    if (feeder && sigma > 0) {
      // C(x) = exp(-d^2 / 2 sigma^2): a gradient out to 3 sigma, and a ring at 1 sigma
      const g = ctx.createRadialGradient(X(feeder[0]), Y(feeder[1]), 0,
        X(feeder[0]), Y(feeder[1]), 3 * sigma * k);
      for (let i = 0; i <= 6; i++) {
        const d = (i / 6) * 3;
        g.addColorStop(i / 6, `rgba(214, 137, 16, ${0.28 * Math.exp(-d * d / 2)})`);
      }
      ctx.fillStyle = g;
      ctx.fillRect(X(0), Y(H), k * W, k * H);
      ctx.setLineDash([2, 4]);
      ctx.strokeStyle = "rgba(214, 137, 16, 0.7)";
      ctx.beginPath();
      ctx.arc(X(feeder[0]), Y(feeder[1]), sigma * k, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.setLineDash([]);
    }

    ctx.fillStyle = "#a5a5a5";
    ctx.strokeStyle = "#555";
    ctx.lineWidth = 1;
    for (const poly of s.obstacles || []) {
      ctx.beginPath();
      poly.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
    ctx.strokeStyle = "#111";
    ctx.lineWidth = 2;
    ctx.strokeRect(X(0), Y(H), k * W, k * H);
    for (const [x0, y0, x1, y1] of s.walls || []) {
      ctx.beginPath();
      ctx.moveTo(X(x0), Y(y0));
      ctx.lineTo(X(x1), Y(y1));
      ctx.stroke();
    }

    ctx.font = "11px sans-serif";
    ctx.textAlign = "center";
    for (const [name, disc, fill] of [["nest", s.nest, "#c49c94"], ["feeder", s.feeder, "#98df8a"]]) {
      if (!disc) continue;
      ctx.fillStyle = fill;
      ctx.strokeStyle = "#666";
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.arc(X(disc.xy[0]), Y(disc.xy[1]), Math.max(3, disc.r * k), 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
      ctx.fillStyle = "#333";
      ctx.fillText(name, X(disc.xy[0]), Y(disc.xy[1]) + disc.r * k + 12);
    }

    this.drawLandmarks(ctx, X, Y, k);
    this.drawSearch(ctx, X, Y);
    this.drawRobot(ctx, X, Y, k);
    this.canvas.dataset.tick = this.lastTick; // which frame is on screen (read by the tests)
  }

  drawLandmarks(ctx, X, Y, k) {
    // the frame's landmarks when they moved (a manipulation), else the scene's
    const moved = new Map((this.state?.landmarks || []).map((l) => [l.name, l]));
    ctx.font = "10.5px sans-serif";
    for (const lm of this.scene.landmarks || []) {
      const now = moved.get(lm.name);
      const removed = now ? now.removed : lm.removed;
      const xy = now && now.xy && !removed ? now.xy : lm.xy;
      if (!xy || !xy.every(Number.isFinite)) continue;
      const r = Math.max(3, lm.r * k);
      ctx.beginPath();
      ctx.arc(X(xy[0]), Y(xy[1]), r, 0, 2 * Math.PI);
      if (removed) {
        ctx.setLineDash([3, 3]);
        ctx.strokeStyle = hueColour(lm.hue_deg);
        ctx.lineWidth = 1.2;
        ctx.stroke();
        ctx.setLineDash([]);
      } else {
        ctx.fillStyle = hueColour(lm.hue_deg);
        ctx.fill();
        ctx.strokeStyle = "#222";
        ctx.lineWidth = 0.6;
        ctx.stroke();
      }
      ctx.fillStyle = removed ? "#888" : "#222";
      ctx.fillText(lm.name, X(xy[0]), Y(xy[1]) - r - 3);
    }
  }

  drawSearch(ctx, X, Y) {
    const search = this.state?.search;
    if (!search) return;
    ctx.fillStyle = "#8e44ad";
    for (const [x, y] of search.anchors || []) {
      ctx.beginPath();
      ctx.arc(X(x), Y(y), 2.2, 0, 2 * Math.PI);
      ctx.fill();
    }
    if (search.target) {
      const [x, y] = search.target;
      ctx.strokeStyle = "#c0392b";
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(X(x) - 6, Y(y));
      ctx.lineTo(X(x) + 6, Y(y));
      ctx.moveTo(X(x), Y(y) - 6);
      ctx.lineTo(X(x), Y(y) + 6);
      ctx.stroke();
    }
  }

  drawRobot(ctx, X, Y, k) {
    if (this.count > 1) {
      ctx.strokeStyle = "rgba(31, 95, 168, 0.75)";
      ctx.lineWidth = 1.2;
      ctx.beginPath();
      ctx.moveTo(X(this.path[0]), Y(this.path[1]));
      for (let i = 1; i < this.count; i++) ctx.lineTo(X(this.path[2 * i]), Y(this.path[2 * i + 1]));
      ctx.stroke();
    }
    const pose = this.state?.pose;
    if (!pose) return;
    const [x, y, th] = pose;
    const r = Math.max(4, (this.scene.robot_radius || 0.04) * k);
    ctx.fillStyle = "#1f5fa8";
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.arc(X(x), Y(y), r, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(X(x), Y(y));
    ctx.lineTo(X(x) + 2 * r * Math.cos(th), Y(y) - 2 * r * Math.sin(th));
    ctx.stroke();
  }
}

/** Any other panel kind: its scene and the latest state as JSON. */
export class JsonPanel {
  constructor(container, name, kind, scene) {
    const panel = box(container, name, kind);
    this.pre = el("pre", "json", panel);
    this.scene = scene;
    this.state = null;
  }

  update(state) { this.state = state; }

  draw() {
    this.pre.textContent = JSON.stringify({ scene: this.scene, state: this.state }, null, 1);
  }
}

/** The panel object for one entry of /api/system "panels". */
export function makePanel(container, { name, kind, scene }) {
  return kind === "arena" ? new ArenaPanel(container, name, scene)
    : new JsonPanel(container, name, kind, scene);
}
