// The page's side of the live view's protocol (neurosim/view/PROTOCOL.md): the token, the HTTP
// calls, the websocket with its commands and replies, and the decoding of binary frames.

const params = new URLSearchParams(window.location.search);

/** The access token of the URL; every call sends it back. */
export const token = params.get("token") || "";

/** GET an API path with the token; JSON unless `text` is set. Throws with the server's words. */
export async function api(path, { text = false } = {}) {
  const sep = path.includes("?") ? "&" : "?";
  const res = await fetch(`${path}${sep}token=${encodeURIComponent(token)}`);
  if (!res.ok) throw new Error(`${path}: ${res.status} ${await res.text()}`);
  return text ? res.text() : res.json();
}

/**
 * Decode a binary frame: a little-endian uint32 header length L, L bytes of UTF-8 JSON, padding
 * to a multiple of 4, then float32 little-endian data. Returns the header with, for each field,
 * `data`, a Float32Array view of its values (no copy).
 */
export function decodeFrame(buffer) {
  const view = new DataView(buffer);
  const n = view.getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, n)));
  const start = 4 + n + ((4 - (n % 4)) % 4);
  const fields = new Map();
  for (const f of header.fields || []) {
    const size = f.shape.reduce((a, b) => a * b, 1);
    // the offsets are multiples of 4 from a 4-aligned start, so a typed view is legal
    fields.set(f.name, { shape: f.shape, data: new Float32Array(buffer, start + f.offset, size) });
  }
  header.fields = fields;
  return header;
}

/**
 * The websocket: commands answered by replies (matched by id), status messages and frames handed
 * to the callbacks. It reconnects after a drop, as the server may be restarted with the page open.
 */
export class Connection {
  constructor({ onStatus, onFrame, onError, onOpen, onClose }) {
    this.handlers = { onStatus, onFrame, onError, onOpen, onClose };
    this.pending = new Map();
    this.nextId = 1;
    this.ws = null;
    this.open();
  }

  open() {
    const scheme = window.location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(
      `${scheme}://${window.location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => this.handlers.onOpen?.();
    ws.onmessage = (ev) => this.receive(ev.data);
    ws.onclose = (ev) => {
      for (const { reject } of this.pending.values()) reject(new Error("connection closed"));
      this.pending.clear();
      this.handlers.onClose?.(ev);
      // 1008: refused (token or origin); retrying cannot help
      if (ev.code !== 1008) setTimeout(() => this.open(), 2000);
    };
    this.ws = ws;
  }

  receive(data) {
    if (data instanceof ArrayBuffer) {
      this.handlers.onFrame?.(decodeFrame(data));
      return;
    }
    const msg = JSON.parse(data);
    if (msg.type === "status") {
      this.handlers.onStatus?.(msg);
    } else if (msg.type === "reply") {
      const waiting = this.pending.get(msg.id);
      if (waiting) {
        this.pending.delete(msg.id);
        waiting.resolve(msg);
      } else if (!msg.ok) {
        this.handlers.onError?.(msg.error);
      }
    }
  }

  /** Send a command; resolves with its reply ({ok, error?, ...}), whichever way it went. */
  send(cmd) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      if (!this.ws || this.ws.readyState !== WebSocket.OPEN) {
        reject(new Error("not connected"));
        return;
      }
      this.pending.set(id, { resolve, reject });
      this.ws.send(JSON.stringify({ ...cmd, id }));
    });
  }
}
