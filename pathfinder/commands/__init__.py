"""Sub-commands of the ``pathfinder`` CLI; each module exposes ``register(subparsers)``.

A module's ``register`` adds its parser and sets ``handler`` (``args -> exit status``).
"""

from __future__ import annotations

import importlib
from types import ModuleType

_NAMES = ("run", "bench", "maze", "config", "serve", "export", "emulate")


def _load() -> list[ModuleType]:
    modules = []
    for name in _NAMES:
        try:
            modules.append(importlib.import_module(f"pathfinder.commands.{name}"))
        except ModuleNotFoundError as exc:  # a command still being built
            if exc.name != f"pathfinder.commands.{name}":
                raise
    return modules


COMMANDS = _load()
