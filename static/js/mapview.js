// The live map, drawn in the browser from the JSON map (walls) and arbiter poses (robot),
// so the robot marker can move at stream rate without re-rendering the maze.
// SVG user units are cells of the map's frame (mapframe.js); world y points north, SVG y
// points down: svgX = x, svgY = top - y, top the row above the northmost cell the map can
// reach (the arena frame's height). A start-frame map draws what the arena can still cover,
// its cells at negative coordinates where they lie west or south of the start.

import { extentOf, knownOf, possibleOf, startGrid, topOf } from "./mapframe.js";

const NS = "http://www.w3.org/2000/svg";
const MARGIN = 0.35;
const ROBOT_RADIUS_M = 0.1;

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function edgeLines(top, x0, y0, cells, wanted) {
  // Each edge once: north and east of every cell, plus the south and west edge (x0, y0).
  const out = [];
  for (const c of cells) {
    const sides = ["N", "E"];
    if (c.y === y0) sides.push("S");
    if (c.x === x0) sides.push("W");
    for (const s of sides) {
      if (!wanted(c[s])) continue;
      const x = c.x, y = top - c.y; // svg coords of the cell's south-west corner
      if (s === "N") out.push([x, y - 1, x + 1, y - 1]);
      else if (s === "S") out.push([x, y, x + 1, y]);
      else if (s === "E") out.push([x + 1, y - 1, x + 1, y]);
      else out.push([x, y - 1, x, y]);
    }
  }
  return out;
}

export class MapView {
  // idPrefix keeps a second map's element ids apart from the live map's (the comparison).
  constructor(svg, idPrefix = "") {
    this.svg = svg;
    // What is drawn: the frame, the cells shown (x0, y0)…(x1, y1) and the SVG's top row.
    this.view = null;
    this.layers = {};
    for (const name of ["cells", "truth", "grid", "unknown", "walls", "doubted", "labels", "known", "routes", "trail", "path", "ghost", "robot"]) {
      this.layers[name] = el("g", { class: `m-${name}`, id: `${idPrefix}map-${name}`, "data-testid": `${idPrefix}map-${name}` }, svg);
    }
    this.robot = el("g", { id: `${idPrefix}robot`, class: "m-robot", "data-testid": `${idPrefix}robot`, visibility: "hidden" }, this.layers.robot);
    el("circle", { r: 0.22 }, this.robot);
    el("path", { d: "M 0.2 0 L -0.06 0.1 L -0.06 -0.1 Z" }, this.robot);
    this.ghost = el("g", { id: `${idPrefix}robot-truth`, class: "m-ghost", visibility: "hidden" }, this.layers.ghost);
    el("circle", { r: 0.22 }, this.ghost);
    this.truth = null;
    this.showTruth = false;
    this.idPrefix = idPrefix;
  }

  get frame() { return this.view ? this.view.frame : null; }

  setView(view) {
    const old = this.view;
    this.view = view;
    const { x0, y0, x1, y1, top } = view;
    this.svg.dataset.frame = view.frame;
    this.svg.dataset.extent = `${x0},${y0},${x1},${y1}`;
    if (old && old.x0 === x0 && old.y0 === y0 && old.x1 === x1 && old.y1 === y1 && old.top === top && old.frame === view.frame) return;
    const w = x1 - x0 + 1, h = y1 - y0 + 1;
    this.svg.setAttribute("viewBox", `${x0 - MARGIN} ${top - y1 - 1 - MARGIN} ${w + 2 * MARGIN} ${h + 2 * MARGIN}`);
    this.drawTruth();
  }

  clearLayer(name) { this.layers[name].replaceChildren(); }

