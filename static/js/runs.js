// The Runs panel: every recording, newest first (GET /api/runs), with what each run did,
// and buttons to open one in replay, download it, or tick two to compare.

import { download, request } from "./api.js";
import { outcomeText } from "./summary.js";

const $ = (id) => document.getElementById(id);

function cell(text, cls) {
  const td = document.createElement("td");
  td.textContent = text;
  if (cls) td.className = cls;
  return td;
}

function when(ns) {
  if (typeof ns !== "number") return "—";
  const d = new Date(ns / 1e6);
  return `${d.toLocaleDateString()} ${d.toLocaleTimeString()}`;
}

const dash = (v) => (v === null || v === undefined ? "—" : String(v));

export class RunsPanel {
  // onOpen(id): replay a run; onCompare(idA, idB): compare two; onError(text): say why not.
  constructor({ onOpen, onCompare, onError }) {
    this.onOpen = onOpen;
    this.onCompare = onCompare;
    this.onError = onError;
    this.picked = [];
    this.runs = [];
    this.openId = null;
    $("runs-refresh").onclick = () => this.refresh();
    $("runs-compare").onclick = () => {
      if (this.picked.length === 2) this.onCompare(this.picked[0], this.picked[1]);
    };
  }

  async refresh() {
    try {
      this.runs = await request("GET", "/api/runs");
    } catch (err) {
      this.onError(`runs: ${err.message}`);
      return;
    }
    this.picked = this.picked.filter((id) => this.runs.some((r) => r.id === id));
    this.draw();
  }

  setOpen(id) { this.openId = id; this.draw(); }

  draw() {
    const body = $("runs-body");
    body.replaceChildren(...this.runs.map((run) => this.row(run)));
    $("runs-note").textContent = this.runs.length ? `${this.runs.length} recorded` : "no runs recorded yet";
    $("runs-compare").disabled = this.picked.length !== 2;
  }

  row(run) {
    const tr = document.createElement("tr");
    tr.dataset.run = run.id;
    tr.dataset.active = String(Boolean(run.active));
    tr.dataset.open = String(run.id === this.openId);
    tr.setAttribute("data-testid", `run-row-${run.id}`);
    const pick = document.createElement("input");
    pick.type = "checkbox";
    pick.title = "tick two runs to compare them";
    pick.checked = this.picked.includes(run.id);
    pick.setAttribute("data-testid", `run-pick-${run.id}`);
    pick.onchange = () => {
      this.picked = this.picked.filter((id) => id !== run.id);
      if (pick.checked) this.picked.push(run.id);
      while (this.picked.length > 2) this.picked.shift();
      this.draw();
    };
    const pickCell = document.createElement("td");
    pickCell.appendChild(pick);
    const robotS = typeof run.robot_time_s === "number" ? run.robot_time_s.toFixed(1) : "—";
    const source = [run.source, run.profile].filter(Boolean).join(" · ") || "—";
    const seed = run.seed === null || run.seed === undefined ? "—" : `${run.seed} · ${dash(run.noise)}`;
    const outcome = run.outcome ? outcomeText(run.outcome) : (run.active ? "running…" : "—");
    const actions = document.createElement("td");
    actions.className = "actions";
    const button = (label, title, onclick, testid) => {
      const b = document.createElement("button");
      b.className = "btn small";
      b.textContent = label;
      b.title = title;
      b.onclick = onclick;
      b.setAttribute("data-testid", testid);
      actions.appendChild(b);
    };
    button("Open", "replay this run in the page", () => this.onOpen(run.id), `run-open-${run.id}`);
    for (const format of ["jsonl", "mcap"]) {
      button(format.toUpperCase(), `download as ${format}`, () => this.save(run.id, format), `run-${format}-${run.id}`);
    }
    tr.append(pickCell, cell(when(run.started_ns)), cell(dash(run.run_id), "num"), cell(dash(run.maze)),
      cell(seed), cell(source), cell(outcome, "outcome"), cell(robotS, "num"),
      cell(`${dash(run.return_cells)} / ${dash(run.shortest_return_cells)}`, "num"), cell(dash(run.collisions), "num"), actions);
    return tr;
  }

  async save(id, format) {
    try { await download(`/api/runs/${encodeURIComponent(id)}?format=${format}`, `${id}.${format}`); } catch (err) {
      this.onError(`download: ${err.message}`);
    }
  }
}
