// Scrolling sensor traces with uPlot: data accumulates always; drawing happens at most once
// per animation frame, and not at all while paused. Dragging zooms (and stops following).

const MAX_POINTS = 4000;
const C = { left: "#2563eb", front: "#16a34a", right: "#dc2626", back: "#9333ea", x: "#7c3aed", y: "#0891b2", th: "#ea580c" };
const PALETTE = ["#0d9488", "#ca8a04", "#db2777", "#4f46e5", "#65a30d", "#0284c7"]; // sensors beyond the named ones
const GREYS = ["#111827", "#374151", "#4b5563", "#6b7280", "#9ca3af", "#d1d5db"];
export const MR32 = { sensors: ["left", "front", "right"].map((name) => ({ name, unit: "cm" })), ground_sensors: 5 };

const GROUND_LANE = 1.2; // a ground sensor's lane height: 0 white, 1 black, then a gap
const WHEEL_UNIT = "% of full speed";

function series(label, stroke, extra = {}) { return { label, stroke, width: 1.5, points: { show: false }, ...extra }; }

function colour(name, i) { return C[name] || PALETTE[i % PALETTE.length]; }

// A sensor's raw value in the source's own record: the MR32 frame names it ir_<name>, a
// record may name it <name>, or hold one array "ir" in the profile's order (CiberRato).
export function rawValue(raw, name, i) {
  if (raw[`ir_${name}`] !== undefined) return raw[`ir_${name}`];
  if (typeof raw[name] === "number") return raw[name];
  return Array.isArray(raw.ir) ? raw.ir[i] : undefined;
}

function unitOf(sensors) {
  const units = [...new Set(sensors.map((s) => s.unit).filter(Boolean))];
  return units.length === 1 ? units[0] : units.join(", ");
}

// The traces whose series depend on the robot: one per range sensor, one per ground sensor.
function robotSpecs(robot) {
  const sensors = robot.sensors, unit = unitOf(sensors);
  const mixed = unit.includes(","); // different units: each label says its own
  const perSensor = (units) => sensors.map((s, i) => series(units && mixed ? `${s.name} (${s.unit})` : s.name, colour(s.name, i)));
  const n = robot.ground_sensors;
  const ground = Array.from({ length: n }, (_, i) => series(`g${i}`, GREYS[i % GREYS.length]));
  return {
    "plot-ir-raw": { title: "Range sensors, raw (as the robot reports them)", series: perSensor(false) },
    "plot-ir-cm": { title: `Range sensors, filtered${unit && !mixed ? ` (${unit})` : ""}`, series: perSensor(true) },
    // One lane per sensor, g0 at the bottom: the trace steps up in its lane on black floor.
    "plot-ground": {
      title: "Ground sensors: each lane steps up on black",
      series: ground,
      scales: { y: { auto: false, range: [-0.2, Math.max(1, n * GROUND_LANE - 0.2)] } },
      axes: [{}, {
        label: "sensor",
        splits: () => Array.from({ length: n }, (_, i) => i * GROUND_LANE + 0.5),
        values: (u, splits) => splits.map((v) => `g${Math.round((v - 0.5) / GROUND_LANE)}`),
        grid: { show: false },
      }],
    },
  };
}

const SPECS = {
  ...robotSpecs(MR32),
  "plot-wheels": {
    title: `Wheels: target (dashed) vs slewed command (${WHEEL_UNIT})`,
    series: [series("target L", C.left, { dash: [5, 4] }), series("target R", C.right, { dash: [5, 4] }),
             series("cmd L", C.left), series("cmd R", C.right)],
    axes: [{}, { label: WHEEL_UNIT }],
  },
  "plot-odometry": {
    title: "Odometry (m, rad; θ breaks where it wraps at ±π)",
    series: [series("x", C.x), series("y", C.y), series("θ", C.th, { scale: "rad" })],
    axes: [{}, { label: "m" }, { side: 1, scale: "rad", label: "rad", grid: { show: false } }],
  },
};

class Trace {
  constructor(el, spec) {
    this.el = el;
    el.dataset.series = spec.series.map((sr) => sr.label).join(",");
    el.dataset.points = 0;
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
      hooks: { setSelect: [() => { this.owner.zoomed = true; }], draw: [(u) => this.drawCursor(u)] },
    };
    if (spec.axes && spec.axes.some((a) => a.scale === "rad")) opts.scales.rad = { auto: true };
    Object.assign(opts.scales, spec.scales || {});
    this.plot = new uPlot(opts, this.data, el);
    el.uplot = this.plot; // for a test (or a console) to read the scales it shows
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
    this.el.dataset.first = t.length ? t[0].toFixed(2) : "";
    if (!t.length) { this.plot.setData(this.data); return; }
    // Never let new data reset the scales: a zoomed plot keeps its zoom while the run goes on.
    this.plot.setData(this.data, false);
    if (follow) {
      const max = t[t.length - 1];
      this.plot.setScale("x", { min: Math.max(t[0], max - windowS), max: Math.max(max, t[0] + 0.001) });
    }
  }

  // Replay: a vertical line at the replay's time (the owner's cursorT), over the traces.
  drawCursor(u) {
    const t = this.owner && this.owner.range ? this.owner.cursorT : null;
    if (typeof t !== "number") return;
    const x = Math.round(u.valToPos(t, "x", true));
    const { top, height } = u.bbox, ctx = u.ctx;
    ctx.save();
    ctx.strokeStyle = "#b45309";
    ctx.lineWidth = 1.5 * (window.devicePixelRatio || 1);
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
    ctx.restore();
  }

  // Replay: the window [min, max] of robot time, whatever the data's own ends.
  drawRange(min, max) {
    this.el.dataset.points = this.data[0].length;
    this.el.dataset.first = this.data[0].length ? this.data[0][0].toFixed(2) : "";
    this.el.dataset.range = `${min.toFixed(2)},${max.toFixed(2)}`;
    this.plot.setData(this.data, false);
    this.plot.setScale("x", { min, max: Math.max(max, min + 0.001) });
  }

  resize() { this.plot.setSize({ width: Math.max(300, this.el.clientWidth), height: 180 }); }

  destroy() { this.plot.destroy(); this.el.replaceChildren(); }
}

