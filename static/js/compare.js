// Two recorded runs side by side: both routes on one map, and their summary figures with
// the difference (B − A). Each run's figures come from its recording's `summary`; a run
// recorded before runs ended with one shows only its route (from its pose trail).

import { request } from "./api.js";
import { MapView } from "./mapview.js";
import { FIGURES, outcomeText } from "./summary.js";

const $ = (id) => document.getElementById(id);
let view = null;

async function load(id) {
  const ref = encodeURIComponent(id);
  const [timeline, end] = await Promise.all([
    request("GET", `/api/runs/${ref}/timeline`), request("GET", `/api/runs/${ref}/state`),
  ]);
  return { id, timeline, end, summary: timeline.summary || null };
}

// The route as cells in order: the summary's, else the cells the pose trail passed through.
function routeOf(run) {
  if (run.summary && Array.isArray(run.summary.route)) return run.summary.route;
  const cellM = run.timeline.cell_m || 0.45;
  const cells = [];
  for (const [x, y] of (run.end.replay && run.end.replay.trail) || []) {
    const c = [Math.floor(x / cellM), Math.floor(y / cellM)];
    const last = cells[cells.length - 1];
    if (!last || last[0] !== c[0] || last[1] !== c[1]) cells.push(c);
  }
  return cells;
}

function row(table, key, label, a, b, delta, better) {
  const tr = document.createElement("tr");
  const th = document.createElement("th");
  th.textContent = label;
  tr.appendChild(th);
  for (const [text, suffix] of [[a, "a"], [b, "b"], [delta, "delta"]]) {
    const td = document.createElement("td");
    td.textContent = text;
    td.setAttribute("data-testid", `compare-${key}-${suffix}`);
    if (suffix === "delta" && better) td.dataset.better = better;
    tr.appendChild(td);
  }
  table.appendChild(tr);
}

function fmtDelta(a, b, format) {
  if (typeof a !== "number" || typeof b !== "number") return "—";
  const d = b - a;
  const text = format(Math.abs(d));
  return d === 0 || text === format(0) ? "0" : `${d > 0 ? "+" : "−"}${text}`; // "0": below the shown digits
}

export async function compareRuns(idA, idB) {
  const [a, b] = await Promise.all([load(idA), load(idB)]);
  const card = $("compare");
  card.hidden = false;
  const maze = (r) => (r.timeline.source && r.timeline.source.maze) || "?";
  const same = maze(a) === maze(b);
  $("compare-title").textContent = `A ${idA} (${maze(a)}) vs B ${idB} (${maze(b)})${same ? "" : " — different mazes: B's route drawn on A's map"}`;
  if (!view) view = new MapView($("compare-svg"), "cmp-");
  const map = a.end.replay && a.end.replay.map;
  if (map) view.setMap(map);
  if (a.timeline.truth) { view.setTruth(a.timeline.truth); view.setShowTruth(true); }
  view.setRoutes([{ name: "a", cells: routeOf(a) }, { name: "b", cells: routeOf(b) }]);
  const table = $("compare-table");
  table.replaceChildren();
  const head = document.createElement("tr");
  for (const text of ["", "A", "B", "B − A"]) { const th = document.createElement("th"); th.textContent = text; head.appendChild(th); }
  table.appendChild(head);
  const sa = a.summary || {}, sb = b.summary || {};
  row(table, "outcome", "outcome", outcomeText(sa.outcome), outcomeText(sb.outcome), "", null);
  row(table, "route", "route cells", String(routeOf(a).length), String(routeOf(b).length),
    fmtDelta(routeOf(a).length, routeOf(b).length, String), null);
  for (const [key, label, get, format, lowerBetter] of FIGURES) {
    const va = a.summary ? get(sa) : null, vb = b.summary ? get(sb) : null;
    const numeric = typeof va === "number" && typeof vb === "number";
    let better = null;
    if (numeric && lowerBetter && va !== vb) better = vb < va ? "b" : "a"; // which run did better
    row(table, key, label, format(va), format(vb), numeric ? fmtDelta(va, vb, format) : (va === vb ? "" : "differs"), better);
  }
  card.scrollIntoView({ block: "nearest" });
}

export function closeCompare() { $("compare").hidden = true; }
