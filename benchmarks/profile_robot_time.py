"""Where robot time goes: every 40 ms cycle of a run, by phase and by what the robot did.

    python benchmarks/profile_robot_time.py [--gen8 12] [--gen16 0] [--seeds 1]
        [--noise default] [--examples NAME,...] [--config FILE.toml] [--arcs]

The benchmarks compare totals; this one says which manoeuvre to work on.  Each
cycle is put in one kind, from the robot's own speed and turn rate (what the
agent measured from its poses, so it is what the wheels did, not what was
asked) and from the behaviour in control:

- ``cruise``: rolling at 0.5 m/s or more, not turning (|ω| < 0.6 rad/s);
- ``straight-slow``: rolling slower, not turning: speeding up or braking;
- ``arc``: rolling (0.08 m/s or more) and turning: a corner's arc, a turn onto
  or off a diagonal, steering back onto a line;
- ``U-spin`` / ``quarter-spin`` / ``small-spin``: turning on the spot (slower
  than 0.08 m/s), by how far the spell of turning turned (over 135°, 45–135°,
  less);
- ``still``: neither rolling nor turning (looks, waits);
- a reflex or a correction by name (``AvoidCollision``, ``CorrectPosition``,
  ``Recover``, ``GiveWay``, the two Stop behaviours).

With ``--arcs`` each phase's arcs are split by their turn rate: the swing in
(before the turn rate is within 15 % of the spell's peak), held, and the swing
out, with the median speed held and the median peak turn rate.

The count ``n`` is of spells (consecutive cycles of one kind in one phase), so
``avg`` is how long one such spell lasts.  Robot time is deterministic, so the
figures do not depend on the machine.  The runs are the ones
``bench_robot_time.py`` makes (generated mazes, loop fraction cycling 0 / 0.1 /
0.2 / 0.3), in this process, one after another.
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import sys
import tomllib
from collections.abc import Iterator
from pathlib import Path

from pathfinder.agent import step as agent_step
from pathfinder.config import NoisePreset
from pathfinder.maze.files import resolve_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource

LOOP_FRACTIONS = (0.0, 0.1, 0.2, 0.3)  # as bench_robot_time.py
CYCLE_S = 0.04
BY_NAME = {
    "AvoidCollision",
    "CorrectPosition",
    "Recover",
    "GiveWay",
    "StopAtStartingPosition",
    "StopAtBeaconArea",
}

Cycle = tuple[str, str | None, float, float]  # phase, behaviour in control, speed, ω
_cycles: list[Cycle] = []


def _record() -> None:
    """Wrap the agent's step so that every cycle's phase, winner, speed and ω are kept."""
    step = agent_step.Agent.step

    def recording(self: agent_step.Agent, p):  # type: ignore[no-untyped-def]
        decision = step(self, p)
        ctx = self.ctx
        _cycles.append((ctx.phase.value, decision.snapshot.active, ctx.speed, ctx.omega))
        return decision

    agent_step.Agent.step = recording  # type: ignore[method-assign]


def kind(active: str | None, speed: float, omega: float) -> str:
    if active in BY_NAME:
        return active
    if speed < 0.03 and abs(omega) < 0.3:
        return "still"
    if speed < 0.08 and abs(omega) >= 0.3:
        return "spin"
    if abs(omega) >= 0.6:
        return "arc"
    return "cruise" if speed >= 0.5 else "straight-slow"


def runs_of_a_kind(cycles: list[Cycle]) -> Iterator[tuple[int, int, str]]:
    """(first, past the last, kind) of each run of cycles of one kind in one phase."""
    kinds = [kind(a, v, w) for _p, a, v, w in cycles]
    i = 0
    while i < len(cycles):
        j = i
        while j < len(cycles) and kinds[j] == kinds[i] and cycles[j][0] == cycles[i][0]:
            j += 1
        yield i, j, kinds[i]
        i = j


def spells(cycles: list[Cycle]) -> list[tuple[str, str, float]]:
    """(phase, kind, seconds) of each run of cycles of one kind in one phase."""
    out: list[tuple[str, str, float]] = []
    for i, j, name in runs_of_a_kind(cycles):
        if name == "spin":
            turned = sum(abs(c[3]) * CYCLE_S for c in cycles[i:j])
            name = "U-spin" if turned > 2.4 else "quarter-spin" if turned > 0.8 else "small-spin"
        out.append((cycles[i][0], name, (j - i) * CYCLE_S))
    return out


def arc_parts(cycles: list[Cycle]) -> list[tuple[str, float, float, float, float, float]]:
    """Each arc spell split by its turn rate: (phase, rising s, held s, falling s, peak ω,
    speed held).

    Held is the cycles within 15 % of the spell's peak |ω|: the arc at its own speed.
    Rising and falling are the wheels' swing into and out of the turn (the slew
    limit and the motors' lag); with the spell's speed they say which part of an
    arc's time a faster arc, a later brake or a quicker swing could take off.
    """
    out = []
    for i, j, name in runs_of_a_kind(cycles):
        if name == "arc":
            rates = [abs(c[3]) for c in cycles[i:j]]
            peak = max(rates)
            held = [k for k, w in enumerate(rates) if w >= 0.85 * peak]
            first, last = held[0], held[-1]
            speed = sum(cycles[i + k][2] for k in held) / len(held)
            out.append(
                (
                    cycles[i][0],
                    first * CYCLE_S,
                    (last - first + 1) * CYCLE_S,
                    (len(rates) - last - 1) * CYCLE_S,
                    peak,
                    speed,
                )
            )
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--gen8", type=int, default=12, help="generated 8x8 mazes (default 12)")
    p.add_argument("--gen16", type=int, default=0, help="generated 16x16 mazes (default 0)")
    p.add_argument("--examples", default="", help="built-in maze names, comma-separated")
    p.add_argument("--seeds", type=int, default=1, help="seeds 1…N per maze (default 1)")
    p.add_argument("--noise", choices=[n.value for n in NoisePreset], default="default")
    p.add_argument("--config", type=Path, help="a TOML configuration file (pathfinder run's)")
    p.add_argument(
        "--arcs", action="store_true", help="also split each phase's arcs: swing in, held, out"
    )
    args = p.parse_args()
    mazes = [
        generate_maze(size, size, seed=s, loop_fraction=LOOP_FRACTIONS[(s - 1) % 4])
        for size, count in ((8, args.gen8), (16, args.gen16))
        for s in range(1, count + 1)
    ]
    mazes += [resolve_maze(name) for name in args.examples.split(",") if name]
    base = tomllib.loads(args.config.read_text()) if args.config else {}
    config = RunConfig.model_validate(base)
    _record()
    seconds: collections.Counter[tuple[str, str]] = collections.Counter()
    count: collections.Counter[tuple[str, str]] = collections.Counter()
    total = 0.0
    arcs: list[tuple[str, float, float, float, float, float]] = []
    for maze in mazes:
        for seed in range(1, args.seeds + 1):
            _cycles.clear()
            source = SimSource(maze, seed=seed, noise=NoisePreset(args.noise))
            summary = asyncio.run(headless_run(source, config))
            total += summary["sim_time_s"]
            for phase, name, s in spells(_cycles):
                seconds[phase, name] += s
                count[phase, name] += 1
            arcs += arc_parts(_cycles)
            print(
                f"{maze.name} seed {seed}: {summary['sim_time_s']:.1f} s, {summary['outcome']}, "
                f"return {summary['return_cells']} cells, {summary['collisions']} collisions",
                file=sys.stderr,
            )
    runs = len(mazes) * args.seeds
    print(f"robot time {total:.1f} s over {runs} runs ({args.noise} noise)")
    for phase in sorted({ph for ph, _ in seconds}):
        rows = {name: s for (ph, name), s in seconds.items() if ph == phase}
        share = sum(rows.values())
        print(f"{phase:10s} {share:8.1f} s  {100 * share / total:5.1f} %")
        for name, s in sorted(rows.items(), key=lambda row: -row[1]):
            n = count[phase, name]
            print(f"  {name:22s} {s:8.1f} s  {100 * s / total:5.1f} %  n={n:<4d} avg {s / n:.2f} s")
        mine = [a for a in arcs if a[0] == phase]
        if args.arcs and mine:
            n = len(mine)
            rise, held, fall = (sum(a[k] for a in mine) / n for k in (1, 2, 3))
            peak = sorted(a[4] for a in mine)[n // 2]
            speed = sorted(a[5] for a in mine)[n // 2]
            print(
                f"    arcs: swing in {rise:.2f} s + held {held:.2f} s + swing out {fall:.2f} s "
                f"(means); held at median {speed:.2f} m/s, peak ω {peak:.2f} rad/s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
