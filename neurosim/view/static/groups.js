// A group's card, opened from the diagram: its time plot and space plot of one state, and (live)
// the state manipulation form that clamps, adds to or multiplies the painted cells' act.

import { SpacePlot, TimePlot } from "./plots.js";
import { command } from "./controls.js";

function el(tag, attrs = {}, parent = null) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") node.textContent = v;
    else if (k === "class") node.className = v;
    else node.setAttribute(k, v);
  }
  parent?.appendChild(node);
  return node;
}

function parseCells(text, size) {
  const cells = text.split(/[\s,]+/).filter(Boolean).map(Number);
  return cells.filter((c) => Number.isInteger(c) && c >= 0 && c < size);
}

export class GroupCard {
  /**
   * @param {HTMLElement} container  where the card goes (first)
   * @param {object} group  the group's entry of /api/system "groups"
   * @param {object} app  {conn, live, dt, fields: the set of subscribable field names,
   *   onClose(card), onFieldsChanged(): subscribe again}
   */
  constructor(container, group, app) {
    this.group = group;
    this.app = app;
    const card = el("div", { class: "panel card", "data-group": group.name });
    container.prepend(card);
    this.node = card;
    const h = el("h2", {}, card);
    el("span", { text: group.name }, h);
    el("span", { class: "hint", text: `${group.type}, ${group.shape.join(" x ")}, ${group.process}` }, h);
    const close = el("button", { class: "small close", text: "close", title: "close" }, h);
    close.onclick = () => { card.remove(); app.onClose(this); };

    const row = el("div", { class: "row" }, card);
    const lab = el("label", { text: "state " }, row);
    this.stateSel = el("select", { "aria-label": "state" }, lab);
    // the states the server can send: all of them live, the recorded ones in a replay
    const states = group.states.filter((s) => app.fields.has(`groups/${group.name}/${s}`));
    for (const s of states) el("option", { value: s, text: s }, this.stateSel);
    this.stateSel.value = states.includes("act") ? "act" : states[0] ?? "";
    const none = states.length ? null
      : el("p", { class: "hint", text: "This trace recorded no state of this group." }, card);
    const cl = el("label", { text: "time plot of " }, row);
    this.cellsIn = el("input", {
      type: "text", placeholder: "group mean, or cells: 0 3 5", size: 18, "aria-label": "cells",
    }, cl);
    const wl = el("label", { text: "window " }, row);
    this.windowIn = el("input", { type: "number", min: 1, step: "any", value: 30, "aria-label": "window" }, wl);
    wl.append(" s");

    this.timeCanvas = el("canvas", { class: "time" }, card);
    this.spaceCanvas = el("canvas", { class: "space" }, card);
    const under = el("div", { class: "row" }, card);
    const hover = el("span", { class: "hint readout", text: "paint cells here to choose them" }, under);
    const plotPainted = el("button", { class: "small", text: "time plot of the painted cells" }, under);
    plotPainted.onclick = () => {
      this.cellsIn.value = [...this.space.painted].sort((a, b) => a - b).join(" ");
      fresh();
    };
    if (none) for (const n of [row, this.timeCanvas, this.spaceCanvas, under]) n.hidden = true;
    const [nx, ny] = group.shape;
    const cw = Math.min(28, Math.max(2, (card.clientWidth - 90) / nx));
    this.spaceCanvas.style.height = `${Math.round(Math.min(320, Math.max(72, ny * Math.min(28, Math.max(cw, 10)) + 12)))}px`;

    if (app.live) this.clampForm(card);
    const rebuild = (initial = false) => {
      const field = `groups/${group.name}/${this.stateSel.value}`;
      const cells = parseCells(this.cellsIn.value, group.size ?? nx * ny);
      this.time = new TimePlot(this.timeCanvas, field, cells, Number(this.windowIn.value) || 30);
      const painted = this.space ? this.space.painted : new Set();
      this.space = new SpacePlot(this.spaceCanvas, field, group.shape,
        (p) => this.painted(p), (text) => { hover.textContent = text || "paint cells here to choose them"; });
      this.space.painted = painted;
      if (!initial) app.onFieldsChanged();
    };
    // a new SpacePlot would listen to the canvas a second time: replace the canvas instead
    const fresh = () => {
      const c = this.spaceCanvas.cloneNode(false);
      this.spaceCanvas.replaceWith(c);
      this.spaceCanvas = c;
      rebuild();
    };
    this.stateSel.onchange = fresh;
    this.cellsIn.onchange = fresh;
    this.windowIn.onchange = () => { this.time.window = Number(this.windowIn.value) || 30; };
    rebuild(true); // the caller subscribes once the card is listed
  }

  get field() { return this.time.field; }

  clampForm(card) {
    const form = el("div", { class: "row clamp-form" }, card);
    this.modeSel = el("select", { "aria-label": "clamp mode" }, form);
    for (const m of ["clamp", "add", "multiply"]) el("option", { value: m, text: m }, this.modeSel);
    const vl = el("label", { text: "act, value " }, form);
    this.valueIn = el("input", { type: "number", step: "any", value: 1, "aria-label": "clamp value" }, vl);
    const tl = el("label", { text: "for " }, form);
    this.ticksIn = el("input", {
      type: "number", min: 1, step: 1, placeholder: "until revoked", "aria-label": "clamp ticks",
    }, tl);
    tl.append(" ticks");
    this.applyBtn = el("button", { text: "apply to all cells", class: "apply" }, form);
    const clear = el("button", { text: "clear paint", class: "small" }, form);
    clear.onclick = () => this.space.clearPaint();
    this.applyBtn.onclick = () => {
      const cmd = {
        cmd: "clamp", group: this.group.name, mode: this.modeSel.value,
        value: Number(this.valueIn.value),
        ticks: this.ticksIn.value ? Math.max(1, parseInt(this.ticksIn.value, 10)) : null,
      };
      if (this.space.painted.size) cmd.cells = this.space.paintedCells();
      command(this.app.conn, cmd);
    };
  }

  painted(set) {
    if (this.applyBtn) {
      this.applyBtn.textContent = set.size ? `apply to ${set.size} painted cell${set.size > 1 ? "s" : ""}`
        : "apply to all cells";
    }
  }

  /** Take a decoded frame. */
  frame(frame) {
    const f = frame.fields.get(this.field);
    if (!f) return;
    this.time.push(frame.time ?? frame.tick * this.app.dt, f.data);
    this.space.push(f.data);
  }

  draw() {
    this.time.draw();
    this.space.draw();
  }
}
