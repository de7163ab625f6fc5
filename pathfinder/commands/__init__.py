"""Sub-commands of the ``pathfinder`` CLI; each module exposes ``register(subparsers)``.

A module's ``register`` adds its parser and sets ``handler`` (``args -> exit status``).
Modules are imported only when needed: ``pathfinder run`` loads the run
command alone, not the dashboard, the link emulator or the recording tools
(start-up time is part of every short headless run).
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

NAMES = ("run", "bench", "tune", "maze", "config", "serve", "export", "emulate")


def load(name: str) -> ModuleType | None:
    """The command module ``name``, or None while it is still being built."""
    try:
        return importlib.import_module(f"pathfinder.commands.{name}")
    except ModuleNotFoundError as exc:  # a command still being built
        if exc.name != f"pathfinder.commands.{name}":
            raise
        return None


def load_all() -> list[ModuleType]:
    return [m for m in map(load, NAMES) if m is not None]


def __getattr__(name: str) -> Any:
    if name == "COMMANDS":  # every command module, loaded on first use
        return load_all()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
