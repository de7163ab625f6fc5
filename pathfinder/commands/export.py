"""``pathfinder export RUN``: a recorded run as MCAP (Foxglove, Lichtblick) or Rerun's ``.rrd``.

RUN is a recording file, or a recording id / run number looked up in
``--runs-dir``.  With no format flag (or ``--mcap``) it writes MCAP;
``--rerun OUT.rrd`` writes a Rerun recording (needs the ``rerun`` extra).
A truncated last line (the server was killed mid-write) is skipped with a
warning; damage anywhere else is an error naming the line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pathfinder.commands.runs_dir import add_runs_dir_argument
from pathfinder.errors import UsageError
from pathfinder.recording.reader import (
    Record,
    RecordingError,
    find_run,
    read_recording,
    recording_stem,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export", help="convert a recorded run (MCAP, or Rerun .rrd)", description=__doc__
    )
    p.add_argument("run", metavar="RUN", help="recording file, recording id, or run number")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--mcap", action="store_true", help="write MCAP (the default)")
    fmt.add_argument(
        "--rerun", type=Path, metavar="OUT.rrd", help="write a Rerun recording to OUT.rrd"
    )
    p.add_argument("--out", type=Path, metavar="FILE", help="MCAP output file (default RUN.mcap)")
    add_runs_dir_argument(p, "where to look up a recording id")
    p.set_defaults(handler=handle)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and a.samefile(b))
    except OSError:
        return False


def handle(args: argparse.Namespace) -> int:
    from pathfinder.recording.mcap_export import export_file

    candidate = Path(args.run)
    try:
        path = candidate if candidate.is_file() else find_run(args.runs_dir, args.run)
        recording = read_recording(path)
    except RecordingError as exc:
        raise UsageError(str(exc)) from None
    for warning in recording.warnings:
        print(f"pathfinder: warning: {warning}", file=sys.stderr)
    if not recording.records:
        raise UsageError(f"{path}: no records to export")
    if args.rerun is not None:
        return _rerun(recording.records, path, args)
    out = args.out or path.with_name(f"{recording_stem(path)}.mcap")
    if _same_file(out, path):
        raise UsageError(f"{out}: is the recording being exported; choose another --out")
    try:
        count = export_file(recording, out)
    except OSError as exc:
        raise UsageError(f"{out}: cannot write: {exc.strerror or exc}") from None
    print(f"pathfinder: wrote {count} messages to {out}", file=sys.stderr)
    return 0


def _rerun(records: list[Record], path: Path, args: argparse.Namespace) -> int:
    from pathfinder.recording.rerun_export import RerunMissing, export_rrd

    out: Path = args.rerun
    if args.out is not None:
        raise UsageError("--out names an MCAP file; with --rerun the file is --rerun's OUT.rrd")
    if _same_file(out, path):
        raise UsageError(f"{out}: is the recording being exported; choose another file")
    try:
        count = export_rrd(records, out, recording_stem(path))
    except RerunMissing as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"{out}: cannot write: {exc.strerror or exc}") from None
    print(f"pathfinder: wrote {count} records to {out}", file=sys.stderr)
    return 0
