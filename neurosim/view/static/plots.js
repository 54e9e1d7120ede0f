// IQR's two plots of a group on plain canvases: the time plot (the group mean, or chosen cells,
// of one state over a scrolling window) and the space plot (the state in its lattice with a
// colour bar; cells can be painted there to choose them for a clamp).

const LINE_COLOURS = ["#1f5fa8", "#c0392b", "#2e8b3e", "#8e44ad", "#d68910", "#16a085",
  "#7f8c8d", "#b03a7a"];
const MAX_POINTS = 4000; // the ring of samples per line; the window never needs more

// viridis at nine stops (interpolated linearly between them)
const VIRIDIS = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];

export function colour(u) {
  const v = Math.min(1, Math.max(0, Number.isFinite(u) ? u : 0)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(v));
  const f = v - i;
  const a = VIRIDIS[i];
  const b = VIRIDIS[i + 1];
  return `rgb(${a.map((c, k) => Math.round(c + f * (b[k] - c))).join(",")})`;
}

function fmt(v) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  return a >= 1000 || a < 0.01 ? v.toExponential(1) : v.toFixed(a >= 10 ? 1 : 2);
}

/** Size a canvas to its CSS box at the screen's resolution; returns the 2-D context and size. */
export function fitCanvas(canvas) {
  const r = window.devicePixelRatio || 1;
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (canvas.width !== Math.round(w * r) || canvas.height !== Math.round(h * r)) {
    canvas.width = Math.round(w * r);
    canvas.height = Math.round(h * r);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(r, 0, 0, r, 0, 0);
  return { ctx, w, h };
}

export class TimePlot {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {string} field  e.g. "groups/motor/act"
   * @param {number[]|null} cells  cell indices (0-based, row-major), or null for the group mean
   * @param {number} window  seconds shown
   */
  constructor(canvas, field, cells, window) {
    this.canvas = canvas;
    this.field = field;
    this.cells = cells && cells.length ? cells : null;
    this.window = window;
    this.clear();
  }

  clear() {
    const n = this.cells ? this.cells.length : 1;
    this.t = new Float64Array(MAX_POINTS);
    this.y = Array.from({ length: n }, () => new Float32Array(MAX_POINTS));
    this.count = 0;
    this.head = 0;
  }

  /** Add the sample of one frame; a time that goes back (reset, seek) starts the plot afresh. */
  push(time, data) {
    if (this.count && time < this.t[(this.head + MAX_POINTS - 1) % MAX_POINTS]) this.clear();
    const i = this.head;
    this.t[i] = time;
    if (this.cells) {
      this.cells.forEach((c, k) => { this.y[k][i] = c >= 0 && c < data.length ? data[c] : NaN; });
    } else {
      let s = 0;
      for (let k = 0; k < data.length; k++) s += data[k];
      this.y[0][i] = data.length ? s / data.length : NaN;
    }
    this.head = (i + 1) % MAX_POINTS;
    this.count = Math.min(this.count + 1, MAX_POINTS);
  }

  draw() {
    const { ctx, w, h } = fitCanvas(this.canvas);
    ctx.clearRect(0, 0, w, h);
    const L = 44;
    const B = 18;
    const pw = w - L - 22; // room for the last time label
    const ph = h - B - 6;
    const first = (this.head + MAX_POINTS - this.count) % MAX_POINTS;
    const idx = (j) => (first + j) % MAX_POINTS;
    const tEnd = this.count ? this.t[idx(this.count - 1)] : 0;
    const t0 = Math.max(0, tEnd - this.window);
    const t1 = Math.max(t0 + this.window, tEnd);
    let lo = Infinity;
    let hi = -Infinity;
    for (let j = 0; j < this.count; j++) {
      if (this.t[idx(j)] < t0) continue;
      for (const line of this.y) {
        const v = line[idx(j)];
        if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      }
    }
    // a rate-coded state mostly lives in [0, 1]: keep that range unless the data leave it
    lo = Math.min(0, lo);
    hi = Math.max(1, hi);
    const X = (t) => L + ((t - t0) / (t1 - t0)) * pw;
    const Y = (v) => 6 + (1 - (v - lo) / (hi - lo)) * ph;
    ctx.strokeStyle = "#999";
    ctx.lineWidth = 1;
    ctx.strokeRect(L, 6, pw, ph);
    ctx.fillStyle = "#444";
    ctx.font = "11px sans-serif";
    ctx.textAlign = "right";
    for (const v of [lo, (lo + hi) / 2, hi]) ctx.fillText(fmt(v), L - 4, Y(v) + 4);
    ctx.textAlign = "center";
    for (let k = 0; k <= 4; k++) {
      const t = t0 + ((t1 - t0) * k) / 4;
      ctx.fillText(`${t.toFixed(1)} s`, X(t), h - 4);
    }
    this.y.forEach((line, k) => {
      ctx.strokeStyle = LINE_COLOURS[k % LINE_COLOURS.length];
      ctx.beginPath();
      let pen = false;
      for (let j = 0; j < this.count; j++) {
        const t = this.t[idx(j)];
        const v = line[idx(j)];
        if (t < t0 || !Number.isFinite(v)) { pen = false; continue; }
        if (pen) ctx.lineTo(X(t), Y(v)); else ctx.moveTo(X(t), Y(v));
        pen = true;
      }
      ctx.stroke();
    });
    if (this.cells) {
      ctx.textAlign = "left";
      ctx.fillStyle = "rgba(255, 255, 255, 0.8)";
      ctx.fillRect(L + 2, 8, Math.min(pw - 4, this.cells.length * 52 + 6), 14);
      this.cells.forEach((c, k) => {
        ctx.fillStyle = LINE_COLOURS[k % LINE_COLOURS.length];
        ctx.fillText(`cell ${c}`, L + 6 + k * 52, 19);
      });
    }
  }
}

export class SpacePlot {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {string} field  e.g. "groups/motor/act"
   * @param {number[]} shape  [width, height] of the group's lattice
   * @param {function} onPaint  called with the set of painted cells after each change
   * @param {function} onHover  called with a text naming the cell under the pointer and its value
   */
  constructor(canvas, field, shape, onPaint, onHover) {
    this.canvas = canvas;
    this.field = field;
    [this.nx, this.ny] = shape;
    this.data = null;
    this.painted = new Set(); // flat 0-based indices, row-major from the top left
    this.onPaint = onPaint;
    this.onHover = onHover;
    this.range = "auto";
    this.hover = null;
    this.listen();
  }

  geometry() {
    const w = this.canvas.clientWidth - 64; // room for the colour bar
    const h = this.canvas.clientHeight - 8;
    const cw = Math.min(28, w / this.nx);
    const ch = Math.min(28, h / this.ny, Math.max(cw, 10));
    return { cw, ch, x0: 4, y0: 4 };
  }

  cellAt(ev) {
    const r = this.canvas.getBoundingClientRect();
    const { cw, ch, x0, y0 } = this.geometry();
    const x = Math.floor((ev.clientX - r.left - x0) / cw);
    const y = Math.floor((ev.clientY - r.top - y0) / ch);
    return x >= 0 && y >= 0 && x < this.nx && y < this.ny ? y * this.nx + x : null;
  }

  listen() {
    let adding = null;
    const paint = (ev) => {
      const c = this.cellAt(ev);
      if (c === null) return;
      if (adding === null) adding = !this.painted.has(c);
      if (adding) this.painted.add(c); else this.painted.delete(c);
      this.draw();
    };
    this.canvas.addEventListener("pointerdown", (ev) => {
      adding = null;
      paint(ev);
      this.canvas.setPointerCapture(ev.pointerId);
    });
    this.canvas.addEventListener("pointermove", (ev) => {
      if (ev.buttons) paint(ev);
      this.hover = this.cellAt(ev);
      this.readout();
    });
    this.canvas.addEventListener("pointerleave", () => { this.hover = null; this.readout(); });
    this.canvas.addEventListener("pointerup", () => { adding = null; this.onPaint(this.painted); });
  }

  /** Name the cell under the pointer and its value (kept current as frames arrive). */
  readout() {
    const c = this.hover;
    this.onHover(c == null ? "" : `cell ${c} (x ${c % this.nx}, y ${Math.floor(c / this.nx)})`
      + (this.data ? `: ${this.data[c].toPrecision(4)}` : ""));
  }

  clearPaint() {
    this.painted.clear();
    this.onPaint(this.painted);
    this.draw();
  }

  /** The painted cells as 0-based [x, y] lattice coordinates (x the column), as `clamp` takes. */
  paintedCells() {
    return [...this.painted].sort((a, b) => a - b)
      .map((i) => [i % this.nx, Math.floor(i / this.nx)]);
  }

  push(data) { this.data = data.slice(); }

  draw() {
    const { ctx, w, h } = fitCanvas(this.canvas);
    ctx.clearRect(0, 0, w, h);
    const { cw, ch, x0, y0 } = this.geometry();
    let lo = 0;
    let hi = 1;
    if (this.data && this.range === "auto") {
      lo = Math.min(0, ...this.data.filter(Number.isFinite));
      hi = Math.max(1, ...this.data.filter(Number.isFinite));
    }
    for (let y = 0; y < this.ny; y++) {
      for (let x = 0; x < this.nx; x++) {
        const v = this.data ? this.data[y * this.nx + x] : NaN;
        ctx.fillStyle = Number.isFinite(v) ? colour((v - lo) / (hi - lo)) : "#ddd";
        ctx.fillRect(x0 + x * cw, y0 + y * ch, Math.max(1, cw - (cw > 4 ? 1 : 0)),
          Math.max(1, ch - (ch > 4 ? 1 : 0)));
      }
    }
    ctx.strokeStyle = "#ff2d75";
    ctx.lineWidth = 2;
    for (const i of this.painted) {
      const x = i % this.nx;
      const y = Math.floor(i / this.nx);
      ctx.strokeRect(x0 + x * cw + 1, y0 + y * ch + 1, Math.max(2, cw - 3), Math.max(2, ch - 3));
    }
    // the colour bar
    const bx = w - 52;
    const bh = Math.min(h - 16, Math.max(60, this.ny * ch));
    for (let k = 0; k < bh; k++) {
      ctx.fillStyle = colour(1 - k / bh);
      ctx.fillRect(bx, 6 + k, 12, 1);
    }
    ctx.strokeStyle = "#999";
    ctx.lineWidth = 1;
    ctx.strokeRect(bx, 6, 12, bh);
    ctx.fillStyle = "#444";
    ctx.font = "11px sans-serif";
    ctx.textAlign = "left";
    ctx.fillText(fmt(hi), bx + 16, 14);
    ctx.fillText(fmt(lo), bx + 16, 6 + bh);
    if (this.hover != null) this.readout();
  }
}
