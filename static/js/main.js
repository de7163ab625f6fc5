// Dashboard entry point: routes stream messages to the views, and buttons to the REST API.

import { ApiError, download, request, takeTokenFromHash, token } from "./api.js";
import { clearClock, showClock } from "./clock.js";
import { MapView } from "./mapview.js";
import { fromRest, mergeMap } from "./mapdelta.js";
import { closeCompare, compareRuns } from "./compare.js";
import { Behaviours, Log, SensorTable, clearSummary, fmt, showCompetition, showMotors } from "./panels.js";
import { MR32, Plots, rawValue } from "./plots.js";
import { Replay } from "./replay.js";
import { RunsPanel } from "./runs.js";
import { outcomeText, showResult } from "./summary.js";
import { SimForm } from "./simform.js";
import { Stream } from "./stream.js";

const $ = (id) => document.getElementById(id);
const ALLOWED = {
  start: ["idle", "stopped", "paused"],
  stop: ["running", "paused"],
  reset: ["idle", "stopped", "paused", "finished", "estopped", "failed"],
};

const ui = {
  runId: null, state: null, cellM: 0.45, arena: null, truthAvailable: false, truth: null,
  latest: { arbiter: null, sensors: null, motors: null, map: null }, skipped: 0, asciiAt: 0,
  stateSeen: 0, // state messages read from the stream: a REST answer asked before the last one is older
};
const mapView = new MapView($("map-svg"));
const plots = new Plots();
const behaviours = new Behaviours();
const sensorTable = new SensorTable();
sensorTable.setSensors(MR32.sensors, false); // until the server says which robot it drives
const log = new Log();
const simForm = new SimForm(() => { refreshState(); loadTruth(true); });
// Messages that draw the run: while a recording is replayed the live ones are not drawn.
const DRAWN = new Set(["robot", "competition", "sensors", "motors", "arbiter", "map", "log", "summary"]);
const BACKFILL_S = 120; // robot seconds of traces a reloaded page fetches from the recording
const replay = new Replay({
  onOpen: openReplay, onClose: closeReplay, onFrame: drawReplay,
  onTraces: loadTraces, onWindow: (t0, t1) => plots.showRange(t0, t1),
  onError: (text) => log.add("error", text), windowS: () => plots.windowS,
});
const runs = new RunsPanel({
  onOpen: (id) => { runs.setOpen(id); replay.open(id); },
  onCompare: (a, b) => compareRuns(a, b).catch((err) => log.add("error", `compare: ${err.message}`)),
  onError: (text) => log.add("error", text),
});

function setState(state, runId, reason) {
  if (runId !== undefined && runId !== ui.runId) newRun(runId);
  ui.state = state;
  const badge = $("run-state");
  badge.textContent = state;
  badge.dataset.state = state;
  for (const [action, states] of Object.entries(ALLOWED)) $(`btn-${action}`).disabled = !states.includes(state);
  simForm.setEditable(state === "idle");
  if (state === "running" && !replay.active) { showResult(null); mapView.setRoutes([]); } // resumed
  if (state !== "running" && !replay.active) { // halted: the robot was sent zero, whatever the last trace says
    ui.drawnMotors = ui.latest.motors;
    showMotors({ command: [0, 0] });
  }
  const banner = $("banner");
  const text = { estopped: "EMERGENCY STOP latched — reset to clear it", failed: `Run failed: ${reason || ""}`,
                 paused: `Paused: ${reason || "robot link lost"}` }[state];
  banner.hidden = !text;
  banner.textContent = text || "";
  banner.dataset.state = state;
}

