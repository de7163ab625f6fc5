// The non-graphical panels: behaviours, sensor readouts, the log console, the run summary.

const $ = (id) => document.getElementById(id);
const LOG_LINES = 600;

export function fmt(v, digits = 2) {
  return typeof v === "number" && Number.isFinite(v) ? v.toFixed(digits) : "—";
}

export class Behaviours {
  constructor() { this.list = $("behaviours"); this.names = ""; }

  update(msg) {
    const names = (msg.list || []).join("|");
    if (names !== this.names) {
      this.names = names;
      this.list.replaceChildren(...(msg.list || []).map((name) => {
        const li = document.createElement("li");
        li.dataset.behaviour = name;
        li.setAttribute("data-testid", `behaviour-${name}`);
        li.innerHTML = '<span class="name"></span><span class="test"></span>';
        li.querySelector(".name").textContent = name;
        return li;
      }));
    }
    for (const li of this.list.children) {
      const name = li.dataset.behaviour;
      const test = Boolean(msg.tests && msg.tests[name]);
      li.dataset.test = String(test);
      li.dataset.active = String(name === msg.active);
      li.querySelector(".test").textContent = test ? "ready" : "—";
    }
    $("active-behaviour").textContent = msg.active || "none";
    $("behaviour-state").textContent = msg.behaviour_state || "—";
  }

  clear() { this.names = ""; this.list.replaceChildren(); $("active-behaviour").textContent = "—"; }
}

// The latest-values table: one column per range sensor the robot profile names.
export class SensorTable {
  constructor() { this.names = ""; this.sensors = []; this.announced = false; }

  setSensors(sensors, announced = true) {
    this.announced = announced;
    const names = sensors.map((s) => s.name).join("|");
    if (names === this.names) return;
    this.names = names;
    this.sensors = sensors;
    const head = $("sensor-head"), raw = $("sensor-raw"), cm = $("sensor-cm");
    const cell = (tag, text, id) => { const c = document.createElement(tag); c.textContent = text; if (id) c.id = id; return c; };
    head.replaceChildren(cell("th", ""), ...sensors.map((s) => cell("th", s.name)));
    raw.replaceChildren(cell("th", "raw"), ...sensors.map((s) => cell("td", "—", `ir-raw-${s.name}`)));
    const unit = [...new Set(sensors.map((s) => s.unit))].join(", ");
    cm.replaceChildren(cell("th", `filtered ${unit}`), ...sensors.map((s) => cell("td", "—", `ir-cm-${s.name}`)));
    $("sensor-table").dataset.sensors = sensors.map((s) => s.name).join(",");
  }

  clear() {
    for (const s of this.sensors) for (const id of [`ir-raw-${s.name}`, `ir-cm-${s.name}`]) if ($(id)) $(id).textContent = "—";
    $("ground-bits").replaceChildren();
  }

  show(msg, rawValue) {
    const raw = msg.raw || {}, cm = (msg.filtered || {}).ir_cm || {};
    const keys = Object.keys(cm);
    if (!this.announced && keys.join("|") !== this.names) { // no robot message: what is there
      this.setSensors(keys.map((name) => ({ name, unit: "cm" })), false);
    }
    this.sensors.forEach((s, i) => {
      const rawCell = $(`ir-raw-${s.name}`), cmCell = $(`ir-cm-${s.name}`);
      const v = rawValue(raw, s.name, i);
      if (rawCell) rawCell.textContent = typeof v === "number" ? fmt(v, Number.isInteger(v) ? 0 : 2) : "—";
      if (cmCell) cmCell.textContent = fmt(cm[s.name], 1);
    });
    const g = (msg.filtered || {}).ground || [];
    const bits = $("ground-bits");
    if (bits.childElementCount !== g.length) bits.replaceChildren(...g.map(() => document.createElement("i")));
    g.forEach((on, i) => bits.children[i].classList.toggle("on", Boolean(on)));
  }
}

// A scoring simulator's view of the run (CiberRato): hidden when the robot has none.
export function showCompetition(msg) {
  const panel = $("competition");
  panel.hidden = !msg;
  if (!msg) return;
  const leds = msg.leds || {};
  for (const led of ["visiting", "returning", "end"]) {
    const el = $(`led-${led}`);
    el.dataset.on = String(Boolean(leds[led]));
    el.title = `${led} LED ${leds[led] ? "on" : "off"}`;
  }
  const num = (v) => (typeof v === "number" && Number.isFinite(v) ? String(v) : "—");
  $("comp-score").textContent = num(msg.score);
  $("comp-cycles").textContent = num(msg.time);
  $("comp-left").textContent = msg.sim_time === null || msg.sim_time === undefined ? "no limit" : num(msg.cycles_left);
  $("comp-collisions").textContent = num(msg.collisions);
  $("comp-state").textContent = msg.state || "—";
}

export function showMotors(msg) {
  const [cl, cr] = msg.command || [];
  $("wheel-left").textContent = fmt(cl, 0);
  $("wheel-right").textContent = fmt(cr, 0);
}

export class Log {
  constructor() { this.el = $("log"); $("btn-clear-log").onclick = () => this.el.replaceChildren(); }

  // Every line has both stamps, each in its own column: the wall clock when it arrived,
  // and robot time (the message's own, else the run's latest; blank before the run moves).
  add(level, text, t) {
    const atBottom = this.el.scrollHeight - this.el.scrollTop - this.el.clientHeight < 20;
    const line = document.createElement("div");
    line.className = String(level || "info").toLowerCase();
    const wall = document.createElement("span");
    wall.className = "wall";
    wall.textContent = new Date().toLocaleTimeString([], { hour12: false });
    const stamp = document.createElement("span");
    stamp.className = "t";
    stamp.textContent = typeof t === "number" && Number.isFinite(t) ? `t ${t.toFixed(2).padStart(7)}` : "t       —";
    line.dataset.t = typeof t === "number" ? String(t) : "";
    line.append(wall, stamp, `${String(level || "info").toUpperCase().padEnd(7)} ${text}`);
    this.el.appendChild(line);
    while (this.el.childElementCount > LOG_LINES) this.el.firstChild.remove();
    if (atBottom) this.el.scrollTop = this.el.scrollHeight;
  }
}

export function showSummary(msg) {
  const dl = $("summary");
  const rows = Object.entries(msg).filter(([k]) => k !== "type");
  dl.replaceChildren(...rows.flatMap(([k, v]) => {
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = k;
    dd.textContent = typeof v === "object" ? JSON.stringify(v) : String(v);
    return [dt, dd];
  }));
  dl.hidden = rows.length === 0;
}

export function clearSummary() { $("summary").replaceChildren(); $("summary").hidden = true; }
