"""How fast does a replay seek?  Seek latency on a 64 x 64 run's recording, index vs none.

    python benchmarks/bench_replay.py [--minutes 10] [--size 64] [--seeks 200] [--seed 1]

Records one simulated run on a generated maze (64 x 64 by default, the largest
the runtime accepts), lockstep, for ``--minutes`` of robot time, with the
default recorder settings (what ``pathfinder serve`` writes).  Then, side by
side on the same file:

* ``no index`` (what a replay without ``recording/index.py`` would do): read
  the recording from its start up to ``t``, merging every map delta, for each
  seek (a few seeks: it is slow);
* ``index``: build the index once (``RunIndex``: the file read once, whole
  maps kept every ``KEYFRAME_EVERY`` map messages), then answer
  ``--seeks`` seeks at random robot times as ``GET /api/runs/{id}/state?t=``
  does: ``snapshot(t)`` encoded to the JSON the browser receives.

Prints the machine, the file's size and span, the index's build time, what a
full garbage collection costs while the index is held (it pauses the whole
server, the robot's loop included), and the seek latency (p50 / p99 / max) of
each; the aim is every seek ≤ 200 ms.  ``--keep DIR`` keeps the recording,
``--recording FILE`` times an existing one.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import random
import statistics
import tempfile
import time
from pathlib import Path

from bench_support import machine

from pathfinder.maze.generate import generate_maze
from pathfinder.recording.index import RunIndex
from pathfinder.recording.reader import iter_records, list_runs
from pathfinder.recording.writer import Recorder
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.encoding import encode
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.map_merge import merge_map


async def record(args: argparse.Namespace, out: Path) -> float:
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

    recorder = Recorder(hub, out, stamp="bench", header=header)
    recorder.start()
    summary = await headless_run(source, config, hub)
    await recorder.flushed()
    await recorder.aclose()
    return float(summary["sim_time_s"])


def seek_without_index(path: Path, t: float) -> int:
    """The state at ``t`` read from the file's start: the map merged, the latest of each."""
    held = None
    latest: dict[str, object] = {}
    for record in iter_records(path):
        msg = record.msg
        mt = msg.get("t")
        if isinstance(mt, int | float) and mt > t and msg.get("type") in ("sensors", "arbiter"):
            break
        if msg.get("type") == "map":
            held = merge_map(held, msg)
        else:
            latest[str(msg.get("type"))] = msg
    return len(encode({"map": held, **latest}))


def quantiles(samples: list[float]) -> tuple[float, float, float]:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]
    return statistics.median(ordered), p99, ordered[-1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="robot minutes to record")
    parser.add_argument("--size", type=int, default=64, help="maze width and height in cells")
    parser.add_argument("--maze-seed", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1, help="the simulated world's seed")
    parser.add_argument("--seeks", type=int, default=200, help="random seeks with the index")
    parser.add_argument("--slow-seeks", type=int, default=5, help="seeks without the index")
    parser.add_argument("--keep", type=Path, metavar="DIR", help="record into DIR and keep it")
    parser.add_argument(
        "--recording", type=Path, metavar="FILE", help="time this recording (no new run)"
    )
    args = parser.parse_args()
    print(machine())
    with tempfile.TemporaryDirectory() as tmp:
        if args.recording is not None:
            path = args.recording
            print(f"recording: {path} ({path.stat().st_size:,} bytes)")
        else:
            out = args.keep or Path(tmp)
            out.mkdir(parents=True, exist_ok=True)
            robot_s = asyncio.run(record(args, out))
            [info] = list_runs(out)
            path = info.path
            size = f"{args.size} x {args.size}, {robot_s:.0f} robot s, {info.size:,} bytes"
            print(f"recording: {size}")

        started = time.perf_counter()
        index = RunIndex(path)
        build_s = time.perf_counter() - started
        t0, t1 = index.span
        maps = len(index.maps.times)
        span = f"span {t0:.1f}…{t1:.1f} s"
        print(f"index: built in {build_s * 1000:.0f} ms ({maps} map messages, {span})")

        started = time.perf_counter()
        gc.collect()  # what a full collection costs the server while it holds the index
        print(
            f"a full garbage collection with the index held: "
            f"{(time.perf_counter() - started) * 1000:.0f} ms ({len(gc.get_objects()):,} objects)"
        )

        rng = random.Random(args.seed)
        times = [rng.uniform(t0, t1) for _ in range(args.seeks)]
        fast: list[float] = []
        size = 0
        for t in times:
            started = time.perf_counter()
            size = len(encode(index.snapshot(t)))
            fast.append(time.perf_counter() - started)
        slow: list[float] = []
        for t in times[: args.slow_seeks]:
            started = time.perf_counter()
            seek_without_index(path, t)
            slow.append(time.perf_counter() - started)

    print("\n| seek | seeks | p50 | p99 | max |\n| --- | ---: | ---: | ---: | ---: |")
    for name, samples in (("no index (read from the start)", slow), ("index", fast)):
        p50, p99, worst = quantiles(samples)
        print(
            f"| {name} | {len(samples)} | {p50 * 1000:.1f} ms | {p99 * 1000:.1f} ms "
            f"| {worst * 1000:.1f} ms |"
        )
    worst = max(fast)
    print(
        f"\nlast answer {size:,} bytes of JSON; every indexed seek ≤ 200 ms: "
        f"{'yes' if worst <= 0.2 else 'NO'} (worst {worst * 1000:.1f} ms)"
    )


if __name__ == "__main__":
    main()
