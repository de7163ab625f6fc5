"""``pathfinder emulate``: a simulated robot on a serial line, or a CiberRato simulator.

By default it speaks link protocol v1 exactly as the firmware must, so
``pathfinder run --serial`` / ``serve --serial`` can be tried against it, and a
firmware writer can compare their board's behaviour with it.  With
``--ciberrato`` it is instead a CiberRato-compatible simulator on a UDP port
(``pathfinder.ciberrato.emulator``), so the CiberRato client can be run with no
GPL binary.  Either runs until Ctrl-C.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

from pathfinder.ciberrato import emulator as ciberrato
from pathfinder.ciberrato.config import EmulatorConfig
from pathfinder.config import NoiseConfig, NoisePreset, SimConfig
from pathfinder.errors import UsageError
from pathfinder.limits import seed_argument
from pathfinder.link.config import LinkConfig
from pathfinder.link.emulator import Emulator
from pathfinder.link.firmware_bridge import FirmwareEmulator, FirmwareError, firmware_emulator
from pathfinder.maze.files import DEFAULT_MAZE, resolve_grid, resolve_maze
from pathfinder.maze.model import Maze


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "emulate",
        help="run a simulated robot on a pseudo-terminal or serial port",
        description=(
            "Run the robot firmware (link protocol v1, docs/robot-link-v1.md) on a simulated "
            "robot in a maze, on a new pseudo-terminal (the default) or an existing serial "
            "device; or, with --ciberrato, a CiberRato-compatible simulator on a UDP port "
            "(docs/ciberrato.md)."
        ),
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="create a pseudo-terminal (default)")
    where.add_argument(
        "--port",
        metavar="DEV|P",
        help="use this serial device instead; with --ciberrato the UDP port "
        f"(default {EmulatorConfig().port}, 0 = any free one)",
    )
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
        "--baud", type=int, help=f"baud rate for --port (default {LinkConfig().baud})"
    )
    parser.add_argument(
        "--firmware",
        metavar="PATH",
        help="run this host build of the C firmware (make -C firmware host) as the robot "
        "side, with the simulated robot as its hardware (docs/firmware.md)",
    )
    _ciberrato_arguments(parser)
    parser.set_defaults(handler=run)


def _ciberrato_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = EmulatorConfig()
    group = parser.add_argument_group("CiberRato simulator (--ciberrato)")
    group.add_argument(
        "--ciberrato", action="store_true", help="be a CiberRato-compatible simulator (UDP)"
    )
    group.add_argument("--host", help=f"address to listen on (default {defaults.host})")
    timing = group.add_mutually_exclusive_group()
    timing.add_argument(
        "--cycle-ms", type=float, help=f"cycle period in ms (default {defaults.cycle_ms:g})"
    )
    timing.add_argument(
        "--lockstep", action="store_true", help="run the next cycle once every robot answered"
    )
    group.add_argument("--param", metavar="FILE", help="a CiberRato <Parameters> file")
    group.add_argument(
        "--sim-time", type=int, help=f"run length in cycles (default {defaults.sim_time})"
    )
    group.add_argument("--score-sensor", action="store_true", help="send <Score> in Measures")
    group.add_argument(
        "--start-on-register", action="store_true", help="start without a viewer's Start"
    )
    group.add_argument(
        "--robots",
        type=_robot_count,
        metavar="N",
        help="several robots at once: hold the Start until N have registered (at most the "
        "grid's start positions)",
    )


def _robot_count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= n <= 100:
        raise argparse.ArgumentTypeError(f"must be 1…100, not {n}")
    return n


_CIBERRATO_ONLY = ("host", "cycle_ms", "lockstep", "param", "sim_time", "score_sensor")
_CIBERRATO_ONLY += ("start_on_register", "robots")
_SERIAL_ONLY = ("pty", "baud", "firmware")


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def run(args: argparse.Namespace) -> int:
    if args.ciberrato:
        return _run_ciberrato(args)
    given = [_option(n) for n in _CIBERRATO_ONLY if getattr(args, n) not in (None, False)]
    if given:
        raise UsageError(f"{', '.join(given)} only go with --ciberrato")
    if args.baud is None:
        args.baud = LinkConfig().baud
    maze = resolve_maze(args.maze, args.grid)
    sim_config = SimConfig(noise=NoiseConfig.preset(args.noise))
    if args.firmware:
        emulator: Emulator | FirmwareEmulator = firmware_emulator(
            maze, sim_config, args.seed, args.firmware
        )
    else:
        emulator = Emulator(maze, sim_config, args.seed, random_boot_id=True)
    try:
        asyncio.run(_serve(emulator, args))
    except KeyboardInterrupt:
        pass
    except FirmwareError as exc:
        print(f"pathfinder: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"pathfinder: error: cannot open {args.port}: {exc}", file=sys.stderr)
        return 2
    fw = emulator.firmware
    counters = fw.decoder.counters.as_dict()
    print(f"emulator stopped after {fw.boots} boot(s); received {dict(fw.received)}; {counters}")
    return 0


def arena_options(maze: Maze) -> str:
    """``--arena --start --heading`` that tell the runtime this maze's arena, as on the robot."""
    x, y = maze.start
    return f"--arena {maze.width}x{maze.height} --start {x},{y} --heading {maze.heading.name}"


