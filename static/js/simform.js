// The simulation setup form: GET/PUT /api/sim and maze uploads (POST /api/mazes).

import { request } from "./api.js";

const $ = (id) => document.getElementById(id);

function safeName(fileName) {
  const stem = fileName.replace(/\.[^.]*$/, "").replace(/[^A-Za-z0-9_.-]+/g, "-").replace(/^[^A-Za-z0-9]+/, "");
  return (stem || "maze").slice(0, 64);
}

export class SimForm {
  constructor(onApplied) {
    this.onApplied = onApplied;
    this.available = false;
    this.dirty = false; // edited since the last fill: Start applies first
    this.lab = null; // the last lab XML uploaded, so a grid chosen after it still applies
    this.form = $("sim-form");
    this.form.addEventListener("submit", (ev) => { ev.preventDefault(); this.apply(); });
    for (const id of ["sim-maze", "sim-seed", "sim-noise", "sim-speed", "sim-frame"]) {
      $(id).addEventListener("input", () => this.edited());
      $(id).addEventListener("change", () => this.edited());
    }
    $("sim-upload").addEventListener("change", () => this.upload());
    $("sim-grid").addEventListener("change", () => this.gridChosen());
  }

  error(text) { $("sim-error").textContent = text || ""; }

  status(text, state = "") {
    const node = $("sim-status");
    node.textContent = text || "";
    node.dataset.state = state;
  }

  edited() {
    if (!this.available) return;
    this.dirty = true;
    this.status("edited: Apply (or Start) to use it", "pending");
  }

  async load(kind) {
    try {
      const sim = await request("GET", "/api/sim");
      this.available = true;
      this.form.hidden = false;
      this.fill(sim);
      return sim;
    } catch (err) {
      this.available = false;
      this.form.hidden = true; // not our simulator: nothing here to set up
      $("sim-lock").hidden = false;
      $("sim-lock").textContent = kind === "ciberrato"
        ? "CiberRato: the simulator's lab and start, set where it runs"
        : kind === "serial" ? "real robot: nothing to simulate" : "no simulation to set up";
      return null;
    }
  }

  fill(sim) {
    const select = $("sim-maze");
    select.replaceChildren(...sim.mazes.map((m) => {
      const opt = document.createElement("option");
      opt.value = m.name;
      opt.textContent = `${m.name} (${m.width}×${m.height}${m.builtin ? "" : ", uploaded"})`;
      return opt;
    }));
    select.value = sim.maze;
    $("sim-seed").value = sim.seed;
    $("sim-noise").value = sim.noise;
    $("sim-frame").value = sim.frame;
    $("sim-speed").value = sim.speed;
    $("sim-speed").min = sim.speed_range[0];
    $("sim-speed").max = sim.speed_range[1];
    this.dirty = false;
    this.setEditable(sim.editable);
  }

  setEditable(editable) {
    if (!this.available) return;
    for (const node of this.form.elements) node.disabled = !editable;
    $("sim-lock").hidden = editable;
  }

  // True once the server took the setup; false (and the form says why) otherwise.
  async apply() {
    this.error("");
    const seedText = $("sim-seed").value.trim(), speedText = $("sim-speed").value.trim();
    const body = {
      maze: $("sim-maze").value,
      seed: Number(seedText),
      noise: $("sim-noise").value,
      frame: $("sim-frame").value,
      speed: Number(speedText),
    };
    if (!seedText || !Number.isInteger(body.seed) || body.seed < 0) {
      this.error(`seed must be a whole number ≥ 0, not ${seedText || "empty"}`);
      return false;
    }
    if (!speedText || !Number.isFinite(body.speed)) {
      this.error(`speed must be a number, not ${speedText || "empty"}`);
      return false;
    }
    try {
      const sim = await request("PUT", "/api/sim", body);
      this.fill(sim);
      this.status(`applied: ${sim.maze}, seed ${sim.seed}, noise ${sim.noise}, ×${sim.speed}, ${sim.frame} frame`);
      this.onApplied(sim);
      return true;
    } catch (err) {
      this.error(err.message);
      return false;
    }
  }

  // A grid chosen after its lab: upload the lab again, with the grid this time.
  async gridChosen() {
    if (!this.lab || !$("sim-grid").files[0]) return;
    await this.send(this.lab.name, this.lab.text);
  }

  async upload() {
    this.error("");
    const file = $("sim-upload").files[0];
    if (!file) return;
    const text = await file.text();
    $("sim-upload").value = "";
    await this.send(file.name, text);
  }

  async send(fileName, text) {
    this.error("");
    const isXml = /\.xml$/i.test(fileName) || text.trimStart().startsWith("<");
    this.lab = isXml ? { name: fileName, text } : null;
    const gridFile = $("sim-grid").files[0];
    const body = { name: safeName(fileName), format: isXml ? "xml" : "text", text };
    if (isXml && gridFile) body.grid = await gridFile.text();
    try {
      const info = await request("POST", "/api/mazes", body);
      const sim = await request("GET", "/api/sim");
      this.fill(sim);
      $("sim-maze").value = info.name;
      this.edited(); // the uploaded maze is chosen, not yet applied
      this.status(`uploaded ${info.name}${body.grid ? " with its grid" : ""}: Apply (or Start) to use it`, "pending");
    } catch (err) {
      this.error(err.message);
    }
  }
}
