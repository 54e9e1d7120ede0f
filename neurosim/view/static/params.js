// The parameter panel (IQR's harbor): every numeric parameter of /api/system "parameters",
// changed with an input between two ticks; a refused value shows the validation message and the
// input goes back to the value in force. "export YAML" downloads /api/yaml.

import { api } from "./protocol.js";
import { showMessage } from "./controls.js";

const $ = (id) => document.getElementById(id);

const SHORT = { neuron: ".neuron.", synapse: ".synapse.", module: ".module.params." };

/** The name of a parameter within its owner: `threshold` of `processes.P.groups.G.neuron.threshold`. */
function shortName(p) {
  const at = p.path.indexOf(SHORT[p.kind] ?? "\0");
  return at < 0 ? p.path : p.path.slice(at + SHORT[p.kind].length);
}

/** A parameter's row; `row.refresh(value)` shows a value the server now holds. */
function parameterRow(conn, p) {
  const row = document.createElement("div");
  row.className = "param";
  row.dataset.path = p.path.toLowerCase();
  const label = document.createElement("label");
  label.textContent = shortName(p) + (p.live ? "" : " (at reset)");
  label.title = `${p.path}: ${p.kind} parameter of ${p.owner}`
    + (p.live ? ", takes effect on the next tick" : ", applied at the next reset");
  const input = document.createElement("input");
  input.type = "number";
  input.step = "any";
  input.value = p.value;
  input.dataset.path = p.path;
  input.id = `param-${p.path}`;
  label.htmlFor = input.id;
  let current = p.value;
  input.onchange = async () => {
    const value = Number(input.value);
    if (input.value.trim() === "" || !Number.isFinite(value)) {
      input.value = current;
      return;
    }
    input.classList.remove("changed", "refused");
    const reply = await conn.send({ cmd: "set", path: p.path, value }).catch((err) => {
      showMessage(`set: ${err.message}`);
      return null;
    });
    if (reply?.ok) {
      current = value;
      input.classList.add("changed");
      $("param-error").hidden = true;
    } else if (reply) {
      input.classList.add("refused");
      $("param-error").textContent = `${p.path} = ${value} refused:\n${reply.error || "(no reason given)"}`;
      $("param-error").hidden = false;
      input.value = current;
    }
  };
  row.append(label, input);
  row.refresh = (value) => {
    current = value;
    if (document.activeElement !== input) input.value = value;
  };
  return row;
}

/**
 * One folding section per owner (group, connection or module), in the order listed. Returns
 * `refresh(parameters)`, which shows the values of a newer /api/system (another page's change).
 */
export function buildParams(conn, system) {
  const owners = new Map();
  const byPath = new Map();
  for (const p of system.parameters || []) {
    if (!owners.has(p.owner)) owners.set(p.owner, { kind: p.kind, rows: [] });
    const row = parameterRow(conn, p);
    byPath.set(p.path, row);
    owners.get(p.owner).rows.push(row);
  }
  const sections = [];
  for (const [owner, { kind, rows }] of owners) {
    const details = document.createElement("details");
    details.dataset.owner = owner;
    const summary = document.createElement("summary");
    summary.textContent = `${owner} `;
    const hint = document.createElement("span");
    hint.className = "hint";
    hint.textContent = `${kind}, ${rows.length}`;
    summary.append(hint);
    details.append(summary, ...rows);
    sections.push({ details, rows });
  }
  const list = $("params");
  list.replaceChildren(...sections.map((x) => x.details));
  if (!sections.length) list.textContent = "no numeric parameters";

  $("param-filter").oninput = () => {
    const words = $("param-filter").value.toLowerCase().split(/\s+/).filter(Boolean);
    for (const { details, rows } of sections) {
      let shown = 0;
      for (const row of rows) {
        row.hidden = !words.every((w) => row.dataset.path.includes(w));
        shown += row.hidden ? 0 : 1;
      }
      details.hidden = shown === 0;
      details.open = words.length > 0 && shown > 0;
    }
  };

  $("btn-yaml").onclick = async () => {
    try {
      const text = await api("/api/yaml", { text: true });
      const a = document.createElement("a");
      a.href = URL.createObjectURL(new Blob([text], { type: "text/yaml" }));
      a.download = `${system.name}-view.yaml`;
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    } catch (err) {
      showMessage(`export YAML: ${err.message}`);
    }
  };
  return (parameters) => {
    for (const p of parameters) byPath.get(p.path)?.refresh(p.value);
  };
}