function newRun(runId) {
  ui.runId = runId;
  ui.staleSeen = 0;
  $("run-id").textContent = runId;
  if (replay.active) return; // the replayed run stays drawn; closing the replay redraws live
  plots.clear();
  behaviours.clear();
  clearSummary();
  showResult(null);
  mapView.setRoutes([]);
  mapView.setTrail([]);
  showCompetition(null);
  clearClock();
  ui.latest = { arbiter: null, sensors: null, motors: null, map: null };
  ui.drawnArbiter = ui.drawnSensors = ui.drawnMotors = null;
  for (const id of ["phase", "robot-time", "cell", "pose", "behaviour-state", "wheel-left", "wheel-right"]) {
    $(id).textContent = "—"; // the previous run's readouts: none of them holds for this one
  }
  sensorTable.clear();
  if (ui.arena) { mapView.setArena(ui.arena); showFrame(); }
}

// Which frame the map is drawn in: relative to the start cell, or the arena's own cells.
function showFrame() {
  const view = mapView.view;
  if (!view) return;
  const node = $("map-frame");
  node.dataset.frame = view.frame;
  $("legend-known").hidden = view.frame !== "start";
  if (view.frame === "start") {
    const [w, h] = view.extent;
    node.textContent = "map relative to the start";
    node.title = `cells relative to the start cell S (0, 0); the ${w} × ${h} arena can still lie `
      + `within x ${view.x0}…${view.x1}, y ${view.y0}…${view.y1}`;
  } else {
    node.textContent = "arena";
    node.title = "the arena's own cells, (0, 0) south-west";
  }
}

function setArena(source) {
  if (source && source.kind) ui.sourceKind = source.kind;
  if (!source || !source.arena) return;
  const a = source.arena;
  ui.arena = { width: a.width, height: a.height, start: a.start, targets: [], frame: a.frame, extent: a.extent };
  $("truth-toggle-label").hidden = source.kind !== "sim";
}

async function loadTruth(force = false) {
  if (!ui.truthAvailable || (ui.truth && !force)) return;
  try {
    ui.truth = await request("GET", "/api/sim/truth");
    mapView.setTruth(ui.truth);
  } catch (err) { /* not a simulation */ }
}

async function refreshState() {
  const asked = ui.stateSeen;
  try {
    const snap = await request("GET", "/api/state");
    // The stream said what happened since this was asked (e.g. a stop): the answer is older.
    if (ui.stateSeen !== asked) return snap;
    setArena(snap.source);
    if (snap.run_id !== ui.runId) newRun(snap.run_id);
    else if (!ui.latest.map && ui.arena) { mapView.setArena(ui.arena); showFrame(); }
    setState(snap.state, snap.run_id, snap.error);
    applySnapshot(snap);
    if (snap.link) showLink(snap.link, (snap.counters || {}).stale_cycles);
    showRecording(snap.recording, snap.recording_error);
    return snap;
  } catch (err) { return null; }
}

