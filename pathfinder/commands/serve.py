"""``pathfinder serve``: the live dashboard and REST control, on uvicorn.

Without ``--serial`` it drives the built-in simulator at up to SPEED times real
time (the run is the same at any speed: the world waits for the agent).
It binds 127.0.0.1 unless told otherwise, and refuses any other address
without a token file: on a competition hall's Wi-Fi, anyone who can reach the
port could otherwise drive the robot.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import secrets
import sys
from pathlib import Path

from pathfinder.commands.run import add_agent_arguments, run_config
from pathfinder.commands.runs_dir import add_runs_dir_argument
from pathfinder.commands.sources import (
    add_ciberrato_arguments,
    add_serial_arguments,
    add_sim_arguments,
    robot_source,
)
from pathfinder.errors import UsageError
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import RobotSource, SimSource
from pathfinder.web.auth import (
    HOW_TO_MAKE_A_TOKEN,
    LOOPBACK_NAMES,
    TokenError,
    is_loopback,
    load_token,
)
from pathfinder.web.schemas import SPEED_MAX, SPEED_MIN

DEFAULT_PORT = 8000
TOKEN_BYTES = 32


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve", help="the live dashboard (simulator or serial robot)", description=__doc__
    )
    add_sim_arguments(p)
    add_agent_arguments(p)
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="FACTOR",
        help="simulated seconds per wall second at most (default 1); a slow machine shows "
        "the same run slower",
    )
    add_serial_arguments(p)
    add_ciberrato_arguments(p)
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT})"
    )
    p.add_argument(
        "--token-file",
        type=Path,
        metavar="FILE",
        help="file holding the access token for control requests and the stream",
    )
    p.add_argument(
        "--make-token",
        action="store_true",
        help="create --token-file with a fresh token if it does not exist (containers)",
    )
    add_runs_dir_argument(p, "where every run is recorded")
    p.set_defaults(handler=handle)


def _token(args: argparse.Namespace) -> str | None:
    path: Path | None = args.token_file
    if path is None:
        if args.make_token:
            raise UsageError("--make-token needs --token-file FILE")
        if not is_loopback(args.host):
            raise UsageError(
                f"refusing to serve on {args.host} without a token: anyone who can reach the "
                f"port could drive the robot; {HOW_TO_MAKE_A_TOKEN}"
            )
        return None
    if args.make_token and not path.exists():
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as fh:
                fh.write(secrets.token_urlsafe(TOKEN_BYTES) + "\n")
        except OSError as exc:
            raise UsageError(
                f"--make-token: cannot create {path}: {exc.strerror or exc}"
                + (f" ({exc.filename})" if exc.filename else "")
            ) from None
        print(f"pathfinder: wrote a new token to {path}", file=sys.stderr)
    try:
        return load_token(path)
    except TokenError as exc:
        raise UsageError(str(exc)) from None


def _source(args: argparse.Namespace, config: RunConfig) -> RobotSource:
    simulated = args.ciberrato is None and not args.serial
    if simulated and not (math.isfinite(args.speed) and SPEED_MIN <= args.speed <= SPEED_MAX):
        raise UsageError(f"--speed must be between {SPEED_MIN} and {SPEED_MAX}, not {args.speed}")
    return robot_source(args, config, mode="realtime", speed=args.speed)


def _check_websocket_support() -> None:
    if not any(importlib.util.find_spec(m) for m in ("websockets", "wsproto")):
        raise UsageError(
            "the live stream needs a WebSocket implementation for uvicorn: pip install websockets"
        )


def handle(args: argparse.Namespace) -> int:
    import uvicorn

    from pathfinder.recording.writer import runs_dir_problem
    from pathfinder.runtime.controller import Controller
    from pathfinder.web.app import create_app
    from pathfinder.web.mazes import MazeLibrary
    from pathfinder.web.server_limits import (
        ServerLimits,
        install_accept_log_filter,
        raise_open_file_limit,
        uvicorn_options,
    )

    if not 0 < args.port < 65536:
        raise UsageError(f"--port must be 1…65535, not {args.port}")
    token = _token(args)
    _check_websocket_support()
    problem = runs_dir_problem(args.runs_dir)
    if problem is not None:
        raise UsageError(f"--runs-dir: {problem}; choose a writable directory")
    config = run_config(args)
    source = _source(args, config)
    config = source.agent_config(config)
    library = MazeLibrary()
    if isinstance(source, SimSource):
        library.adopt(source.maze)
    loopback = is_loopback(args.host)
    app = create_app(
        Controller(source, config),
        runs_dir=args.runs_dir,
        library=library,
        token=token,
        protect_reads=not loopback,
        allowed_hosts={*LOOPBACK_NAMES, args.host.strip("[]").lower()} if loopback else None,
    )
    shown = f"[{args.host}]" if ":" in args.host else args.host
    what = (
        f"CiberRato at {args.ciberrato}"
        if args.ciberrato
        else f"serial {args.serial}"
        if args.serial
        else (
            f"simulator: {source.describe().get('maze')}, seed {args.seed}, noise {args.noise}, "
            f"x{args.speed:g}, {args.frame} frame"
        )
    )
    print(f"pathfinder: dashboard on http://{shown}:{args.port}/ ({what})", file=sys.stderr)
    if token is not None:
        print(f"pathfinder: control needs the token in {args.token_file}", file=sys.stderr)
    limits = ServerLimits()
    soft, _hard = raise_open_file_limit()
    install_accept_log_filter(limits)
    if soft < 4 * limits.max_connections:
        print(f"pathfinder: warning: only {soft} open files allowed", file=sys.stderr)
    config = uvicorn.Config(
        app, host=args.host, port=args.port, log_level="warning", **uvicorn_options(limits)
    )
    uvicorn.Server(config).run()
    return 0
