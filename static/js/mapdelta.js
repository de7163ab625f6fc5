// Map messages carry a full map now and then and only the changed cells in between
// (see pathfinder/runtime/map_delta.py); this keeps the whole map from them.
// A full message lists width x height cells row by row from `origin`, its south-west
// cell in the map's frame (see mapframe.js), so a cell (x, y) is at
// (y - origin.y) * width + (x - origin.x).

import { originOf, possibleOf, startGrid } from "./mapframe.js";

// held: the last full (or merged) map message, or null. Returns the merged message, or
// null when msg is a delta that does not apply to held (a message was lost).
export function mergeMap(held, msg) {
  if (msg.full !== false) return msg;
  if (!held || held.run_id !== msg.run_id || held.version !== msg.base) return null;
  const { width, height } = held.map;
  const [ox, oy] = originOf(held.map);
  const cells = held.map.cells.slice();
  if (cells.length !== width * height) return null;
  for (const c of msg.map.cells) {
    const x = c.x - ox, y = c.y - oy;
    if (x < 0 || x >= width || y < 0 || y >= height) return null; // not this map's grid
    cells[y * width + x] = c;
  }
  return {
    ...held,
    t: msg.t,
    version: msg.version,
    map: { ...held.map, targets: msg.map.targets, cells },
    path: msg.path,
    visited: (held.visited || []).concat(msg.visited || []),
    phase: msg.phase,
    full: true,
  };
}

const U = "undefined", O = "occupied";

// A start-frame REST map lists only the known extent; the deltas that follow may change
// any cell of the whole grid, so it is laid into that grid (msg's, the live one). The cells
// outside the known extent are unknown, their sides too but for the lines the arena cannot
// reach past (the possible extent's and the grid's edges, walls as in the agent's map).
// Sightings out there come back with their cell's next delta or the next full map.
function onWholeGrid(map, msg) {
  const grid = msg.map && msg.map.frame === "start" ? msg.map : { ...map, ...startGrid(map.extent) };
  const [gx, gy] = originOf(grid);
  const [rx, ry] = originOf(map);
  const [[px0, py0], [px1, py1]] = possibleOf(map, []);
  const cells = [];
  for (let j = 0; j < grid.height; j++) {
    for (let i = 0; i < grid.width; i++) {
      const x = gx + i, y = gy + j;
      const k = (y - ry) * map.width + (x - rx);
      if (x >= rx && x < rx + map.width && y >= ry && y < ry + map.height) { cells.push(map.cells[k]); continue; }
      const inX = x >= px0 && x <= px1, inY = y >= py0 && y <= py1;
      const side = (sealed, gridEdge) => (sealed || gridEdge ? O : U);
      cells.push({
        x, y, state: U,
        N: side(inX && (y === py1 || y === py0 - 1), y === gy + grid.height - 1),
        E: side(inY && (x === px1 || x === px0 - 1), x === gx + grid.width - 1),
        S: side(inX && (y === py0 || y === py1 + 1), y === gy),
        W: side(inY && (x === px0 || x === px1 + 1), x === gx),
      });
    }
  }
  return { ...map, origin: [gx, gy], width: grid.width, height: grid.height, cells };
}

// After a lost delta: the agent's whole map from REST, under the delta's version, so the
// deltas that follow apply again (each carries its cells' complete state).
export function fromRest(map, msg, held) {
  const visited = held && held.run_id === msg.run_id ? held.visited || [] : [];
  const whole = map.frame === "start" ? onWholeGrid(map, msg) : map;
  return { ...msg, full: true, map: whole, visited: visited.concat(msg.visited || []) };
}