def ciberrato_hint(maze: Maze, host: str, port: int, start_on_register: bool) -> str:
    """How to drive the emulated simulator's robot: its lab's size (the client cannot ask the
    simulator for it, and assumes the challenge's 14 x 7) and the start heading; the start
    cell stays unknown to the robot, as in the challenge."""
    address = f"{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{port}"
    options = f"--arena {maze.width}x{maze.height} --heading {maze.heading.name}"
    start = "" if start_on_register else " --start-sim"
    return f"pathfinder run --ciberrato {address} {options}{start}"


async def _serve(emulator: Emulator | FirmwareEmulator, args: argparse.Namespace) -> None:
    if args.port:
        await emulator.open_port(args.port, args.baud)
        where = f"{args.port} at {args.baud} baud — the runtime opens the other end of this line"
    else:
        path = emulator.open_pty()
        where = f"{path} — run: pathfinder serve --serial {path} {arena_options(emulator.maze)}"
    robot = emulator.robot
    print(
        f"emulated robot on {where}\n"
        f"  maze {emulator.maze.name}, seed {args.seed}, noise {args.noise}, "
        f"boot_id {robot.boot_id:#010x}, cycle {robot.cycle_ms} ms; Ctrl-C stops",
        flush=True,
    )
    await emulator.serve()


def ciberrato_config(args: argparse.Namespace) -> EmulatorConfig:
    """The emulator's settings: the parameter file, then the options given, then the defaults."""
    given = [_option(n) for n in _SERIAL_ONLY if getattr(args, n) not in (None, False)]
    if given:
        raise UsageError(f"{', '.join(given)} do not go with --ciberrato (it serves UDP)")
    if args.noise not in (NoisePreset.default.value, NoisePreset.none.value):
        raise UsageError(
            f"--noise {args.noise}: with --ciberrato the noise is the <Parameters> file's "
            "(--param); only --noise none (every noise off) applies"
        )
    values: dict[str, object] = {}
    if args.param:
        values.update(ciberrato.read_param_file(Path(args.param)))
    if args.port is not None:
        try:
            values["port"] = int(args.port)
        except ValueError:
            raise UsageError(
                f"--port {args.port}: with --ciberrato the port is a UDP port number"
            ) from None
    options = {"host": args.host, "cycle_ms": args.cycle_ms, "sim_time": args.sim_time}
    options["robots"] = args.robots
    values.update({k: v for k, v in options.items() if v is not None})
    switches = ("lockstep", "score_sensor", "start_on_register")
    values.update({k: True for k in switches if getattr(args, k)})
    values["seed"] = args.seed
    config = EmulatorConfig.model_validate(values)
    return config.without_noise() if args.noise == NoisePreset.none.value else config


def _run_ciberrato(args: argparse.Namespace) -> int:
    config = ciberrato_config(args)
    if args.maze is None:
        raise UsageError("--ciberrato needs --maze (a lab XML, or a built-in name)")
    maze = resolve_maze(args.maze, args.grid)
    poses = ciberrato.start_poses(maze, resolve_grid(args.maze, args.grid))
    if config.robots is not None and config.robots > len(poses):
        raise UsageError(
            f"--robots {config.robots}: the grid has {len(poses)} start position(s); "
            "give a grid file with more <Position>s (--grid)"
        )
    emulator = ciberrato.Emulator(
        maze, config, poses=poses, lab_name=args.maze, grid_name=args.grid
    )
    try:
        asyncio.run(_serve_ciberrato(emulator, len(poses)))
    except KeyboardInterrupt:
        pass
    except OSError as exc:
        print(
            f"pathfinder: error: cannot listen on {config.host}:{config.port}: {exc}",
            file=sys.stderr,
        )
        return 2
    stats = emulator.stats
    print(
        f"emulator stopped after {stats.cycles} cycle(s); {stats.registrations} registration(s), "
        f"{stats.refusals} refused, {stats.measures_sent} Measures sent, "
        f"{stats.garbage} garbage datagram(s) dropped"
    )
    return 0


async def _serve_ciberrato(emulator: ciberrato.Emulator, robots: int) -> None:
    await emulator.open()
    config = emulator.config
    mode = "lockstep" if config.lockstep else f"{config.cycle_ms:g} ms cycles"
    print(
        f"CiberRato simulator on {config.host}:{emulator.port} ({mode})\n"
        f"  maze {emulator.maze.name}, {robots} start position(s), seed {config.seed}, "
        f"run of {config.sim_time} cycles; Ctrl-C stops\n"
        f"  drive it with: "
        f"{ciberrato_hint(emulator.maze, config.host, emulator.port, config.start_on_register)}",
        flush=True,
    )
    try:
        await emulator.run()
    finally:
        emulator.close()