function onMessage(msg) {
  if (replay.active && DRAWN.has(msg.type)) return;
  switch (msg.type) {
    case "hello": {
      ui.stateSeen += 1;
      if (replay.active) { setState(msg.snapshot.state, msg.snapshot.run_id, msg.snapshot.error); break; }
      ui.cellM = msg.cell_m || ui.cellM;
      ui.truthAvailable = Boolean(msg.truth_available);
      const snap = msg.snapshot || {};
      setArena(snap.source);
      if (snap.run_id !== ui.runId) newRun(snap.run_id);
      else if (!ui.latest.map && ui.arena) { mapView.setArena(ui.arena); showFrame(); }
      setState(snap.state, snap.run_id, snap.error);
      applySnapshot(snap);
      showRecording(msg.recording, msg.recording_error);
      loadTruth();
      if (msg.recording && snap.state && snap.state !== "idle" && !replay.active) backfill(msg.recording, snap.run_id);
      break;
    }
    case "state":
      ui.stateSeen += 1;
      setState(msg.state, msg.run_id, msg.reason);
      log.add("state", `${msg.state}${msg.reason ? ` — ${msg.reason}` : ""}`, robotTime());
      if (msg.state === "running") setTimeout(refreshState, 300);
      if (msg.state !== "paused") setTimeout(() => runs.refresh(), 500); // a run began or ended
      break;
    case "robot":
      if (msg.run_id !== ui.runId) newRun(msg.run_id);
      showRobot(msg);
      break;
    case "competition":
      if (msg.run_id === ui.runId) showCompetition(msg);
      break;
    case "sensors": ui.latest.sensors = msg; if (ui.backfill) ui.backfill.sensors.push(msg); else plots.sensors(msg); break;
    case "motors": ui.latest.motors = msg; if (ui.backfill) ui.backfill.motors.push(msg); else plots.motors(msg); break;
    case "arbiter": ui.latest.arbiter = msg; break;
    case "map": applyMap(msg); break;
    case "log":
      if (ui.backfill) ui.backfill.log.push(msg);
      else log.add(msg.level, msg.message, msg.t);
      if (msg.logger === "recorder") showRecording(null, msg.message);
      break;
    case "link": showLink(msg.status || {}, msg.stale_cycles); break;
    case "summary":
      if (msg.run_id !== ui.runId) break;
      // a tab opened after a stop and a resume is sent the stop's summary: not the end
      if (ui.state === "running" && ui.latest.arbiter && msg.t < ui.latest.arbiter.t) break;
      showResult(msg);
      mapView.setRoutes([{ name: "driven", cells: msg.route }]);
      log.add("info", `run ended: ${outcomeText(msg.outcome)} after ${fmt(msg.sim_time_s, 1)} s of robot time`, msg.t);
      setTimeout(() => runs.refresh(), 300);
      break;
    case "skipped":
      ui.skipped += msg.count;
      $("skipped").textContent = ui.skipped;
      log.add("warning", `this tab fell behind: ${msg.count} messages skipped`, robotTime());
      break;
    default: break;
  }
}

// The robot profile (``robot`` message or ``/api/state``) says which sensors to plot.
function showRobot(robot) {
  if (!robot || !Array.isArray(robot.sensors)) return;
  plots.setRobot(robot);
  sensorTable.setSensors(robot.sensors);
  $("robot-name").textContent = robot.name || "—";
}

function applySnapshot(snap) {
  if (snap.robot) showRobot(snap.robot);
  if ("competition" in snap) showCompetition(snap.competition);
}

function applyMap(msg) {
  const merged = mergeMap(ui.latest.map, msg);
  if (merged) { ui.latest.map = merged; ui.mapDirty = true; return; }
  const held = ui.latest.map || ui.heldMap;
  ui.latest.map = null; // until the whole map is back, deltas do not apply
  ui.heldMap = held;
  if (ui.mapFetching) return;
  ui.mapFetching = true;
  request("GET", "/api/map?format=json").then((map) => {
    if (ui.latest.map || ui.runId !== msg.run_id) return; // a full map came first
    ui.latest.map = fromRest(map, msg, held);
    ui.mapDirty = true;
  }).catch(() => { /* the next full map message repairs it */ })
    .finally(() => { ui.mapFetching = false; ui.heldMap = null; });
}

function showRecording(id, error) {
  // A recording that failed must be impossible to miss: the card says so in red.
  const node = $("recording-id");
  node.textContent = error ? "NOT RECORDING" : (id || "—");
  node.classList.toggle("alarm", Boolean(error));
  node.title = error || "";
}

function showLink(status, staleCycles) {
  ui.link = status;
  const pill = $("link-pill");
  if (stream.state !== "live") { // the stream is down: what the robot does now is unknown
    pill.dataset.state = "unknown";
    pill.textContent = "robot: ? (no stream)";
    pill.title = "the dashboard lost its stream to the server: the robot's link is not known";
    return;
  }
  pill.dataset.state = status.state || "disconnected";
  pill.textContent = `robot: ${status.state || "—"}`;
  pill.title = `${status.kind || ""} ${status.detail || ""}`.trim();
  showPace(status.speed);
  if (typeof staleCycles === "number") showLate(staleCycles);
}

