"""The documented maximums of everything a user or a client can hand the program.

One event loop runs the control loop, the stream and the e-stop, so an input
that makes the process allocate or compute without bound is a safety defect:
while it is being processed the robot is not being driven.  Every reader
therefore checks its input against these maximums *before* it allocates
anything proportional to the claimed size, and files are read with a size cap
so ``--maze /dev/zero`` is an error, not an out-of-memory kill.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

MAX_MAZE_SIDE = 64
"""Cells per side of the largest maze any reader accepts (the serial arena's own limit)."""

MAX_MAZE_FILE_BYTES = 256 * 1024
"""Largest maze, lab or grid file read (a 64 x 64 text maze is about 33 kB; room for comments)."""

MAX_CONFIG_FILE_BYTES = 256 * 1024
"""Largest agent configuration file read (the full default configuration is about 6 kB)."""


class TooLarge(ValueError):
    """An input is beyond one of the documented maximums; the message says which."""


def maze_size_problem(width: int, height: int, where: str) -> str | None:
    """Why a ``width`` x ``height`` maze is refused, or None; asked before any allocation."""
    if width > MAX_MAZE_SIDE or height > MAX_MAZE_SIDE:
        return (
            f"{where}: a {width:g} x {height:g} cell maze is larger than the maximum of "
            f"{MAX_MAZE_SIDE} x {MAX_MAZE_SIDE} cells"
        )
    return None


def read_capped(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; OSError or TooLarge otherwise.

    The size is checked on the open file (a FIFO or a device has no size worth
    trusting), and the read itself stops one byte past the limit, so even a file
    that grows while being read never costs more than ``limit`` bytes.
    """
    with path.open("rb") as fh:
        info = os.fstat(fh.fileno())
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError(21, "is a directory")
        if stat.S_ISREG(info.st_mode) and info.st_size > limit:
            raise TooLarge(f"{path}: {info.st_size} bytes, more than the maximum of {limit}")
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise TooLarge(f"{path}: more than the maximum of {limit} bytes (not a regular file?)")
    return data


SEED_MAX = 2**32 - 1
"""Largest simulator seed (numpy's generators take any non-negative integer; this keeps
seeds the same size in the REST API, the CLI and the recordings)."""


def seed_argument(text: str) -> int:
    """argparse ``type=`` for ``--seed``: a whole number 0…SEED_MAX, else a usage error (exit 2)."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be 0…{SEED_MAX}, not {value}")
    return value
