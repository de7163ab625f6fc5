// The live stream: one WebSocket, reconnecting with backoff, and a staleness watchdog.
// States: connecting -> live <-> stale; on close -> reconnecting -> connecting ...

import { token } from "./api.js";

const SUBPROTOCOL = "pathfinder.v1";
const STALE_MS = 3000;          // three missed server heartbeats (1 s each)
const BACKOFF_MS = [250, 500, 1000, 2000, 4000];

export class Stream {
  constructor(onMessage, onState) {
    this.onMessage = onMessage;
    this.onState = onState;
    this.state = "connecting";
    this.attempt = 0;
    this.lastMessage = 0;
    this.ws = null;
    setInterval(() => this.watchdog(), 500);
  }

  url() {
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    return `${scheme}//${location.host}/api/stream`;
  }

  connect() {
    this.setState(this.attempt ? "reconnecting" : "connecting");
    const t = token.get();
    const protocols = t ? [SUBPROTOCOL, `bearer.${t}`] : [SUBPROTOCOL];
    let ws;
    try {
      ws = new WebSocket(this.url(), protocols);
    } catch (err) {
      this.scheduleReconnect();
      return;
    }
    this.ws = ws;
    ws.onopen = () => { this.attempt = 0; this.lastMessage = performance.now(); this.setState("live"); };
    ws.onmessage = (ev) => {
      this.lastMessage = performance.now();
      if (this.state !== "live") this.setState("live");
      let batch;
      try { batch = JSON.parse(ev.data); } catch { return; }
      for (const msg of Array.isArray(batch) ? batch : [batch]) this.onMessage(msg);
    };
    ws.onclose = () => { if (this.ws === ws) { this.ws = null; this.scheduleReconnect(); } };
    ws.onerror = () => { /* onclose follows */ };
  }

  scheduleReconnect() {
    this.setState("reconnecting");
    const delay = BACKOFF_MS[Math.min(this.attempt, BACKOFF_MS.length - 1)];
    this.attempt += 1;
    setTimeout(() => this.connect(), delay);
  }

  reconnectNow() {
    if (this.ws) { const ws = this.ws; this.ws = null; ws.close(); }
    this.attempt = 0;
    this.connect();
  }

  watchdog() {
    if (this.ws && this.ws.readyState === WebSocket.OPEN && this.state === "live"
        && performance.now() - this.lastMessage > STALE_MS) {
      this.setState("stale");
    }
  }

  setState(state) {
    if (state === this.state) return;
    this.state = state;
    this.onState(state);
  }
}
