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
    this.form = $("sim-form");
    this.form.addEventListener("submit", (ev) => { ev.preventDefault(); this.apply(); });
    $("sim-upload").addEventListener("change", () => this.upload());
  }

  error(text) { $("sim-error").textContent = text || ""; }

  async load() {
    try {
      const sim = await request("GET", "/api/sim");
      this.available = true;
      this.fill(sim);
      return sim;
    } catch (err) {
      this.available = false;
      this.form.hidden = true; // a real robot: nothing to set up
      $("sim-lock").hidden = false;
      $("sim-lock").textContent = "real robot: no simulation";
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
    this.setEditable(sim.editable);
  }

  setEditable(editable) {
    if (!this.available) return;
    for (const node of this.form.elements) node.disabled = !editable;
    $("sim-lock").hidden = editable;
  }

  async apply() {
    this.error("");
    const body = {
      maze: $("sim-maze").value,
      seed: Number.parseInt($("sim-seed").value, 10),
      noise: $("sim-noise").value,
      frame: $("sim-frame").value,
      speed: Number.parseFloat($("sim-speed").value),
    };
    if (!Number.isFinite(body.seed) || !Number.isFinite(body.speed)) {
      this.error("seed and speed must be numbers");
      return;
    }
    try {
      const sim = await request("PUT", "/api/sim", body);
      this.fill(sim);
      this.onApplied(sim);
    } catch (err) {
      this.error(err.message);
    }
  }

  async upload() {
    this.error("");
    const file = $("sim-upload").files[0];
    if (!file) return;
    const text = await file.text();
    const isXml = /\.xml$/i.test(file.name) || text.trimStart().startsWith("<");
    const gridFile = $("sim-grid").files[0];
    const body = { name: safeName(file.name), format: isXml ? "xml" : "text", text };
    if (isXml && gridFile) body.grid = await gridFile.text();
    try {
      const info = await request("POST", "/api/mazes", body);
      const sim = await request("GET", "/api/sim");
      this.fill(sim);
      $("sim-maze").value = info.name;
      this.error("");
    } catch (err) {
      this.error(err.message);
    } finally {
      $("sim-upload").value = "";
    }
  }
}