  // Nothing known yet: every inner edge undefined, the outer boundary drawn as unknown too.
  // arena: the source's arena (width, height, start; frame and extent in the start frame).
  setArena(arena) {
    const start = arena.frame === "start";
    const grid = start ? startGrid(arena.extent) : { origin: [0, 0], width: arena.width, height: arena.height };
    const [ox, oy] = grid.origin;
    const cells = [];
    for (let y = oy; y < oy + grid.height; y++) {
      for (let x = ox; x < ox + grid.width; x++) cells.push({ x, y, state: "undefined", N: "undefined", E: "undefined", S: "undefined", W: "undefined" });
    }
    const map = { ...grid, frame: start ? "start" : "arena", start: start ? [0, 0] : arena.start, targets: arena.targets || [], cells };
    if (start) map.extent = arena.extent;
    this.setMap({ map, path: [], visited: [] });
    this.robot.setAttribute("visibility", "hidden");
    this.ghost.setAttribute("visibility", "hidden");
  }

  setMap(message) {
    const map = message.map;
    const frame = map.frame === "start" ? "start" : "arena";
    const [[x0, y0], [x1, y1]] = possibleOf(map, message.visited);
    const top = topOf(map);
    this.setView({ frame, x0, y0, x1, y1, top, extent: extentOf(map) });
    const shown = (c) => c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1;
    const cellsShown = frame === "start" ? map.cells.filter(shown) : map.cells;
    const visited = new Set((message.visited || []).map(([x, y]) => `${x},${y}`));
    const targets = new Set((map.targets || []).map(([x, y]) => `${x},${y}`));
    const start = map.start ? `${map.start[0]},${map.start[1]}` : null;
    this.clearLayer("cells");
    this.clearLayer("labels");
    for (const c of cellsShown) {
      const key = `${c.x},${c.y}`;
      let fill = null;
      if (key === start) fill = "#cfe3ff";
      else if (targets.has(key)) fill = "#ffd9a8";
      else if (visited.has(key)) fill = "#e3f1de";
      else if (c.state === "free") fill = "#f4f8f2";
      else if (c.state === "occupied") fill = "#d9dde3";
      if (fill) el("rect", { class: "m-cell", x: c.x, y: top - c.y - 1, width: 1, height: 1, fill, "data-cell": key }, this.layers.cells);
      if (c.blocked) {
        // an obstacle that is not a wall (another robot, a foot): routes avoid it for now
        const o = el("circle", { class: "m-obstacle", cx: c.x + 0.5, cy: top - c.y - 0.5, r: 0.3, fill: "#f29f3a", "fill-opacity": 0.8, "data-testid": "map-obstacle", "data-cell": key }, this.layers.labels);
        el("title", {}, o).textContent = `obstacle, not a wall: seen at ${c.blocked.since} s, avoided until ${c.blocked.until} s`;
      }
      if (key === start) el("text", { class: "m-label", x: c.x + 0.5, y: top - c.y - 0.5 }, this.layers.labels).textContent = "S";
      else if (targets.has(key)) el("text", { class: "m-label", x: c.x + 0.5, y: top - c.y - 0.5 }, this.layers.labels).textContent = "T";
    }
    this.drawLines("grid", edgeLines(top, x0, y0, cellsShown, () => true));
    this.drawLines("unknown", edgeLines(top, x0, y0, cellsShown, (s) => s === "undefined"));
    this.drawLines("walls", edgeLines(top, x0, y0, cellsShown, (s) => s === "occupied"));
    this.drawDoubted(cellsShown, top);
    this.drawKnown(frame, message.visited, top);
    this.svg.dataset.walls = this.layers.walls.childElementCount;
    this.svg.dataset.version = message.version ?? "";
    this.clearLayer("path");
    const path = message.path || [];
    if (path.length > 1) {
      const pts = path.map(([x, y]) => `${x + 0.5},${top - y - 0.5}`).join(" ");
      el("polyline", { id: `${this.idPrefix}map-path-line`, class: "m-path", points: pts, "data-testid": `${this.idPrefix}map-path-line` }, this.layers.path);
    }
  }

  // In the start frame, the visited cells' bounding box: what is known of where the arena is.
  drawKnown(frame, visited, top) {
    this.clearLayer("known");
    if (frame !== "start") return;
    const [[x0, y0], [x1, y1]] = knownOf(visited);
    el("rect", { id: `${this.idPrefix}map-known-extent`, x: x0, y: top - y1 - 1, width: x1 - x0 + 1, height: y1 - y0 + 1, "data-cells": `${x0},${y0},${x1},${y1}` }, this.layers.known);
  }