// A simulator played slower than asked: the run is the same, only shown slower.
function showPace(speed) {
  const pace = $("pace");
  const reached = speed && speed.reached;
  const slow = Boolean(speed) && speed.kept === false && typeof reached === "number"; // the server judges
  pace.hidden = !slow;
  if (!slow) return;
  pace.textContent = `speed ×${reached < 10 ? reached.toFixed(1) : reached.toFixed(0)} of ×${speed.asked}`;
  pace.title = "this machine cannot keep the asked speed: the run is the same, shown slower";
}

// A real robot cannot wait: cycles whose data came too late are not acted on (robot held still).
function showLate(staleCycles) {
  const late = $("late");
  const grew = ui.staleSeen !== undefined && staleCycles > ui.staleSeen;
  const missed = grew ? staleCycles - ui.staleSeen : 0;
  ui.staleSeen = staleCycles;
  late.hidden = !grew;
  if (!grew) return;
  late.textContent = `late data: ${missed} cycle${missed === 1 ? "" : "s"} missed (${staleCycles} this run)`;
  late.title = "the agent did not answer these cycles in time: the robot was told to stand still";
}

function render() {
  if (replay.active) { requestAnimationFrame(render); return; }
  const { arbiter, sensors, motors, map } = ui.latest;
  if (map && ui.mapDirty) {
    ui.mapDirty = false;
    mapView.setMap(map);
    showFrame();
    if (!$("ascii-map").hidden && performance.now() - ui.asciiAt > 500) refreshAscii();
  }
  if (arbiter && arbiter !== ui.drawnArbiter) {
    ui.drawnArbiter = arbiter;
    behaviours.update(arbiter);
    showClock(arbiter.budget);
    mapView.setPose(arbiter.pose, ui.cellM, arbiter.true_pose);
    $("phase").textContent = arbiter.phase || "—";
    $("cell").textContent = arbiter.cell ? `(${arbiter.cell[0]}, ${arbiter.cell[1]})` : "—";
    const p = arbiter.pose || {};
    $("pose").textContent = `${fmt(p.x)} ${fmt(p.y)} ${fmt(p.theta)}`;
    $("robot-time").textContent = fmt(arbiter.t, 1);
  }
  if (sensors && sensors !== ui.drawnSensors) { ui.drawnSensors = sensors; sensorTable.show(sensors, rawValue); }
  if (motors && motors !== ui.drawnMotors) { ui.drawnMotors = motors; showMotors(motors); }
  requestAnimationFrame(render);
}

// A page (re)loaded mid-run: the run's traces and log so far come from its recording; live
// messages arriving meanwhile are held and drawn after them.
async function backfill(recording, runId) {
  ui.backfill = { sensors: [], motors: [], log: [] };
  const ref = encodeURIComponent(recording);
  try {
    const state = await request("GET", `/api/runs/${ref}/state`);
    if (state.run_id !== runId || ui.runId !== runId) return;
    const end = state.replay.span[1];
    const traces = await request("GET", `/api/runs/${ref}/traces?t0=${end - BACKFILL_S}&t1=${end}`);
    if (ui.runId !== runId || replay.active) return;
    const held = ui.backfill;
    const firstLive = (list) => (list.length ? list[0].t : Infinity);
    plots.clear();
    for (const m of traces.sensors) if (m.t < firstLive(held.sensors)) plots.sensors(m);
    for (const m of traces.motors) if (m.t < firstLive(held.motors)) plots.motors(m);
    const shown = new Set();
    const lines = [...log.el.children];
    log.el.replaceChildren();
    for (const m of [...state.replay.log, ...held.log]) {
      const key = `${m.t}|${m.message}`;
      if (shown.has(key)) continue;
      shown.add(key);
      log.add(m.level, m.message, m.t);
    }
    for (const line of lines) log.el.appendChild(line);
  } catch (err) {
    log.add("warning", `the run's history could not be loaded: ${err.message}`);
  } finally {
    const held = ui.backfill;
    ui.backfill = null;
    if (held) { held.sensors.forEach((m) => plots.sensors(m)); held.motors.forEach((m) => plots.motors(m)); }
  }
}

