// The live map, drawn in the browser from the JSON map (walls) and arbiter poses (robot),
// so the robot marker can move at stream rate without re-rendering the maze.
// SVG user units are cells; world y points north, SVG y points down: svgY = height - y.

const NS = "http://www.w3.org/2000/svg";
const MARGIN = 0.35;
const ROBOT_RADIUS_M = 0.1;

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function edgeLines(width, height, cells, wanted) {
  // Each edge once: north and east of every cell, plus the south and west boundary.
  const out = [];
  for (const c of cells) {
    const sides = ["N", "E"];
    if (c.y === 0) sides.push("S");
    if (c.x === 0) sides.push("W");
    for (const s of sides) {
      if (!wanted(c[s])) continue;
      const x = c.x, y = height - c.y; // svg coords of the cell's south-west corner
      if (s === "N") out.push([x, y - 1, x + 1, y - 1]);
      else if (s === "S") out.push([x, y, x + 1, y]);
      else if (s === "E") out.push([x + 1, y - 1, x + 1, y]);
      else out.push([x, y - 1, x, y]);
    }
  }
  return out;
}

export class MapView {
  constructor(svg) {
    this.svg = svg;
    this.width = 0;
    this.height = 0;
    this.layers = {};
    for (const name of ["cells", "truth", "grid", "unknown", "walls", "labels", "path", "ghost", "robot"]) {
      this.layers[name] = el("g", { class: `m-${name}`, id: `map-${name}`, "data-testid": `map-${name}` }, svg);
    }
    this.robot = el("g", { id: "robot", class: "m-robot", "data-testid": "robot", visibility: "hidden" }, this.layers.robot);
    el("circle", { r: 0.22 }, this.robot);
    el("path", { d: "M 0.2 0 L -0.06 0.1 L -0.06 -0.1 Z" }, this.robot);
    this.ghost = el("g", { id: "robot-truth", class: "m-ghost", visibility: "hidden" }, this.layers.ghost);
    el("circle", { r: 0.22 }, this.ghost);
    this.truth = null;
    this.showTruth = false;
  }

  resize(width, height) {
    if (width === this.width && height === this.height) return;
    this.width = width;
    this.height = height;
    this.svg.setAttribute("viewBox", `${-MARGIN} ${-MARGIN} ${width + 2 * MARGIN} ${height + 2 * MARGIN}`);
    this.drawTruth();
  }

  clearLayer(name) { this.layers[name].replaceChildren(); }

  setArena(arena) {
    // Nothing known yet: every inner edge undefined, the outer boundary drawn as unknown too.
    const cells = [];
    for (let y = 0; y < arena.height; y++) {
      for (let x = 0; x < arena.width; x++) cells.push({ x, y, state: "undefined", N: "undefined", E: "undefined", S: "undefined", W: "undefined" });
    }
    this.setMap({ map: { width: arena.width, height: arena.height, start: arena.start, targets: arena.targets || [], cells }, path: [], visited: [] });
    this.robot.setAttribute("visibility", "hidden");
    this.ghost.setAttribute("visibility", "hidden");
  }

  setMap(message) {
    const map = message.map;
    this.resize(map.width, map.height);
    const H = map.height;
    const visited = new Set((message.visited || []).map(([x, y]) => `${x},${y}`));
    const targets = new Set((map.targets || []).map(([x, y]) => `${x},${y}`));
    const start = map.start ? `${map.start[0]},${map.start[1]}` : null;
    this.clearLayer("cells");
    this.clearLayer("labels");
    for (const c of map.cells) {
      const key = `${c.x},${c.y}`;
      let fill = null;
      if (key === start) fill = "#cfe3ff";
      else if (targets.has(key)) fill = "#ffd9a8";
      else if (visited.has(key)) fill = "#e3f1de";
      else if (c.state === "free") fill = "#f4f8f2";
      else if (c.state === "occupied") fill = "#d9dde3";
      if (fill) el("rect", { class: "m-cell", x: c.x, y: H - c.y - 1, width: 1, height: 1, fill, "data-cell": key }, this.layers.cells);
      if (key === start) el("text", { class: "m-label", x: c.x + 0.5, y: H - c.y - 0.5 }, this.layers.labels).textContent = "S";
      else if (targets.has(key)) el("text", { class: "m-label", x: c.x + 0.5, y: H - c.y - 0.5 }, this.layers.labels).textContent = "T";
    }
    this.drawLines("grid", edgeLines(map.width, H, map.cells, () => true));
    this.drawLines("unknown", edgeLines(map.width, H, map.cells, (s) => s === "undefined"));
    this.drawLines("walls", edgeLines(map.width, H, map.cells, (s) => s === "occupied"));
    this.svg.dataset.walls = this.layers.walls.childElementCount;
    this.svg.dataset.version = message.version ?? "";
    this.clearLayer("path");
    const path = message.path || [];
    if (path.length > 1) {
      const pts = path.map(([x, y]) => `${x + 0.5},${H - y - 0.5}`).join(" ");
      el("polyline", { id: "map-path-line", class: "m-path", points: pts, "data-testid": "map-path-line" }, this.layers.path);
    }
  }

  drawLines(layer, lines) {
    this.clearLayer(layer);
    const frag = document.createDocumentFragment();
    for (const [x1, y1, x2, y2] of lines) frag.appendChild(el("line", { x1, y1, x2, y2 }));
    this.layers[layer].appendChild(frag);
  }

  setTruth(maze) { this.truth = maze; this.drawTruth(); }

  setShowTruth(show) { this.showTruth = show; this.drawTruth(); }

  drawTruth() {
    this.clearLayer("truth");
    this.layers.truth.setAttribute("data-shown", String(Boolean(this.showTruth && this.truth)));
    if (!this.showTruth || !this.truth || this.truth.width !== this.width || this.truth.height !== this.height) return;
    this.drawLines("truth", edgeLines(this.truth.width, this.truth.height, this.truth.cells, (s) => s === "occupied"));
  }

  place(node, pose, cellM) {
    const x = pose.x / cellM, y = this.height - pose.y / cellM;
    const deg = -pose.theta * 180 / Math.PI;
    node.setAttribute("transform", `translate(${x.toFixed(3)} ${y.toFixed(3)}) rotate(${deg.toFixed(1)})`);
    node.setAttribute("visibility", "visible");
    node.dataset.x = (pose.x / cellM).toFixed(3);
    node.dataset.y = (pose.y / cellM).toFixed(3);
    node.dataset.theta = pose.theta.toFixed(3);
  }

  setPose(pose, cellM, truePose) {
    if (!pose || !this.width) return;
    const r = ROBOT_RADIUS_M / cellM;
    this.robot.firstChild.setAttribute("r", r.toFixed(3));
    this.place(this.robot, pose, cellM);
    if (truePose && this.showTruth) this.place(this.ghost, truePose, cellM);
    else this.ghost.setAttribute("visibility", "hidden");
  }
}