export class Plots {
  constructor() {
    this.traces = {};
    for (const [id, spec] of Object.entries(SPECS)) this.build(id, spec);
    this.robot = MR32;
    this.names = MR32.sensors.map((s) => s.name);
    this.announced = false; // a robot message said which sensors there are
    this.paused = false;
    this.zoomed = false;
    this.windowS = 30;
    this.lastTheta = null;
    this.dirty = false;
    const loop = () => { this.frame(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
    let timer = null;
    window.addEventListener("resize", () => {
      clearTimeout(timer);
      timer = setTimeout(() => Object.values(this.traces).forEach((tr) => tr.resize()), 150);
    });
  }

  build(id, spec) {
    if (this.traces[id]) this.traces[id].destroy();
    const trace = new Trace(document.getElementById(id), spec);
    trace.owner = this;
    this.traces[id] = trace;
  }

  // The robot profile of the run (the "robot" message): one trace per sensor it names.
  setRobot(robot, announced = true) {
    if (!robot || !Array.isArray(robot.sensors)) return;
    this.announced = announced;
    const names = robot.sensors.map((s) => s.name);
    const same = names.join("|") === this.names.join("|") && robot.ground_sensors === this.robot.ground_sensors
      && unitOf(robot.sensors) === unitOf(this.robot.sensors);
    this.robot = { sensors: robot.sensors, ground_sensors: robot.ground_sensors ?? this.robot.ground_sensors };
    this.names = names;
    if (same) return;
    for (const [id, spec] of Object.entries(robotSpecs(this.robot))) this.build(id, spec);
    this.dirty = true;
  }

  sensors(msg) {
    const raw = msg.raw || {}, f = msg.filtered || {}, cm = f.ir_cm || {}, od = f.odometry || {};
    const keys = Object.keys(cm);
    if (!this.announced && keys.join("|") !== this.names.join("|")) { // no robot message: what is there
      this.setRobot({ sensors: keys.map((name) => ({ name, unit: "cm" })), ground_sensors: (f.ground || []).length
        || this.robot.ground_sensors }, false);
    }
    const names = this.names;
    this.traces["plot-ir-raw"].push(msg.t, names.map((name, i) => rawValue(raw, name, i) ?? null));
    this.traces["plot-ir-cm"].push(msg.t, names.map((name) => cm[name] ?? null));
    // Heading wraps at ±π: a jump of more than π is the wrap, not a turn: break the line there
    // (this sample's θ left out) instead of drawing a vertical line across the plot.
    const theta = typeof od.theta === "number" ? od.theta : null;
    const wrapped = theta !== null && this.lastTheta !== null && Math.abs(theta - this.lastTheta) > Math.PI;
    this.lastTheta = theta;
    this.traces["plot-odometry"].push(msg.t, [od.x, od.y, wrapped ? null : theta]);
    const g = f.ground || [], n = this.robot.ground_sensors;
    this.traces["plot-ground"].push(msg.t, Array.from({ length: n }, (_, i) => i * GROUND_LANE + (g[i] ? 1 : 0)));
    this.dirty = true;
  }

  motors(msg) {
    const [tl, tr] = msg.target || [], [cl, cr] = msg.command || [];
    this.traces["plot-wheels"].push(msg.t, [tl, tr, cl, cr]);
    this.dirty = true;
  }

  clear() { Object.values(this.traces).forEach((tr) => tr.clear()); this.lastTheta = null; this.dirty = true; }

  setPaused(paused) { this.paused = paused; this.dirty = true; }

  follow() { this.zoomed = false; this.dirty = true; }

  // Replay: draw the window [min, max] around the cursor; live() goes back to following.
  showRange(min, max) { this.range = [min, max]; this.cursorT = (min + max) / 2; this.dirty = true; }

  live() { this.range = null; this.dirty = true; }

  frame() {
    if (!this.dirty || this.paused) return;
    this.dirty = false;
    if (this.range) {
      for (const tr of Object.values(this.traces)) tr.drawRange(this.range[0], this.range[1]);
      return;
    }
    for (const tr of Object.values(this.traces)) tr.draw(this.windowS, !this.zoomed);
  }
}