  // Walls read with another robot near: maybe that robot; looked at again before they
  // decide a route (the map's ``doubted`` sides). Each grid line once.
  drawDoubted(cells, top) {
    this.clearLayer("doubted");
    const seen = new Set();
    for (const c of cells) {
      for (const s of c.doubted || []) {
        const [x, y] = [c.x, top - c.y];
        const line = { N: [x, y - 1, x + 1, y - 1], S: [x, y, x + 1, y], E: [x + 1, y - 1, x + 1, y], W: [x, y - 1, x, y] }[s];
        if (!line || seen.has(line.join())) continue;
        seen.add(line.join());
        const [x1, y1, x2, y2] = line;
        const node = el("line", { x1, y1, x2, y2, "data-testid": "map-doubted-wall", "data-cell": `${c.x},${c.y}`, "data-side": s }, this.layers.doubted);
        el("title", {}, node).textContent = "a wall read with another robot near: maybe that robot, looked at again before it decides a route";
      }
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

  // The true maze is in its own cells, (0, 0) south-west; in the start frame its start is
  // the map's (0, 0), so it is drawn shifted by its start.
  drawTruth() {
    this.clearLayer("truth");
    this.layers.truth.setAttribute("data-shown", String(Boolean(this.showTruth && this.truth)));
    const view = this.view, maze = this.truth;
    if (!this.showTruth || !maze || !view) return;
    const [w, h] = view.extent;
    if (maze.width !== w || maze.height !== h) return;
    if (view.frame !== "start") {
      this.drawLines("truth", edgeLines(view.top, 0, 0, maze.cells, (s) => s === "occupied"));
      return;
    }
    const [sx, sy] = maze.start;
    const cells = maze.cells.map((c) => ({ ...c, x: c.x - sx, y: c.y - sy }));
    this.drawLines("truth", edgeLines(view.top, -sx, -sy, cells, (s) => s === "occupied"));
  }

  // The route driven: the pose trail (metres, in the map's frame) as one line.
  setTrail(points, cellM) {
    this.clearLayer("trail");
    this.layers.trail.dataset.points = String((points || []).length);
    if (!this.view || !points || points.length < 2) return;
    const top = this.view.top;
    const pts = points.map(([x, y]) => `${(x / cellM).toFixed(3)},${(top - y / cellM).toFixed(3)}`).join(" ");
    el("polyline", { class: "m-trail", points: pts, "data-testid": `${this.idPrefix}map-trail-line` }, this.layers.trail);
  }

  // Routes as cells in order (a summary's route), each a polyline through the cell centres:
  // routes [{name, cells}] (name "driven", or "a" / "b" when two runs are compared).
  setRoutes(routes) {
    this.clearLayer("routes");
    if (!this.view) return;
    const top = this.view.top;
    for (const { name, cells } of routes || []) {
      if (!cells || cells.length < 2) continue;
      const pts = cells.map(([x, y]) => `${x + 0.5},${top - y - 0.5}`).join(" ");
      el("polyline", { points: pts, "data-route": name, "data-cells": String(cells.length), "data-testid": `${this.idPrefix}map-route-${name}` }, this.layers.routes);
    }
  }

  place(node, pose, cellM) {
    const x = pose.x / cellM, y = this.view.top - pose.y / cellM;
    const deg = -pose.theta * 180 / Math.PI;
    node.setAttribute("transform", `translate(${x.toFixed(3)} ${y.toFixed(3)}) rotate(${deg.toFixed(1)})`);
    node.setAttribute("visibility", "visible");
    node.dataset.x = (pose.x / cellM).toFixed(3);
    node.dataset.y = (pose.y / cellM).toFixed(3);
    node.dataset.theta = pose.theta.toFixed(3);
  }

  setPose(pose, cellM, truePose) {
    if (!pose || !this.view) return;
    const r = ROBOT_RADIUS_M / cellM;
    this.robot.firstChild.setAttribute("r", r.toFixed(3));
    this.place(this.robot, pose, cellM);
    if (truePose && this.showTruth) this.place(this.ghost, truePose, cellM);
    else this.ghost.setAttribute("visibility", "hidden");
  }
}
