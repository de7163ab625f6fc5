// Replay of a recorded run (also the active run, up to now) on a robot-time slider.
// Each position asks the server for the run as it stood then (GET /api/runs/{id}/state?t=,
// answered from an index in a few ms) and hands it to the page, which draws it with the
// same views as the live run; the traces come as a window around the cursor (/traces).

import { request } from "./api.js";

const $ = (id) => document.getElementById(id);
const STEP_EPS = 1e-6;

export class Replay {
  // onFrame(snapshot): draw the run at a time; onTraces({sensors, motors}, [t0, t1]): the
  // traces loaded; onWindow(t0, t1): the traces' window to draw; onOpen(id) / onClose().
  constructor({ onFrame, onTraces, onWindow, onOpen, onClose, onError, windowS }) {
    Object.assign(this, { onFrame, onTraces, onWindow, onOpen, onClose, onError });
    this.windowS = windowS || (() => 30);
    this.id = null;
    this.span = [0, 0];
    this.decisions = [];
    this.t = 0;
    this.playing = false;
    this.inflight = false;
    this.wanted = null;
    this.loaded = null; // [t0, t1] of the traces held
    this.mapVersion = null;
    this.tracesInflight = false;
    $("replay-slider").addEventListener("input", (ev) => { this.seek(Number(ev.target.value)); });
    $("replay-play").onclick = () => (this.playing ? this.pause() : this.play());
    $("replay-prev").onclick = () => this.step(-1);
    $("replay-next").onclick = () => this.step(+1);
    $("replay-exit").onclick = () => this.close();
  }

  get active() { return this.id !== null; }

  async open(id, at = null) {
    let timeline;
    try {
      timeline = await request("GET", `/api/runs/${encodeURIComponent(id)}/timeline`);
    } catch (err) {
      this.onError(`replay: ${err.message}`);
      return;
    }
    this.pause();
    this.id = id;
    this.loaded = null;
    this.mapVersion = null; // the map drawn: the server leaves it out while it is unchanged
    this.timeline = timeline;
    this.setSpan(timeline.span);
    this.decisions = timeline.decisions || [];
    $("replay-id").textContent = id;
    $("replay-bar").hidden = false;
    document.body.dataset.mode = "replay";
    this.onOpen(id, timeline);
    await this.seek(at === null ? this.span[0] : at);
  }

  close() {
    if (!this.active) return;
    this.pause();
    this.id = null;
    $("replay-bar").hidden = true;
    document.body.dataset.mode = "live";
    this.onClose();
  }

  setSpan([t0, t1]) {
    this.span = [t0, t1];
    const slider = $("replay-slider");
    slider.min = String(t0);
    slider.max = String(t1);
    $("replay-end").textContent = t1.toFixed(1);
  }

  // Ask for the run at t; while a request is out only the latest position is remembered.
  async seek(t) {
    if (!this.active) return;
    this.t = Math.min(Math.max(t, this.span[0]), this.span[1]);
    $("replay-slider").value = String(this.t);
    $("replay-time").textContent = this.t.toFixed(2);
    this.wanted = this.t;
    this.traces(this.t);
    if (this.inflight) return;
    this.inflight = true;
    const id = this.id;
    try {
      while (this.wanted !== null && this.id === id) {
        const at = this.wanted;
        this.wanted = null;
        const known = this.mapVersion === null ? "" : `&map_version=${this.mapVersion}`;
        const snap = await request("GET", `/api/runs/${encodeURIComponent(id)}/state?t=${at}${known}`);
        if (this.id !== id) return;
        const span = snap.replay && snap.replay.span;
        if (span && span[1] > this.span[1]) this.setSpan(span); // the active run went on
        if (snap.replay && snap.replay.map) this.mapVersion = snap.replay.map.version;
        this.onFrame(snap);
        document.body.dataset.replayT = String(at);
      }
    } catch (err) {
      this.onError(`replay: ${err.message}`);
    } finally {
      this.inflight = false;
    }
  }

  // The traces: a window of twice the plots' width around the cursor, fetched again when
  // the cursor nears its edge; the plots draw the plots' width centred on the cursor.
  async traces(t) {
    const w = this.windowS();
    this.onWindow(t - w / 2, t + w / 2);
    const held = this.loaded;
    const inside = held && t - w / 2 >= held[0] - STEP_EPS && t + w / 2 <= held[1] + STEP_EPS;
    const grows = held && held[1] >= this.span[1] - STEP_EPS;
    if ((inside && !grows) || this.tracesInflight) return;
    this.tracesInflight = true;
    const id = this.id;
    const t0 = Math.max(this.span[0], t - w), t1 = t + w;
    try {
      const data = await request("GET", `/api/runs/${encodeURIComponent(id)}/traces?t0=${t0}&t1=${t1}`);
      if (this.id !== id) return;
      this.loaded = [data.t0, t1];
      this.onTraces(data, [data.t0, data.t1]);
      this.onWindow(this.t - w / 2, this.t + w / 2);
    } catch (err) {
      this.onError(`replay traces: ${err.message}`);
    } finally {
      this.tracesInflight = false;
    }
  }

  play() {
    if (!this.active) return;
    if (this.t >= this.span[1] - STEP_EPS) this.seek(this.span[0]);
    this.playing = true;
    $("replay-play").textContent = "Pause";
    $("replay-play").setAttribute("aria-pressed", "true");
    let last = performance.now();
    const tick = (now) => {
      if (!this.playing) return;
      const speed = Number($("replay-speed").value) || 1;
      const t = this.t + ((now - last) / 1000) * speed;
      last = now;
      if (t >= this.span[1]) { this.seek(this.span[1]); this.pause(); return; }
      this.seek(t);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    $("replay-play").textContent = "Play";
    $("replay-play").setAttribute("aria-pressed", "false");
  }

  // The previous or next change of decision (who is in control, its state, the phase).
  async step(direction) {
    if (!this.active) return;
    this.pause();
    if (this.timeline && this.span[1] >= this.timeline.span[1]) { // a growing run: new decisions
      try {
        const timeline = await request("GET", `/api/runs/${encodeURIComponent(this.id)}/timeline`);
        this.timeline = timeline;
        this.decisions = timeline.decisions || [];
        this.setSpan(timeline.span);
      } catch (err) { /* keep the ones known */ }
    }
    const d = this.decisions;
    let t;
    if (direction > 0) t = d.find((x) => x > this.t + STEP_EPS) ?? this.span[1];
    else t = [...d].reverse().find((x) => x < this.t - STEP_EPS) ?? this.span[0];
    await this.seek(t);
  }
}
