// The system diagram, as IQR draws it: processes as boxes holding their groups, connections as
// arrows whose heads and colours say their kind (excitatory: arrow, red; inhibitory: bar, blue;
// modulatory: diamond, green). A large system has many connections, so they are drawn faint and
// those of the group under the pointer (or the one selected) are drawn in full.

const SVG = "http://www.w3.org/2000/svg";
const CHIP_W = 132;
const CHIP_H = 18;
const GAP = 4;
const PAD = 8;
const TITLE = 20;
const PROC_GAP = 18;

export const KIND_STYLE = {
  excitatory: { colour: "#c0392b", head: "arrow" },
  inhibitory: { colour: "#2563a8", head: "bar" },
  modulatory: { colour: "#2e8b3e", head: "diamond" },
};

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function markers(svg) {
  const defs = el("defs", {}, svg);
  for (const [kind, { colour, head }] of Object.entries(KIND_STYLE)) {
    const m = el("marker", {
      // each head ends where its wire does, at the target chip's edge (drawn over the wire)
      id: `head-${kind}`, viewBox: "0 0 10 10", refX: { arrow: 9, bar: 7, diamond: 10 }[head], refY: 5,
      markerWidth: 8, markerHeight: 8, orient: "auto-start-reverse",
    }, defs);
    const shape = {
      arrow: ["path", { d: "M0,0 L10,5 L0,10 z" }],
      bar: ["rect", { x: 3, y: 0, width: 3, height: 10 }],
      diamond: ["path", { d: "M0,5 L5,0 L10,5 L5,10 z" }],
    }[head];
    el(shape[0], { ...shape[1], fill: colour }, m);
  }
}

/**
 * Place the processes: each box is as tall as its groups need (two columns of chips), and boxes
 * go into the currently shortest of `columns` columns, so the diagram stays compact.
 */
function layout(system, columns) {
  const cols = Array.from({ length: columns }, () => 0);
  const boxes = [];
  const chips = new Map();
  for (const proc of system.processes) {
    const n = proc.groups.length;
    const per = n > 6 ? 2 : 1;
    const rows = Math.ceil(n / per);
    const w = per * CHIP_W + (per - 1) * GAP + 2 * PAD;
    const h = TITLE + rows * (CHIP_H + GAP) + PAD;
    const c = cols.indexOf(Math.min(...cols));
    const x = c * (2 * CHIP_W + GAP + 2 * PAD + PROC_GAP);
    const y = cols[c];
    cols[c] += h + PROC_GAP;
    boxes.push({ proc, x, y, w, h });
    proc.groups.forEach((g, i) => {
      chips.set(g, {
        x: x + PAD + (i % per) * (CHIP_W + GAP),
        y: y + TITLE + Math.floor(i / per) * (CHIP_H + GAP),
        // arrows between chips of one column bow out on the outer side of the process
        side: per === 2 && i % 2 === 0 ? -1 : 1,
      });
    });
  }
  const width = columns * (2 * CHIP_W + GAP + 2 * PAD + PROC_GAP) - PROC_GAP;
  return { boxes, chips, width, height: Math.max(...cols) - PROC_GAP };
}

/** The path of a connection from chip `a` to chip `b` (a loop when they are the same group). */
function route(a, b) {
  if (a === b) {
    const x = a.side > 0 ? a.x + CHIP_W : a.x;
    const y = a.y + CHIP_H / 2;
    const d = 22 * a.side;
    return `M${x},${y - 4} C${x + d},${y - 16} ${x + d},${y + 16} ${x},${y + 4}`;
  }
  const ax = a.x + CHIP_W / 2;
  const bx = b.x + CHIP_W / 2;
  // leave and enter on the sides facing each other
  const side = Math.abs(ax - bx) > CHIP_W ? "h" : "v";
  if (side === "h") {
    const x1 = ax < bx ? a.x + CHIP_W : a.x;
    const x2 = ax < bx ? b.x : b.x + CHIP_W;
    const y1 = a.y + CHIP_H / 2;
    const y2 = b.y + CHIP_H / 2;
    const dx = (x2 - x1) / 2;
    return `M${x1},${y1} C${x1 + dx},${y1} ${x2 - dx},${y2} ${x2},${y2}`;
  }
  // one column: leave and enter on the outer side, bowing out further for distant chips
  const x1 = a.side > 0 ? a.x + CHIP_W : a.x;
  const x2 = b.side > 0 ? b.x + CHIP_W : b.x;
  // leave a little above the middle, enter a little below, and bow upward arrows further,
  // so the two directions between two chips stay apart
  const y1 = a.y + CHIP_H / 2 - 3;
  const y2 = b.y + CHIP_H / 2 + 3;
  const bow = a.side * (Math.min(36, 12 + Math.abs(y2 - y1) / 6) + (b.y < a.y ? 10 : 0));
  return `M${x1},${y1} C${x1 + bow},${y1} ${x2 + bow},${y2} ${x2},${y2}`;
}