// -- replay of a recording ------------------------------------------------------------

function openReplay(id, timeline) {
  ui.liveTruth = ui.truth;
  log.el.replaceChildren();
  plots.clear();
  if (timeline.robot) showRobot(timeline.robot);
  setArena(timeline.source);
  if (ui.arena) { mapView.setArena(ui.arena); showFrame(); }
  mapView.setTruth(timeline.truth || null);
  $("truth-toggle-label").hidden = !timeline.truth;
  ui.cellM = timeline.cell_m || ui.cellM;
}

function closeReplay() {
  runs.setOpen(null);
  plots.live();
  mapView.setTrail([]);
  mapView.setRoutes([]);
  mapView.setTruth(ui.liveTruth || null);
  showResult(null);
  log.el.replaceChildren();
  ui.runId = null; // the hello of the new connection redraws the live run from scratch
  ui.latest = { arbiter: null, sensors: null, motors: null, map: null };
  ui.drawnArbiter = ui.drawnSensors = ui.drawnMotors = null;
  stream.reconnectNow();
}

function drawReplay(snap) {
  const r = snap.replay || {};
  ui.cellM = r.cell_m || ui.cellM;
  if (r.map) { mapView.setMap(r.map); showFrame(); } else if (!r.map_unchanged && ui.arena) mapView.setArena(ui.arena);
  mapView.setTrail(r.trail, ui.cellM);
  mapView.setRoutes(r.summary ? [{ name: "driven", cells: r.summary.route }] : []);
  const a = r.arbiter;
  if (a) {
    behaviours.update(a);
    showClock(a.budget);
    mapView.setPose(a.pose, ui.cellM, a.true_pose);
    $("phase").textContent = a.phase || "—";
    $("cell").textContent = a.cell ? `(${a.cell[0]}, ${a.cell[1]})` : "—";
    const p = a.pose || {};
    $("pose").textContent = `${fmt(p.x)} ${fmt(p.y)} ${fmt(p.theta)}`;
  } else {
    behaviours.clear();
  }
  $("robot-time").textContent = fmt(snap.t, 1);
  if (r.sensors) sensorTable.show(r.sensors, rawValue);
  if (r.motors) showMotors(r.motors);
  showCompetition(snap.competition);
  showResult(r.summary);
  if (!$("ascii-map").hidden) refreshAscii();
  log.el.replaceChildren();
  for (const m of r.log || []) log.add(m.level, m.message, m.t);
}

function loadTraces(data) {
  plots.clear();
  for (const m of data.sensors) plots.sensors(m);
  for (const m of data.motors) plots.motors(m);
}

async function refreshAscii() {
  ui.asciiAt = performance.now();
  // A replay shows its recording's map at the slider's time, never the live one.
  const url = replay.active
    ? `/api/runs/${encodeURIComponent(replay.id)}/map?t=${replay.t}`
    : "/api/map?format=ascii";
  try { $("ascii-map").textContent = await request("GET", url); } catch (err) { /* keep last */ }
}

// Robot time of the run on screen, for log lines whose message carries none (state changes).
function robotTime() {
  const a = ui.latest.arbiter;
  return a && typeof a.t === "number" ? a.t : null;
}

// A refused or failed action is shown by the controls (and logged), not only in the Log card.
function actionError(text) {
  const node = $("action-error");
  node.hidden = !text;
  node.textContent = text || "";
}

