// How a run went: the `summary` message a run ends with, shown at the top of the page,
// and the figures a comparison of two runs sets side by side.

const $ = (id) => document.getElementById(id);

const OUTCOMES = {
  home: "home", timeout: "timed out", target_not_found: "target not found",
  stopped: "stopped", estopped: "emergency stop", error: "error",
};

export function outcomeText(outcome) { return OUTCOMES[outcome] || outcome || "—"; }

function secs(v) { return typeof v === "number" && Number.isFinite(v) ? `${v.toFixed(1)} s` : "—"; }
function count(v) { return typeof v === "number" && Number.isFinite(v) ? String(v) : "—"; }
const phase = (key) => (s) => (s.phase_times || {})[key];

// The figures of a run, in display order: [key, label, value of a summary, format, lower is better].
export const FIGURES = [
  ["sim_time_s", "robot time", (s) => s.sim_time_s, secs, true],
  ["to_target_s", "to target", phase("to_target_s"), secs, true],
  ["proving_s", "proving", phase("proving_s"), secs, true],
  ["return_s", "return", phase("return_s"), secs, true],
  ["explore_cells", "explore cells", (s) => s.explore_cells, count, true],
  ["prove_cells", "prove cells", (s) => s.prove_cells, count, true],
  ["return_cells", "return cells", (s) => s.return_cells, count, true],
  ["shortest_return_cells", "true shortest", (s) => s.shortest_return_cells, count, null],
  ["collisions", "collisions", (s) => s.collisions, count, true],
  ["recoveries", "recoveries", (s) => s.recoveries, count, true],
  ["proof", "proof", (s) => s.proof, (v) => v || "—", null],
];

function figure(dl, key, label, text, state) {
  const div = document.createElement("div");
  const dt = document.createElement("dt"), dd = document.createElement("dd");
  dt.textContent = label;
  dd.textContent = text;
  dd.dataset.testid = `result-${key}`;
  if (state) dd.dataset.state = state;
  div.append(dt, dd);
  dl.appendChild(div);
}

// The summary of the run at the top of the page; null hides it.
export function showResult(msg) {
  const box = $("result");
  box.hidden = !msg;
  if (!msg) return;
  const out = $("result-outcome");
  out.textContent = outcomeText(msg.outcome) + (msg.error ? `: ${msg.error}` : "");
  out.dataset.outcome = msg.outcome || "";
  const dl = $("result-figures");
  dl.replaceChildren();
  const shortest = msg.shortest_return_cells;
  for (const [key, label, get, format] of FIGURES) {
    if (key === "shortest_return_cells" && (shortest === null || shortest === undefined)) continue;
    let state = "";
    if (key === "return_cells" && typeof shortest === "number" && msg.returned_home) {
      state = msg.return_cells === shortest ? "best" : "over"; // the true shortest way home, or not
    }
    figure(dl, key, label, format(get(msg)), state);
  }
  const cr = msg.ciberrato;
  if (cr) {
    figure(dl, "score", "CiberRato score", count(cr.score));
    const leds = cr.leds || {};
    const on = ["visiting", "returning", "end"].filter((k) => leds[k]);
    figure(dl, "leds", "LEDs", on.length ? on.join(" · ") : "none");
  }
}