/**
 * Draw `system` (the /api/system JSON) into the <svg> `svg`; groups none of whose states are
 * in `fields` (a replay's trace did not record them) are drawn faint. `onGroup(name)` is called
 * when a group is clicked. Returns {select(name)}, to mark a group chosen elsewhere.
 */
export function drawDiagram(svg, system, fields, onGroup) {
  svg.replaceChildren();
  markers(svg);
  // two columns of processes keep the chips' names legible in the page's left column
  const columns = system.processes.length > 8 ? 3 : Math.min(2, system.processes.length);
  const { boxes, chips, width, height } = layout(system, columns);
  // room for the arrows that bow out left and right of the processes
  svg.setAttribute("viewBox", `-40 -4 ${width + 80} ${height + 8}`);
  svg.style.maxWidth = `${width + 80}px`; // never drawn larger than life

  for (const { proc, x, y, w, h } of boxes) {
    const g = el("g", { class: "process" }, svg);
    el("rect", { x, y, width: w, height: h, rx: 6 }, g);
    const title = el("text", { x: x + PAD, y: y + 14, class: "process-name" }, g);
    title.textContent = proc.module ? `${proc.name}  [${proc.module}]` : proc.name;
  }

  const wires = el("g", { class: "wires" }, svg);
  const byGroup = new Map();
  for (const c of system.connections) {
    const a = chips.get(c.source);
    const b = chips.get(c.target);
    if (!a || !b) continue;
    const style = KIND_STYLE[c.kind] || KIND_STYLE.excitatory;
    const p = el("path", {
      d: route(a, b), class: "wire", stroke: style.colour, "marker-end": `url(#head-${c.kind})`,
    }, wires);
    const tip = el("title", {}, p);
    tip.textContent = `${c.name}: ${c.source} -> ${c.target} (${c.kind}, ${c.synapse})`;
    for (const end of [c.source, c.target]) {
      if (!byGroup.has(end)) byGroup.set(end, []);
      byGroup.get(end).push(p);
    }
  }

  const info = new Map(system.groups.map((g) => [g.name, g]));
  const chipNodes = new Map();
  let selected = null;
  const light = (name, on) => {
    for (const p of byGroup.get(name) || []) p.classList.toggle("lit", on);
  };
  for (const [name, { x, y }] of chips) {
    const gi = info.get(name);
    const seen = gi ? gi.states.some((s) => fields.has(`groups/${name}/${s}`)) : false;
    const g = el("g", { class: seen ? "group" : "group unrecorded", "data-group": name }, svg);
    el("rect", { x, y, width: CHIP_W, height: CHIP_H, rx: 3 }, g);
    const t = el("text", { x: x + 5, y: y + 13 }, g);
    const shape = gi ? gi.shape.join("x") : "";
    t.textContent = name.length > 15 ? `${name.slice(0, 14)}…` : name;
    const s = el("text", { x: x + CHIP_W - 4, y: y + 13, class: "shape" }, g);
    s.textContent = shape;
    const tip = el("title", {}, g);
    tip.textContent = (gi ? `${name}: ${gi.type}, ${shape}` : name) + (seen ? "" : " (not recorded)");
    g.addEventListener("mouseenter", () => light(name, true));
    g.addEventListener("mouseleave", () => light(name, name === selected));
    g.addEventListener("click", () => onGroup(name));
    chipNodes.set(name, g);
  }

  return {
    select(name) {
      if (selected) {
        chipNodes.get(selected)?.classList.remove("selected");
        light(selected, false);
      }
      selected = name;
      chipNodes.get(name)?.classList.add("selected");
      light(name, true);
    },
  };
}
