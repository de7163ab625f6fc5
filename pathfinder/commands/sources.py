"""The robot source of a command, read from its options: the simulator, a serial port or CiberRato.

``run`` and ``serve`` share these: the options, their checks (each error names
its option) and the one dispatch from options to a ``RobotSource``.  The
sources themselves, and the robot each brings, are ``runtime/source.py``'s.
"""

from __future__ import annotations

import argparse
from typing import Literal

from pathfinder.arena import Arena
from pathfinder.config import ArenaConfig, NoisePreset, SimConfig
from pathfinder.errors import UsageError
from pathfinder.limits import seed_argument
from pathfinder.maze.files import resolve_maze
from pathfinder.robots import ciberrato
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import CiberRatoSource, RobotSource, SerialSource, SimSource
from pathfinder.types import Heading


def add_sim_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--maze", metavar="FILE", help="maze file or built-in name (default 8x8-loops-a)"
    )
    p.add_argument("--grid", metavar="GRIDFILE", help="CiberRato grid file for a lab XML maze")
    p.add_argument(
        "--seed", type=seed_argument, default=1, help="random seed of the simulated world"
    )
    p.add_argument(
        "--noise",
        choices=[n.value for n in NoisePreset],
        default="default",
        help="the simulated robot's noise preset (default: default; docs/robot-model.md)",
    )
    p.add_argument(
        "--frame",
        choices=["arena", "start"],
        default="arena",
        help="arena (default): the agent is told its start cell; start: only the maze's size, "
        "as a robot placed anywhere, and the map is relative to its start",
    )


def add_ciberrato_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "CiberRato",
        "drive a robot in a CiberRato simulator (UDP); --arena, --start and --heading apply "
        "(default arena 14x7, heading E)",
    )
    g.add_argument(
        "--ciberrato",
        nargs="?",
        const="127.0.0.1:6000",
        metavar="HOST:PORT",
        help="the simulator's address (default 127.0.0.1:6000)",
    )
    g.add_argument("--robot-id", type=int, default=1, help="grid position to register at")
    g.add_argument("--robot-name", default="pathfinder", help="the name viewers show")
    g.add_argument(
        "--start-sim",
        action="store_true",
        help="register as a viewer too and start the simulation (no viewer needed)",
    )


def ciberrato_source(args: argparse.Namespace, config: RunConfig) -> CiberRatoSource:
    """A robot in a CiberRato simulator: the arena from the options, not the config file."""
    from pydantic import ValidationError

    from pathfinder.ciberrato.config import ClientConfig

    if args.maze or args.serial:
        raise _usage("--ciberrato drives the simulator's robot: no --maze or --serial with it")
    host, _, port_text = args.ciberrato.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6000
    if not host or not port_text.isdigit():
        raise _usage(f"--ciberrato must look like HOST:PORT, not {args.ciberrato!r}")
    _check_resolves(host, args.ciberrato)
    try:
        client = ClientConfig(
            host=host,
            port=int(port_text),
            robot_id=args.robot_id,
            robot_name=args.robot_name,
            start_sim=args.start_sim,
        )
    except ValidationError as exc:
        field_name = exc.errors()[0]["loc"][0]
        option = {"robot_id": "--robot-id", "robot_name": "--robot-name"}.get(
            str(field_name), "--ciberrato"
        )
        raise _usage(f"{option}: {exc.errors()[0]['msg']}") from None
    arena = parse_arena(
        args.arena or "14x7", args.start or None, args.heading or "E", ciberrato.ROBOT.arena
    )
    return CiberRatoSource(client, arena)


def _check_resolves(host: str, given: str) -> None:
    """A name or address the simulator can be reached at, or a one-line error now."""
    import socket

    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_DGRAM)
    except (OSError, UnicodeError) as exc:
        raise _usage(f"--ciberrato {given}: cannot resolve {host!r}: {exc}") from None


def add_serial_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "real robot", "drive the robot over a serial port instead of simulating"
    )
    g.add_argument("--serial", metavar="PORT", help="serial device of the robot, e.g. /dev/ttyUSB0")
    g.add_argument(
        "--baud", type=int, default=115200, help="the serial line's speed (default 115200)"
    )
    g.add_argument("--arena", metavar="WxH", help="labyrinth size in cells (default 8x8)")
    g.add_argument(
        "--start",
        metavar="X,Y",
        help="start cell, (0,0) is south-west; without it the map is relative to the start "
        "cell (the start frame)",
    )
    g.add_argument(
        "--heading", metavar="N|E|S|W", help="the robot's heading at the start (default N)"
    )


def serial_source(args: argparse.Namespace, config: RunConfig) -> SerialSource:
    """The real robot: options on the command line win over the config file's [arena]."""
    if args.maze:
        raise _usage("--maze is for the simulator; a real robot finds its walls (give --arena)")
    a = config.arena
    start = args.start or (f"{a.start[0]},{a.start[1]}" if a.start is not None else None)
    arena = parse_arena(
        args.arena or f"{a.width}x{a.height}",
        start,
        args.heading or a.heading,
        a.geometry(),
    )
    return SerialSource(args.serial, arena, baud=args.baud)


def parse_arena(
    size: str, start: str | None, heading: str, geometry: ArenaConfig | None = None
) -> Arena:
    """``--arena 8x8 --start 0,0 --heading N`` → Arena, with errors that name the option.

    With no start the arena is in the start frame: the robot may be anywhere in it.
    """
    try:
        w, h = (int(v) for v in size.lower().split("x"))
    except ValueError:
        raise UsageError(f"--arena must look like 8x8, not {size!r}") from None
    try:
        facing = Heading.parse(heading)
    except ValueError as exc:
        raise UsageError(f"--heading: {exc}") from None
    if not (1 <= w <= 64 and 1 <= h <= 64):
        raise UsageError(f"--arena {size}: each side must be 1…64 cells")
    if start is None:
        return Arena.start_frame(w, h, facing, geometry or ArenaConfig())
    try:
        x, y = (int(v) for v in start.split(","))
    except ValueError:
        raise UsageError(f"--start must look like 0,0, not {start!r}") from None
    if not (0 <= x < w and 0 <= y < h):
        raise UsageError(f"--start {start} lies outside the {w}x{h} arena")
    return Arena(w, h, (x, y), facing, geometry or ArenaConfig())


def sim_source(
    args: argparse.Namespace,
    *,
    mode: Literal["lockstep", "realtime"] = "lockstep",
    speed: float = 1.0,
) -> SimSource:
    """The built-in simulator on ``--maze``, ``--seed``, ``--noise``, ``--frame`` (and
    ``--wanderers`` where the command has it)."""
    maze = resolve_maze(args.maze, args.grid, require_target=True)
    wanderers = getattr(args, "wanderers", 0)
    return SimSource(
        maze,
        seed=args.seed,
        noise=NoisePreset(args.noise),
        mode=mode,
        speed=speed,
        frame=args.frame,
        sim_config=SimConfig(wanderers=wanderers) if wanderers else None,
    )


def robot_source(
    args: argparse.Namespace,
    config: RunConfig,
    *,
    mode: Literal["lockstep", "realtime"] = "lockstep",
    speed: float = 1.0,
) -> RobotSource:
    """The source the options name: ``--ciberrato``, else ``--serial``, else the simulator."""
    if args.ciberrato is not None:
        return ciberrato_source(args, config)
    if args.serial:
        return serial_source(args, config)
    return sim_source(args, mode=mode, speed=speed)


def _usage(message: str) -> Exception:
    return UsageError(message)
