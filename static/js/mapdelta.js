// Map messages carry a full map now and then and only the changed cells in between
// (see pathfinder/runtime/map_delta.py); this keeps the whole map from them.

// held: the last full (or merged) map message, or null. Returns the merged message, or
// null when msg is a delta that does not apply to held (a message was lost).
export function mergeMap(held, msg) {
  if (msg.full !== false) return msg;
  if (!held || held.run_id !== msg.run_id || held.version !== msg.base) return null;
  const width = held.map.width;
  const cells = held.map.cells.slice();
  if (cells.length !== width * held.map.height) return null;
  for (const c of msg.map.cells) cells[c.y * width + c.x] = c;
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

// After a lost delta: the agent's whole map from REST, under the delta's version, so the
// deltas that follow apply again (each carries its cells' complete state).
export function fromRest(map, msg, held) {
  const visited = held && held.run_id === msg.run_id ? held.visited || [] : [];
  return { ...msg, full: true, map, visited: visited.concat(msg.visited || []) };
}
