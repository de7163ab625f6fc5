"""``pathfinder emulate``: a simulated robot on a serial line (no hardware needed).

It speaks link protocol v1 exactly as the firmware must, so ``pathfinder run
--serial`` / ``serve --serial`` can be tried against it, and a firmware writer
can compare their board's behaviour with it.  Runs until Ctrl-C.
"""

from __future__ import annotations

import argparse
import asyncio
import sys

from pathfinder.config import NoiseConfig, NoisePreset, SimConfig
from pathfinder.limits import seed_argument
from pathfinder.link.config import LinkConfig
from pathfinder.link.emulator import Emulator
from pathfinder.maze_files import DEFAULT_MAZE, resolve_maze


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "emulate",
        help="run a simulated robot on a pseudo-terminal or serial port",
        description=(
            "Run the robot firmware (link protocol v1, docs/robot-link-v1.md) on a simulated "
            "robot in a maze, on a new pseudo-terminal (the default) or an existing serial device."
        ),
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="create a pseudo-terminal (default)")
    where.add_argument("--port", metavar="DEV", help="use this serial device instead")
    parser.add_argument(
        "--maze", metavar="FILE", help=f"maze file or built-in name (default {DEFAULT_MAZE})"
    )
    parser.add_argument("--grid", metavar="GRIDFILE", help="CiberRato grid file with the start")
    parser.add_argument("--seed", type=seed_argument, default=1, help="simulator seed (default 1)")
    parser.add_argument(
        "--noise",
        choices=[p.value for p in NoisePreset],
        default=NoisePreset.default.value,
        help="simulator noise preset (default: default)",
    )
    parser.add_argument(
        "--baud", type=int, default=LinkConfig().baud, help="baud rate for --port (default 115200)"
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    maze = resolve_maze(args.maze, args.grid)
    sim_config = SimConfig(noise=NoiseConfig.preset(args.noise))
    emulator = Emulator(maze, sim_config, args.seed, random_boot_id=True)
    try:
        asyncio.run(_serve(emulator, args))
    except KeyboardInterrupt:
        pass
    except OSError as exc:
        print(f"pathfinder: error: cannot open {args.port}: {exc}", file=sys.stderr)
        return 2
    fw = emulator.firmware
    counters = fw.decoder.counters.as_dict()
    print(f"emulator stopped after {fw.boots} boot(s); received {dict(fw.received)}; {counters}")
    return 0


async def _serve(emulator: Emulator, args: argparse.Namespace) -> None:
    if args.port:
        await emulator.open_port(args.port, args.baud)
        where = f"{args.port} at {args.baud} baud — the runtime opens the other end of this line"
    else:
        path = emulator.open_pty()
        where = f"{path} — run: pathfinder serve --serial {path}"
    robot = emulator.robot
    print(
        f"emulated robot on {where}\n"
        f"  maze {emulator.maze.name}, seed {args.seed}, noise {args.noise}, "
        f"boot_id {robot.boot_id:#010x}, cycle {robot.cycle_ms} ms; Ctrl-C stops",
        flush=True,
    )
    await emulator.serve()