async function act(action, path) {
  actionError("");
  try {
    if (action === "start" && simForm.dirty && ui.state === "idle") { // edits not applied: apply first
      if (!await simForm.apply()) { actionError("start: the simulation setup was not applied (see the form)"); return; }
    }
    const asked = ui.stateSeen;
    const result = await request("POST", path);
    if (ui.stateSeen === asked) setState(result.state, result.run_id); // else the stream's is newer
  } catch (err) {
    const text = err instanceof ApiError ? err.message : `the server cannot be reached (${err.message})`;
    actionError(`${action}: ${text}`);
    log.add("error", `${action}: ${text}`, robotTime());
  }
}

function isField(node) {
  return Boolean(node && node.closest && node.closest("input, select, textarea, [contenteditable], dialog"));
}

async function saveRecording(format) {
  const snap = await refreshState();
  const id = snap && snap.recording;
  if (!id) { log.add("warning", "no recording yet: start a run first"); return; }
  try { await download(`/api/runs/${encodeURIComponent(id)}?format=${format}`, `${id}.${format}`); } catch (err) {
    log.add("error", `download: ${err.message}`);
  }
}

function wire() {
  $("btn-start").onclick = () => act("start", "/api/run/start");
  $("btn-stop").onclick = () => act("stop", "/api/run/stop");
  $("btn-reset").onclick = () => act("reset", "/api/run/reset");
  $("btn-estop").onclick = () => act("e-stop", "/api/estop");
  // Esc: while the robot moves it always stops it, wherever the focus is; while it stands,
  // Esc typed in a form field (leaving a select, a dialog) latches nothing.
  document.addEventListener("keydown", (ev) => {
    if (ev.key !== "Escape" || ev.repeat) return;
    if (ui.state === "running") { act("e-stop", "/api/estop"); return; }
    if (!isField(ev.target) && !$("token-dialog").open) act("e-stop", "/api/estop");
  }, true);
  $("toggle-truth").onchange = (ev) => {
    mapView.setShowTruth(ev.target.checked);
    if (!replay.active) loadTruth(); // a replay draws its own recording's maze, never the live one
  };
  $("btn-ascii").onclick = (ev) => {
    const pre = $("ascii-map");
    pre.hidden = !pre.hidden;
    ev.target.setAttribute("aria-pressed", String(!pre.hidden));
    if (!pre.hidden) refreshAscii();
  };
  $("btn-pause-plots").onclick = (ev) => {
    plots.setPaused(!plots.paused);
    ev.target.setAttribute("aria-pressed", String(plots.paused));
    ev.target.textContent = plots.paused ? "Resume" : "Pause";
  };
  $("btn-follow").onclick = () => plots.follow();
  $("plot-window").onchange = (ev) => { plots.windowS = Number(ev.target.value); plots.follow(); };
  $("btn-download-jsonl").onclick = () => saveRecording("jsonl");
  $("btn-download-mcap").onclick = () => saveRecording("mcap");
  $("compare-close").onclick = closeCompare;
  document.addEventListener("pf-auth-needed", askToken);
  $("token-form").addEventListener("submit", () => {
    token.set($("token-input").value.trim());
    ui.tokenTried = true;
    stream.reconnectNow();
    boot();
  });
}

function askToken() {
  // Asked again after a token was given: that one was refused, and the dialog says so.
  $("token-refused").hidden = !(ui.tokenTried && token.get());
  if (!$("token-dialog").open) $("token-dialog").showModal();
}

const stream = new Stream(onMessage, (state) => {
  const pill = $("conn-pill");
  pill.dataset.state = state;
  pill.textContent = state;
  showLink(ui.link || {}); // the robot pill is only as good as the stream behind it
});

async function boot() {
  try {
    const auth = await request("GET", "/api/auth");
    if (auth.token_required && !token.get()) askToken();
  } catch (err) {
    if (err.status === 401) return; // the dialog is open; boot again after it
  }
  await refreshState();
  await simForm.load(ui.sourceKind);
  await runs.refresh();
}

takeTokenFromHash();
wire();
boot().then(() => stream.connect());
requestAnimationFrame(render);
