// The header's controls (run, pause, step, reset, speed, recording, replay's seek) and the status
// they show: tick, time, episode, achieved rate, episode outcomes, recording, active clamps.

const $ = (id) => document.getElementById(id);

let hideTimer = null;

/** Show a message (a refused command, a lost connection) at the bottom of the page for a while. */
export function showMessage(text) {
  const box = $("message");
  box.textContent = text;
  box.hidden = false;
  clearTimeout(hideTimer);
  hideTimer = setTimeout(() => { box.hidden = true; }, 8000);
}

/** Send a command and show its refusal, if any; resolves with the reply (or null when offline). */
export async function command(conn, cmd) {
  try {
    const reply = await conn.send(cmd);
    if (!reply.ok) showMessage(`${cmd.cmd}: ${reply.error}`);
    return reply;
  } catch (err) {
    showMessage(`${cmd.cmd}: ${err.message}`);
    return null;
  }
}

function outcomeChip(outcome, i) {
  const chip = document.createElement("span");
  const text = typeof outcome === "string" ? outcome
    : outcome?.outcome ?? JSON.stringify(outcome);
  chip.className = `outcome ${text}`;
  chip.textContent = `${i + 1}: ${text}`;
  if (typeof outcome === "object" && outcome) chip.title = JSON.stringify(outcome);
  return chip;
}

export class Controls {
  constructor(conn, system) {
    this.conn = conn;
    this.system = system;
    this.recording = null;
    this.seeking = false;
    this.outcomesShown = -1;
    const send = (cmd) => command(conn, cmd);
    $("btn-run").onclick = () => send({ cmd: "run" });
    $("btn-pause").onclick = () => send({ cmd: "pause" });
    $("btn-step").onclick = () => send({ cmd: "step", n: 1 });
    $("btn-step-n").onclick = () => send({ cmd: "step", n: Math.max(1, parseInt($("step-n").value, 10) || 1) });
    $("btn-reset").onclick = () => send({ cmd: "reset" });
    const speed = () => {
      const v = Number($("speed").value);
      if ($("speed-unit").value === "realtime") {
        if (!(v > 0)) { showMessage("speed: × real time must be above 0"); return; }
        send({ cmd: "speed", realtime: v });
      } else {
        send({ cmd: "speed", ticks_per_s: Math.max(0, v) });
      }
    };
    $("speed").onchange = speed;
    $("speed-unit").onchange = () => {
      // the same speed in the other unit, so switching the unit changes nothing
      const v = Number($("speed").value);
      const dt = system.dt;
      if ($("speed-unit").value === "realtime") $("speed").value = v > 0 ? +(v * dt).toPrecision(3) : 1;
      else $("speed").value = +(v / dt).toPrecision(4);
      speed();
    };
    $("btn-record").onclick = async () => {
      const cmd = this.recording ? { cmd: "record", on: false } : { cmd: "record", on: true };
      const path = $("record-path").value.trim();
      if (!this.recording && path) cmd.path = path;
      const reply = await send(cmd);
      if (reply?.ok) {
        $("record-state").textContent = cmd.on ? `recording to ${reply.path}` : `written: ${reply.path}`;
      }
    };
    const seek = $("seek");
    seek.max = Math.max(0, (system.ticks || 1) - 1);
    seek.step = system.record_every || 1;
    seek.oninput = () => { this.seeking = true; $("seek-label").textContent = `-> ${seek.value}`; };
    seek.onchange = async () => {
      await send({ cmd: "seek", tick: Number(seek.value) });
      this.seeking = false;
    };
  }

  /** Render a status message. */
  status(st) {
    $("st-tick").textContent = st.tick;
    $("st-time").textContent = `${Number(st.time).toFixed(2)} s`;
    $("st-episode").textContent = st.episode ?? "-";
    $("st-rate").textContent = st.rate == null ? "-" : Math.round(st.rate);
    const running = $("st-running");
    running.textContent = st.finished ? "finished" : st.running ? "running" : "paused";
    running.className = `badge ${st.running ? "on" : ""}`;
    $("btn-run").classList.toggle("active", !!st.running);
    $("btn-pause").classList.toggle("active", !st.running);
    // a finished run takes no more ticks until reset
    for (const id of ["btn-run", "btn-step", "btn-step-n"]) $(id).disabled = !!st.finished;
    const speed = $("speed");
    if (st.speed && document.activeElement !== speed) {
      const tps = st.speed.ticks_per_s;
      speed.value = +($("speed-unit").value === "realtime" ? tps * this.system.dt : tps).toPrecision(4);
    }
    const outcomes = st.outcomes || [];
    if (outcomes.length !== this.outcomesShown) {
      this.outcomesShown = outcomes.length;
      $("st-outcomes").replaceChildren(...outcomes.map(outcomeChip));
    }
    this.recording = st.recording || null;
    $("btn-record").textContent = this.recording ? "■ Stop recording" : "● Record";
    $("btn-record").classList.toggle("active", !!this.recording);
    // a recording the server closed (a reset, the run's end) leaves its path shown as written
    if (this.recording) $("record-state").textContent = `recording to ${this.recording}`;
    else if ($("record-state").textContent.startsWith("recording to ")) {
      $("record-state").textContent = $("record-state").textContent.replace("recording to", "written:");
    }
    if (this.system.mode === "replay" && !this.seeking) {
      $("seek").value = st.tick;
      $("seek-label").textContent = st.rows == null ? `${st.tick} / ${$("seek").max}`
        : `row ${st.row + 1} of ${st.rows}`;
    }
    if (st.error && st.error !== this.error) showMessage(`the run stopped: ${st.error}`);
    this.error = st.error || null;
    if (st.error) running.textContent = "failed";
    this.clamps(st.clamps || []);
  }

  /** The list of active clamps, each with its revoke button. */
  clamps(list) {
    const key = JSON.stringify(list);
    if (key === this.clampsKey) return;
    this.clampsKey = key;
    const items = list.map((c) => {
      const li = document.createElement("li");
      const text = document.createElement("span");
      const value = Array.isArray(c.value) ? `[${c.value.length} values]` : c.value;
      text.textContent = `#${c.clamp_id} ${c.group}: ${c.mode} ${value}`
        + (c.until == null ? " until revoked" : ` until tick ${c.until}`);
      const b = document.createElement("button");
      b.className = "small";
      b.textContent = "revoke";
      b.dataset.clamp = c.clamp_id;
      b.onclick = () => command(this.conn, { cmd: "unclamp", clamp_id: c.clamp_id });
      li.append(text, b);
      return li;
    });
    if (!items.length) {
      const li = document.createElement("li");
      li.className = "hint";
      li.textContent = "no active clamps";
      items.push(li);
    }
    $("clamps").replaceChildren(...items);
  }
}
