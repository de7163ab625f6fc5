"""How big is a recording?  Bytes per robot minute per message type, old settings beside new.

    python benchmarks/bench_recording.py [--minutes 3] [--size 64] [--maze-seed 3] [--seed 1]

One simulated run on a generated maze (64 x 64 by default, the largest the
runtime accepts), lockstep, for ``--minutes`` of robot time.  Two recorders
(four, in fact) subscribe to the same telemetry hub, so they see exactly the
same messages:

* ``before``: every message at full precision in plain JSON Lines (what every
  recording was before: ``compress = false``, ``cycle_streams_hz = null``,
  ``float_digits = null``);
* ``after``: the default ``RecordingConfig`` (gzip'd record by record, the
  per-cycle streams sampled at ``cycle_streams_hz`` with every decision kept,
  their floats rounded);
* and, to show what each half buys alone, ``gzip only`` (every message, exact,
  compressed) and ``thin only`` (sampled and rounded, not compressed).

Both files get the header ``pathfinder serve`` writes (source, cell size, the
true maze).  Per message type the bytes each recorder wrote to its file (for
gzip: the compressed bytes each record's write produced, flush included) are
divided by the robot minutes recorded; the file sizes are printed too, and the
``after`` file is read back to show that it holds the whole map.  Sizes do not
depend on the machine (robot time is deterministic); it is printed as usual.
"""

from __future__ import annotations

import argparse
import asyncio
import tempfile
import time
from pathlib import Path

from bench_support import machine

from pathfinder.maze.generate import generate_maze
from pathfinder.recording.config import RecordingConfig
from pathfinder.recording.reader import list_runs, read_recording
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.map_delta import merge_map
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub

BEFORE = RecordingConfig(compress=False, cycle_streams_hz=None, float_digits=None)
AFTER = RecordingConfig()
VARIANTS = {
    "before": BEFORE,
    "gzip only": BEFORE.model_copy(update={"compress": True}),
    "thin only": AFTER.model_copy(update={"compress": False}),
    "after": AFTER,
}
"""The two middle columns show what each half of the change buys on its own."""


async def record(args: argparse.Namespace, out: Path) -> tuple[dict[str, Recorder], float, float]:
    maze = generate_maze(args.size, args.size, seed=args.maze_seed, loop_fraction=0.1, name="bench")
    source = SimSource(maze, seed=args.seed, mode="lockstep")
    config = RunConfig()
    runtime = config.runtime.model_copy(update={"max_sim_time_s": args.minutes * 60.0})
    config = config.model_copy(update={"runtime": runtime})
    hub = TelemetryHub()

    def header() -> dict[str, object]:  # as WebContext.recording_header
        return {
            "source": source.describe(),
            "cell_m": source.arena.geometry.cell_m,
            "truth": source.truth.to_json(),
        }

    recorders = {
        name: Recorder(
            hub,
            out / name,
            stamp="bench",
            config=settings.model_copy(update={"buffer": 10**7}),
            header=header,
        )
        for name, settings in VARIANTS.items()
    }
    for rec in recorders.values():
        _time_writes(rec)
        rec.start()
    started = time.perf_counter()
    summary = await headless_run(source, config, hub)
    for rec in recorders.values():
        await rec.flushed()
        await rec.aclose()
    return recorders, float(summary["sim_time_s"]) / 60.0, time.perf_counter() - started


WRITE_S: dict[int, list[float]] = {}
"""Per recorder: the seconds each message's write took (thinning, encoding, compressing,
the OS write) -- time the event loop spends on the recording."""


def _time_writes(rec: Recorder) -> None:
    write = rec._write
    spent = WRITE_S.setdefault(id(rec), [])

    def timed(message: dict[str, object]) -> None:
        start = time.perf_counter()
        write(message)
        spent.append(time.perf_counter() - start)

    rec._write = timed  # type: ignore[method-assign]


def report(recorders: dict[str, Recorder], minutes: float, wall_s: float, size: int) -> None:
    before, after = recorders["before"], recorders["after"]
    kinds = sorted(
        set(before.bytes_by_type) | set(after.bytes_by_type),
        key=lambda k: -before.bytes_by_type[k],
    )
    print(f"machine: {machine()}")
    print(
        f"{size}x{size} maze, {minutes:.2f} robot minutes recorded "
        f"({wall_s:.1f} s wall, all recorders on one hub)"
    )
    print(
        f"after = cycle_streams_hz {AFTER.cycle_streams_hz}, float_digits {AFTER.float_digits}, "
        f"compress {AFTER.compress} (level {AFTER.compress_level})"
    )
    print()
    names = list(VARIANTS)
    print("bytes per robot minute")
    print(f"{'type':<10}" + "".join(f"{n:>12}" for n in names) + f"{'before/after':>14}")
    for kind in kinds:
        row = [recorders[n].bytes_by_type[kind] / minutes for n in names]
        ratio = f"{row[0] / row[-1]:13.1f}x" if row[-1] else f"{'-':>14}"
        print(f"{kind:<10}" + "".join(f"{v:>12,.0f}" for v in row) + ratio)
    files = {name: list_runs(rec.runs_dir)[0] for name, rec in recorders.items()}
    totals = [files[n].size / minutes for n in names]
    print(
        f"{'file':<10}"
        + "".join(f"{v:>12,.0f}" for v in totals)
        + f"{totals[0] / totals[-1]:13.1f}x"
    )
    a_total = totals[-1]
    print()
    spent = {n: WRITE_S[id(recorders[n])] for n in names}
    print(
        "event-loop time writing, ms per robot minute: "
        + ", ".join(f"{n} {sum(v) * 1e3 / minutes:.0f}" for n, v in spent.items())
    )
    print(
        "slowest single write, ms: "
        + ", ".join(f"{n} {max(v) * 1e3:.1f}" for n, v in spent.items())
    )
    print(
        f"records written: before {before.records:,}, after {after.records:,} "
        f"({after.left_out:,} per-cycle messages thinned out)"
    )
    held = None
    recording = read_recording(files["after"].path)
    for r in recording.records:
        if r.msg.get("type") == "map":
            held = merge_map(held, r.msg)
    cells = len(held["map"]["cells"]) if held else 0
    print(
        f"after file reads back: {len(recording.records):,} records, "
        f"{len(recording.warnings)} warnings, merged map of {cells} cells"
    )
    print(f"after: {a_total / 1e6:.3f} MB per robot minute ({files['after'].path.name})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=3.0, help="robot minutes to record")
    parser.add_argument("--size", type=int, default=64, help="maze width and height in cells")
    parser.add_argument("--maze-seed", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1, help="the simulated world's seed")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-recording-") as tmp:
        recorders, minutes, wall_s = asyncio.run(record(args, Path(tmp)))
        report(recorders, minutes, wall_s, args.size)


if __name__ == "__main__":
    main()
