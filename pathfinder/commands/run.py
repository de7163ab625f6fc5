"""``pathfinder run``: one headless run, lockstep with the simulator (or over a serial link).

Prints the final ASCII map and a summary; with ``--json`` stdout is exactly one
JSON document (the map and the summary go to stderr), so it pipes into jq.  A
real-time run (serial, CiberRato) shows its progress on stderr.  ``--record``
writes the run to the runs directory as ``serve`` does, so it can be replayed,
compared and exported later.  Exit status 0 when the robot is home, 1 when it
is not, 2 for bad input.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from pathfinder.agent.config import Strategy
from pathfinder.clock import MonotonicClock
from pathfinder.commands.runs_dir import add_runs_dir_argument
from pathfinder.commands.sources import (
    add_ciberrato_arguments,
    add_serial_arguments,
    add_sim_arguments,
    robot_source,
)
from pathfinder.connection import RobotConnectionError
from pathfinder.results import Outcome, SourceKind
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.headless import Progress, headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import CiberRatoSource, RobotSource, SerialSource
from pathfinder.runtime.views import RunSummary
from pathfinder.telemetry.hub import TelemetryHub


def add_agent_arguments(
    p: argparse.ArgumentParser, *, strategy: bool = True, configs: bool = False
) -> None:
    """The agent's options; ``configs``: ``--config`` may be repeated (a list to compare)."""
    if strategy:
        p.add_argument(
            "--strategy",
            choices=[s.value for s in Strategy],
            default=None,
            help="proven (default): come home by a route proven shortest; paper: known map only",
        )
    if configs:
        p.add_argument(
            "--config",
            metavar="FILE",
            action="append",
            help="agent configuration, TOML or JSON; repeat it to compare configurations "
            "side by side (the first is the reference of the deltas)",
        )
    else:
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
    p.add_argument(
        "--json",
        action="store_true",
        help="print the summary as one JSON document on stdout (the map and text go to stderr)",
    )
    p.add_argument(
        "--wanderers",
        type=int,
        choices=range(11),
        default=0,
        metavar="N",
        help="N obstacles that are not walls walk the maze (0…10; simulator only)",
    )
    p.add_argument(
        "--record",
        action="store_true",
        help="record the run in --runs-dir as the dashboard does: replay it in "
        "'pathfinder serve', export it with 'pathfinder export'",
    )
    add_runs_dir_argument(p, "where --record writes the run")
    add_serial_arguments(p)
    add_ciberrato_arguments(p)
    p.set_defaults(handler=handle)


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
    if args.record:
        from pathfinder.recording.writer import runs_dir_problem

        problem = runs_dir_problem(args.runs_dir)
        if problem is not None:
            raise _usage(f"--runs-dir: {problem}; choose a writable directory")
    source = robot_source(args, config)
    config = source.agent_config(config)
    runs_dir = args.runs_dir if args.record else None
    if isinstance(source, CiberRatoSource):
        try:
            with ProgressReport() as progress:
                summary = asyncio.run(
                    _run(
                        source,
                        config,
                        runs_dir,
                        clock=MonotonicClock(),
                        progress=progress,
                        progress_every_s=progress.every_s,
                    )
                )
        except RobotConnectionError as exc:  # no simulator, refused, no Measures
            raise _usage(str(exc)) from None
    elif isinstance(source, SerialSource):
        try:
            with ProgressReport() as progress:
                summary = asyncio.run(
                    _run(
                        source,
                        config,
                        runs_dir,
                        clock=MonotonicClock(),
                        on_link_lost=_ask_to_resume,
                        progress=progress,
                        progress_every_s=progress.every_s,
                    )
                )
        except RobotConnectionError as exc:  # wrong port, no robot answering, wrong protocol
            raise _usage(f"the robot on {args.serial} cannot be reached: {exc}") from None
    else:
        summary = asyncio.run(_run(source, config, runs_dir))
    print_summary(summary, as_json=args.json)
    return 0 if summary["outcome"] == Outcome.HOME else 1


