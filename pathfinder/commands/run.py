"""``pathfinder run``: one headless run, lockstep with the simulator (or over a serial link).

Prints the final ASCII map and a summary; with ``--json`` the last line of
stdout is one JSON object.  Exit status 0 when the robot is home, 1 when it
is not, 2 for bad input.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
from typing import Any

from pathfinder.agent.config import Strategy
from pathfinder.clock import MonotonicClock
from pathfinder.config import NoisePreset
from pathfinder.connection import RobotConnectionError
from pathfinder.limits import seed_argument
from pathfinder.maze.files import resolve_maze
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import (
    CiberRatoSource,
    RobotSource,
    SerialSource,
    SimSource,
    parse_arena,
)


def add_sim_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--maze", metavar="FILE", help="maze file or built-in name (default 8x8-loops-a)"
    )
    p.add_argument("--grid", metavar="GRIDFILE", help="CiberRato grid file for a lab XML maze")
    p.add_argument(
        "--seed", type=seed_argument, default=1, help="random seed of the simulated world"
    )
    p.add_argument("--noise", choices=[n.value for n in NoisePreset], default="default")
    p.add_argument(
        "--frame",
        choices=["arena", "start"],
        default="arena",
        help="arena (default): the agent is told its start cell; start: only the maze's size, "
        "as a robot placed anywhere, and the map is relative to its start",
    )


def add_agent_arguments(p: argparse.ArgumentParser, *, strategy: bool = True) -> None:
    if strategy:
        p.add_argument(
            "--strategy",
            choices=[s.value for s in Strategy],
            default=None,
            help="proven (default): come home by a route proven shortest; paper: known map only",
        )
    p.add_argument("--config", metavar="FILE", help="agent configuration, TOML or JSON")
    p.add_argument(
        "--time-limit",
        type=float,
        metavar="SECONDS",
        help="the competition's time: be home before it, cutting the proof short if needed "
        "(budget.time_limit_s)",
    )


def run_config(args: argparse.Namespace, **overrides: Any) -> RunConfig:
    for option in ("config", "ciberrato"):  # '' is a mistake, not "the default"
        if getattr(args, option, None) == "":
            raise _usage(f"--{option} was given an empty value")
    config = load_run_config(args.config) if getattr(args, "config", None) else RunConfig()
    if getattr(args, "strategy", None):
        overrides["strategy"] = Strategy(args.strategy)
    limit = getattr(args, "time_limit", None)
    if limit is not None:
        if not (math.isfinite(limit) and limit > 0):
            raise _usage("--time-limit must be a positive number of seconds")
        overrides["budget"] = config.budget.model_copy(update={"time_limit_s": limit})
    return config.model_copy(update=overrides) if overrides else config


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help="one headless run in the simulator", description=__doc__)
    add_sim_arguments(p)
    add_agent_arguments(p)
    p.add_argument(
        "--max-sim-time",
        type=float,
        default=None,
        metavar="SECONDS",
        help="give up after this much robot time (default 8 s per cell, at least 1800)",
    )
    p.add_argument("--json", action="store_true", help="end with one JSON summary line")
    add_serial_arguments(p)
    add_ciberrato_arguments(p)
    p.set_defaults(handler=handle)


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
    from pathfinder.profiles import ciberrato_arena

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
        args.arena or "14x7", args.start or None, args.heading or "E", ciberrato_arena()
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
    g.add_argument("--baud", type=int, default=115200)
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


def handle(args: argparse.Namespace) -> int:
    config = run_config(args)
    if args.max_sim_time is not None:
        if not args.max_sim_time > 0:
            raise _usage("--max-sim-time must be positive")
        config = config.model_copy(
            update={
                "runtime": config.runtime.model_copy(update={"max_sim_time_s": args.max_sim_time})
            }
        )
    if args.ciberrato is not None:
        from pathfinder.profiles import agent_config

        config = agent_config("ciberrato", config)  # type: ignore[assignment]
        source: RobotSource = ciberrato_source(args, config)
        try:
            summary = asyncio.run(headless_run(source, config, clock=MonotonicClock()))
        except RobotConnectionError as exc:  # no simulator, refused, no Measures
            raise _usage(str(exc)) from None
    elif args.serial:
        source = serial_source(args, config)
        try:
            summary = asyncio.run(
                headless_run(source, config, clock=MonotonicClock(), on_link_lost=_ask_to_resume)
            )
        except RobotConnectionError as exc:  # wrong port, no robot answering, wrong protocol
            raise _usage(f"the robot on {args.serial} cannot be reached: {exc}") from None
    else:
        maze = resolve_maze(args.maze, args.grid, require_target=True)
        source = SimSource(
            maze, seed=args.seed, noise=NoisePreset(args.noise), mode="lockstep", frame=args.frame
        )
        summary = asyncio.run(headless_run(source, config))
    print_summary(summary, as_json=args.json)
    return 0 if summary["outcome"] == "home" else 1


def _phase_line(summary: dict[str, Any]) -> str:
    """Robot time per phase, the proof and the limit: what a competitor is ranked by."""
    times = summary.get("phase_times") or {}

    def seconds(key: str) -> str:
        value = times.get(key)
        return "—" if value is None else f"{value:.1f} s"

    parts = [
        f"to target {seconds('to_target_s')}",
        f"proving {seconds('proving_s')}",
        f"return {seconds('return_s')}",
    ]
    if summary.get("proof"):
        parts.append(f"proof: {summary['proof']}")
    if summary.get("recoveries"):
        parts.append(f"recoveries: {summary['recoveries']}")
    return "phases: " + ", ".join(parts) if times else ""


def print_summary(summary: dict[str, Any], *, as_json: bool) -> None:
    ascii_text = summary.pop("ascii_map", "")
    print(ascii_text, end="")
    src = summary["source"]
    lines = [
        f"outcome: {summary['outcome']}"
        + (f" ({summary['error']})" if summary.get("error") else ""),
        (
            f"maze: {src['maze']}  seed: {src['seed']}  noise: {src['noise']}"
            if "maze" in src
            else f"CiberRato at {src['host']}:{src['port']}  "
            f"arena: {src['arena']['width']}x{src['arena']['height']}"
            if src.get("kind") == "ciberrato"
            else f"robot on {src.get('port')}  "
            f"arena: {src['arena']['width']}x{src['arena']['height']}"
        )
        + f"  strategy: {summary['strategy']}",
        f"explore cells: {summary['explore_cells']}  prove cells: {summary['prove_cells']}  "
        f"return cells: {summary['return_cells']}"
        + (
            f" (true shortest {summary['shortest_return_cells']})"
            if "shortest_return_cells" in summary
            else ""
        ),
        f"robot time: {summary['sim_time_s']:.1f} s  wall time: {summary['wall_time_s']:.2f} s  "
        f"speed: {summary['speed_factor']}x  collisions: {summary['collisions']}"
        + (f"  map errors: {len(summary['map_errors'])}" if "map_errors" in summary else ""),
        _phase_line(summary),
    ]
    print("\n".join(line for line in lines if line))
    if as_json:
        print(json.dumps(summary))
    sys.stdout.flush()


async def _ask_to_resume(reason: str) -> bool:
    """Link lost on a real robot: the motors are at zero; a person decides when to go on."""
    print(f"link lost ({reason}): paused with the motors at zero.", file=sys.stderr)
    if not sys.stdin.isatty():
        return False
    answer = await asyncio.to_thread(
        input, "press Enter to resume once the robot is back, q to stop: "
    )
    return answer.strip().lower() != "q"


def _usage(message: str) -> Exception:
    from pathfinder.errors import UsageError

    return UsageError(message)
