"""``--runs-dir``: where ``serve`` records runs and ``export`` looks them up, one default."""

from __future__ import annotations

import argparse
from pathlib import Path

from pathfinder.recording.config import RUNS_DIR


def add_runs_dir_argument(p: argparse.ArgumentParser, what: str) -> None:
    """``--runs-dir DIR``, defaulting to ``recording.config.RUNS_DIR``; ``what`` is its use."""
    p.add_argument(
        "--runs-dir",
        type=Path,
        default=RUNS_DIR,
        metavar="DIR",
        help=f"{what} (default {RUNS_DIR}/)",
    )