async def _run(
    source: RobotSource,
    config: RunConfig,
    runs_dir: Path | None,
    *,
    on_link_lost: Callable[[str], Awaitable[bool]] | None = None,
    **options: Any,
) -> RunSummary:
    """One headless run; with ``runs_dir``, recorded there by the dashboard's recorder.

    The recorder is one more listener on the run's hub, so the run (and its robot time)
    is the same recorded or not; a recording that fails says why and the run goes on.
    """
    if runs_dir is None:
        return await headless_run(source, config, on_link_lost=on_link_lost, **options)
    from pathfinder.recording.writer import Recorder

    hub = TelemetryHub()
    stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
    if source.recording_tag is not None:
        stamp = f"{stamp}-{source.recording_tag}"
    recorder = Recorder(hub, runs_dir, stamp=stamp, header=source.recording_header)
    recorder.start()
    try:
        summary = await headless_run(source, config, hub, on_link_lost=on_link_lost, **options)
        await recorder.flushed()
        recording = recorder.current_id
    finally:
        await recorder.aclose()
    if recording is not None:
        summary["recording"] = recording
        summary["recording_path"] = str(_recording_path(runs_dir, recording))
    if recorder.error is not None:
        summary["recording_error"] = recorder.error
    return summary


def _recording_path(runs_dir: Path, recording: str) -> Path:
    from pathfinder.recording.reader import SUFFIXES

    for suffix in SUFFIXES:
        path = runs_dir / f"{recording}{suffix}"
        if path.exists():
            return path
    return runs_dir / recording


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


PROGRESS_TTY_S = 0.25  # a terminal's status line is redrawn this often (wall seconds)
PROGRESS_LINE_S = 5.0  # otherwise (a log file, a pipe) one line this often


class ProgressReport:
    """A real-time run's progress on stderr: a live status line on a terminal (rich), else
    a plain line every ``PROGRESS_LINE_S``, so a log shows the run was alive."""

    def __init__(self, stream: Any = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = PROGRESS_TTY_S if self.tty else PROGRESS_LINE_S
        self._live: Any = None

    def __enter__(self) -> ProgressReport:
        if self.tty:
            from rich.console import Console  # only a run on a terminal draws with rich
            from rich.live import Live

            console = Console(file=self.stream)
            self._live = Live("starting…", console=console, transient=True, auto_refresh=False)
            self._live.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None

    def __call__(self, p: Progress) -> None:
        text = (
            f"{p.phase}: {p.explore_cells} cells explored, {p.return_cells} on the way home, "
            f"robot time {p.robot_time_s:.1f} s"
        )
        if self._live is not None:
            from rich.text import Text  # plain: no markup read into, no numbers recoloured

            self._live.update(Text(text), refresh=True)
        else:
            print(f"pathfinder: {text}", file=self.stream, flush=True)


def print_summary(summary: dict[str, Any], *, as_json: bool) -> None:
    """The map and the summary for a person; with ``as_json`` those go to stderr and stdout
    holds only the JSON document."""
    text_out = sys.stderr if as_json else sys.stdout
    ascii_text = summary.pop("ascii_map", "")
    print(ascii_text, end="", file=text_out)
    src = summary["source"]
    lines = [
        f"outcome: {summary['outcome']}"
        + (f" ({summary['error']})" if summary.get("error") else ""),
        (
            f"maze: {src['maze']}  seed: {src['seed']}  noise: {src['noise']}"
            if "maze" in src
            else f"CiberRato at {src['host']}:{src['port']}  "
            f"arena: {src['arena']['width']}x{src['arena']['height']}"
            if src.get("kind") == SourceKind.CIBERRATO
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
        f"recorded: {summary['recording_path']}" if summary.get("recording_path") else "",
        f"not recorded: {summary['recording_error']}" if summary.get("recording_error") else "",
    ]
    print("\n".join(line for line in lines if line), file=text_out)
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
