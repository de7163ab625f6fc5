"""How long the CiberRato client holds a cycle: Measures arriving to its Actions leaving.

Run: ``python benchmarks/bench_ciberrato.py [--cycles N] [--maze LAB --grid GRID]``.

The agent here answers at once with fixed powers, so the figures are the
transport's own cost (receive, parse, hand over, encode, send).  Side by side:

* emulator in process, lockstep: the emulator shares the client's event loop;
* emulator in a child process, lockstep: the loop serves only the client, as
  against a real simulator;
* the real simulator, when ``CIBERRATO_SIMULATOR`` names its binary (with
  ``CIBERRATO_LAB``/``CIBERRATO_GRID``/``CIBERRATO_PARAM``, else the PathFinder
  default lab next to it); it paces the cycles itself (CycleTime).

The issue's target is p99 ≤ 5 ms.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import re
import signal
import socket
import statistics
import subprocess
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from bench_support import machine

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.emulator import Emulator
from pathfinder.ciberrato.protocol import Actions
from pathfinder.maze.files import resolve_maze

TARGET_P99_MS = 5.0
BUILTIN_LAB = "lab-8x8.xml"
"""The emulator's lab when none is given: the built-in copy, with its grid."""


def percentile(samples: list[float], p: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, round(p / 100 * (len(ordered) - 1)))]


async def measure(port: int, cycles: int) -> tuple[list[float], float]:
    latencies: list[float] = []
    client = CiberRatoClient(
        ClientConfig(port=port, start_sim=True, register_timeout_s=15.0),
        latency_sink=lambda ns: latencies.append(ns / 1e6),
    )
    await client.open()
    await client.wait_for_start()
    latencies.clear()
    loop = asyncio.get_running_loop()
    began = loop.time()
    await client.run(lambda m: Actions(0.05, 0.05), until=lambda m: len(latencies) >= cycles)
    elapsed = loop.time() - began
    client.close()
    return latencies, cycles / elapsed


@asynccontextmanager
async def in_process(maze_arg: str | None, grid_arg: str | None) -> AsyncIterator[int]:
    maze = resolve_maze(maze_arg or BUILTIN_LAB, grid_arg)
    emu = Emulator(maze, EmulatorConfig(port=0, lockstep=True))
    await emu.open()
    task = asyncio.create_task(emu.run())
    try:
        yield emu.port
    finally:
        task.cancel()
        emu.close()


@asynccontextmanager
async def child_process(maze_arg: str | None, grid_arg: str | None) -> AsyncIterator[int]:
    command = [sys.executable, "-m", "pathfinder", "emulate", "--ciberrato", "--port", "0"]
    command += ["--maze", maze_arg or BUILTIN_LAB, "--lockstep"]
    command += ["--grid", grid_arg] if grid_arg else []
    process = await asyncio.create_subprocess_exec(*command, stdout=subprocess.PIPE)
    try:
        assert process.stdout is not None
        line = (await process.stdout.readline()).decode()
        found = re.search(r"CiberRato simulator on \S+:(\d+) ", line)
        if found is None:
            raise SystemExit(f"the emulator did not start: {line!r}")
        yield int(found[1])
    finally:
        process.send_signal(signal.SIGINT)
        await process.wait()


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@asynccontextmanager
async def real_simulator(binary: Path) -> AsyncIterator[int]:
    labs = next(
        (d / "Labs" / "PathFinder" for d in binary.parents if (d / "Labs" / "PathFinder").is_dir()),
        binary.parent,
    )
    lab = os.environ.get("CIBERRATO_LAB", str(labs / "pathFinderDefault_lab.xml"))
    grid = os.environ.get("CIBERRATO_GRID", str(labs / "pathGrid0.xml"))
    param = os.environ.get("CIBERRATO_PARAM", str(labs / "PathFinderDefaultConfig.xml"))
    port = _free_udp_port()
    process = await asyncio.create_subprocess_exec(
        str(binary), "--port", str(port), "--param", param, "--lab", lab, "--grid", grid,
        cwd=binary.parent,
        env={**os.environ, "QT_QPA_PLATFORM": "offscreen"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        yield port
    finally:
        process.send_signal(signal.SIGTERM)
        await process.wait()


async def main_async(args: argparse.Namespace) -> None:
    print(f"machine: {machine()}")
    print(f"{'setup':42} {'cycles':>7} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8} {'cycles/s':>9}")
    setups = [
        ("emulator in process, lockstep", in_process(args.maze, args.grid), args.cycles),
        ("emulator child process, lockstep", child_process(args.maze, args.grid), args.cycles),
    ]
    binary = os.environ.get("CIBERRATO_SIMULATOR")
    if binary:
        setups.append(("real simulator (its CycleTime)", real_simulator(Path(binary)), 200))
    for name, setup, cycles in setups:
        async with setup as port:
            latencies, rate = await measure(port, cycles)
        p50, p99 = statistics.median(latencies), percentile(latencies, 99)
        verdict = "ok" if p99 <= TARGET_P99_MS else f"over the {TARGET_P99_MS:g} ms target"
        print(
            f"{name:42} {cycles:7d} {p50:8.3f} {p99:8.3f} {max(latencies):8.3f} {rate:9.0f}"
            f"  {verdict}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=3000)
    parser.add_argument(
        "--maze", help=f"lab XML or built-in name for the emulator (default {BUILTIN_LAB})"
    )
    parser.add_argument("--grid", help="its grid XML")
    asyncio.run(main_async(parser.parse_args()))


if __name__ == "__main__":
    main()
