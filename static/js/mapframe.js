// A map's frame (docs/agent.md, "Two frames"). Cells are in frame coordinates and a map
// lists its grid row by row from `origin`, its south-west cell: (0, 0) in the arena frame;
// in the start frame the start is (0, 0), the live grid is the (2W-1) x (2H-1) cells of
// every placement of the W x H arena around it, origin (1-W, 1-H), and the REST map
// (GridMap.to_json) lists only the known extent, with `extent` and `possible`.

export function originOf(map) { return map.origin || [0, 0]; }

// The real arena's W x H, whichever the frame.
export function extentOf(map) {
  if (map.frame !== "start") return [map.width, map.height];
  if (map.extent) return map.extent;
  return [(map.width + 1) / 2, (map.height + 1) / 2];
}

// The row above the northmost the map can reach: SVG y counts down from it (svgY = top - y),
// so a start-frame drawing keeps its place while what the arena can cover narrows.
// The arena frame's is its height, as it always was.
export function topOf(map) {
  return map.frame === "start" ? extentOf(map)[1] : originOf(map)[1] + map.height;
}

// The start frame's whole grid, as the live map messages list it.
export function startGrid([w, h]) {
  return { origin: [1 - w, 1 - h], width: 2 * w - 1, height: 2 * h - 1 };
}

// South-west and north-east cells of what the arena can still cover: the whole grid in the
// arena frame. In the start frame every visited cell rules placements out, as GridMap._pin
// does: replayed in visiting order, a visit to a cell already ruled out pins nothing. A map
// that says `possible` (from REST) narrows it further.
export function possibleOf(map, visited) {
  const [ox, oy] = originOf(map);
  if (map.frame !== "start") return [[ox, oy], [ox + map.width - 1, oy + map.height - 1]];
  const [w, h] = extentOf(map);
  let [x0, y0, x1, y1] = [1 - w, 1 - h, w - 1, h - 1];
  if (map.possible) {
    const [[px0, py0], [px1, py1]] = map.possible;
    [x0, y0, x1, y1] = [Math.max(x0, px0), Math.max(y0, py0), Math.min(x1, px1), Math.min(y1, py1)];
  }
  let [sx0, sy0, sx1, sy1] = [0, 0, 0, 0]; // the start is visited first
  for (const [x, y] of visited || []) {
    if (x < x0 || x > x1 || y < y0 || y > y1) continue;
    [sx0, sy0, sx1, sy1] = [Math.min(sx0, x), Math.min(sy0, y), Math.max(sx1, x), Math.max(sy1, y)];
    [x0, y0, x1, y1] = [Math.max(x0, sx1 - w + 1), Math.max(y0, sy1 - h + 1), Math.min(x1, sx0 + w - 1), Math.min(y1, sy0 + h - 1)];
  }
  return [[x0, y0], [x1, y1]];
}

// South-west and north-east cells of the visited cells' bounding box (the start's included).
export function knownOf(visited) {
  let [x0, y0, x1, y1] = [0, 0, 0, 0];
  for (const [x, y] of visited || []) {
    [x0, y0, x1, y1] = [Math.min(x0, x), Math.min(y0, y), Math.max(x1, x), Math.max(y1, y)];
  }
  return [[x0, y0], [x1, y1]];
}
