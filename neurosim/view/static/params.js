// The parameter panel (IQR's harbor): every numeric parameter of /api/system "parameters",
// changed with an input between two ticks; a refused value shows the validation message and the
// input goes back to the value in force. "export YAML" downloads /api/yaml.

import { api } from "./protocol.js";
import { showMessage } from "./controls.js";

const $ = (id) => document.getElementById(id);

export function buildParams(conn, system) {
  const list = $("params");
  const rows = [];
  for (const p of system.parameters || []) {
    const row = document.createElement("div");
    row.className = "param";
    const label = document.createElement("label");
    label.textContent = p.path;
    label.title = `${p.kind} parameter of ${p.owner}`
      + (p.live ? ": takes effect on the next tick" : ": applied at the next reset");
    const input = document.createElement("input");
    input.type = "number";
    input.step = "any";
    input.value = p.value;
    input.dataset.path = p.path;
    input.id = `param-${p.path}`;
    label.htmlFor = input.id;
    if (!p.live) label.textContent += " (at reset)";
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
        $("param-error").textContent = `${p.path} = ${value} refused:\n${reply.error}`;
        $("param-error").hidden = false;
        input.value = current;
      }
    };
    row.append(label, input);
    rows.push(row);
  }
  list.replaceChildren(...rows);
  if (!rows.length) list.textContent = "no numeric parameters";

  $("param-filter").oninput = () => {
    const words = $("param-filter").value.toLowerCase().split(/\s+/).filter(Boolean);
    for (const row of rows) {
      const path = row.firstChild.textContent.toLowerCase();
      row.hidden = !words.every((w) => path.includes(w));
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
}
