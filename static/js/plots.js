// Scrolling sensor traces with uPlot: data accumulates always; drawing happens at most once
// per animation frame, and not at all while paused. Dragging zooms (and stops following).

const MAX_POINTS = 4000;
const C = { left: "#2563eb", front: "#16a34a", right: "#dc2626", x: "#7c3aed", y: "#0891b2", th: "#ea580c" };

function series(label, stroke, extra = {}) { return { label, stroke, width: 1.5, points: { show: false }, ...extra }; }

const SPECS = {
  "plot-ir-raw": { title: "IR raw (ADC)", series: [series("left", C.left), series("front", C.front), series("right", C.right)] },
  "plot-ir-cm": { title: "IR filtered (cm)", series: [series("left", C.left), series("front", C.front), series("right", C.right)] },
  "plot-wheels": {
    title: "Wheels: target (dashed) vs slewed command",
    series: [series("target L", C.left, { dash: [5, 4] }), series("target R", C.right, { dash: [5, 4] }),
             series("cmd L", C.left), series("cmd R", C.right)],
  },
  "plot-odometry": {
    title: "Odometry (m, rad)",
    series: [series("x", C.x), series("y", C.y), series("θ", C.th, { scale: "rad" })],
    axes: [{}, { label: "m" }, { side: 1, scale: "rad", label: "rad", grid: { show: false } }],
  },
  "plot-ground": {
    title: "Ground sensors (black = high)",
    series: [0, 1, 2, 3, 4].map((i) => series(`g${i}`, ["#111827", "#374151", "#4b5563", "#6b7280", "#9ca3af"][i])),
  },
};

class Trace {
  constructor(el, spec) {
    this.el = el;
    this.data = [[], ...spec.series.map(() => [])];
    const width = Math.max(300, el.clientWidth || 400);
    const opts = {
      title: spec.title,
      width,
      height: 180,
      scales: { x: { time: false } },
      series: [{ label: "t" }, ...spec.series],
      axes: spec.axes || [{}, {}],
      cursor: { drag: { x: true, y: false, setScale: true } },
      legend: { live: true },
      hooks: { setSelect: [() => { this.owner.zoomed = true; }] },
    };
    if (spec.axes && spec.axes.some((a) => a.scale === "rad")) opts.scales.rad = { auto: true };
    this.plot = new uPlot(opts, this.data, el);
  }

  push(t, values) {
    const d = this.data;
    if (d[0].length && t < d[0][d[0].length - 1]) this.clear(); // a new run restarts robot time
    d[0].push(t);
    for (let i = 0; i < values.length; i++) d[i + 1].push(values[i]);
    if (d[0].length > MAX_POINTS) for (const arr of d) arr.splice(0, arr.length - MAX_POINTS);
  }

  clear() { for (const arr of this.data) arr.length = 0; }

  draw(windowS, follow) {
    const t = this.data[0];
    this.el.dataset.points = t.length;
    if (!t.length) { this.plot.setData(this.data); return; }
    this.plot.setData(this.data, !follow);
    if (follow) {
      const max = t[t.length - 1];
      this.plot.setScale("x", { min: Math.max(t[0], max - windowS), max: Math.max(max, t[0] + 0.001) });
    }
  }

  resize() { this.plot.setSize({ width: Math.max(300, this.el.clientWidth), height: 180 }); }
}

export class Plots {
  constructor() {
    this.traces = {};
    for (const [id, spec] of Object.entries(SPECS)) {
      const trace = new Trace(document.getElementById(id), spec);
      trace.owner = this;
      this.traces[id] = trace;
    }
    this.paused = false;
    this.zoomed = false;
    this.windowS = 30;
    this.dirty = false;
    const loop = () => { this.frame(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
    let timer = null;
    window.addEventListener("resize", () => {
      clearTimeout(timer);
      timer = setTimeout(() => Object.values(this.traces).forEach((tr) => tr.resize()), 150);
    });
  }

  sensors(msg) {
    const raw = msg.raw || {}, f = msg.filtered || {}, cm = f.ir_cm || {}, od = f.odometry || {};
    this.traces["plot-ir-raw"].push(msg.t, [raw.ir_left, raw.ir_front, raw.ir_right]);
    this.traces["plot-ir-cm"].push(msg.t, [cm.left, cm.front, cm.right]);
    this.traces["plot-odometry"].push(msg.t, [od.x, od.y, od.theta]);
    const g = f.ground || [];
    this.traces["plot-ground"].push(msg.t, [0, 1, 2, 3, 4].map((i) => i * 1.2 + (g[i] ? 1 : 0)));
    this.dirty = true;
  }

  motors(msg) {
    const [tl, tr] = msg.target || [], [cl, cr] = msg.command || [];
    this.traces["plot-wheels"].push(msg.t, [tl, tr, cl, cr]);
    this.dirty = true;
  }

  clear() { Object.values(this.traces).forEach((tr) => tr.clear()); this.dirty = true; }

  setPaused(paused) { this.paused = paused; this.dirty = true; }

  follow() { this.zoomed = false; this.dirty = true; }

  frame() {
    if (!this.dirty || this.paused) return;
    this.dirty = false;
    for (const tr of Object.values(this.traces)) tr.draw(this.windowS, !this.zoomed);
  }
}
