"""The ``pathfinder`` command line: one sub-command per module in ``pathfinder.commands``.

Bad input (a malformed maze file, an unknown option value) exits with status 2
and a one-line message, never a traceback: users run this beside an arena.
"""

from __future__ import annotations

import argparse
import atexit
import difflib
import gc
import os
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from pathfinder import commands
from pathfinder.errors import UsageError

_HEADLESS_COMMANDS = ("run", "bench")  # they take the faster event loop where installed
# Start-up builds tens of thousands of objects that live as long as the process (modules,
# pydantic's schemas, numpy) and next to no garbage, and a control cycle frees what it
# allocates.  The default first threshold (700 allocations) makes the collector re-walk
# those survivors again and again: ≈ 15 ms of a short run's start-up.  With a larger one
# it still collects cyclic garbage, in rarer passes.  Only start-up and the headless
# commands keep it; a long-lived server goes back to the interpreter's thresholds.
_START_UP_GC_THRESHOLDS = (100_000, 10, 10)
_usual_gc_thresholds: tuple[int, ...] | None = None  # set by ``entry``: what to go back to
# numpy's OpenBLAS starts a worker thread per core when numpy is imported, and each spins
# for ≈ 0.1 s of CPU before it sleeps; nothing here multiplies matrices (the simulator
# only draws random numbers), so a pathfinder process asks for none unless the user
# said otherwise: that CPU goes to the other runs of ``bench --jobs`` and to other work.
_BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1"}
# pydantic looks for plugins the first time it builds a model, reading every installed
# package's entry points (≈ 6 ms of a headless run's start-up).  The headless commands run
# without pydantic plugins unless the user set PYDANTIC_DISABLE_PLUGINS (pydantic's own,
# documented setting; an empty value enables them all).
_PYDANTIC_PLUGINS_VAR = "PYDANTIC_DISABLE_PLUGINS"


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser; given the arguments, only the command they name is loaded (start-up time)."""
    import pathfinder

    parser = argparse.ArgumentParser(
        prog="pathfinder",
        description="Explore a labyrinth, find the target, come home by the shortest path.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {pathfinder.__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    named = _command_named(argv)
    module = commands.load(named) if named else None
    for m in [module] if module is not None else commands.load_all():
        m.register(subparsers)
    for sub in subparsers.choices.values():  # descriptions are the modules' docstrings
        sub.formatter_class = PlainHelpFormatter
    return parser


class PlainHelpFormatter(argparse.HelpFormatter):
    """Help as a terminal shows it: the docstrings' reST markup (``pathfinder run``) without
    its backquotes."""

    def _format_text(self, text: str) -> str:
        return super()._format_text(_plain(text))

    def _expand_help(self, action: argparse.Action) -> str:
        return _plain(super()._expand_help(action))


def _plain(text: str) -> str:
    return text.replace("``", "")


def _command_named(argv: Sequence[str] | None) -> str | None:
    """The sub-command the arguments name (the first of them, as argparse reads it), or None."""
    args = sys.argv[1:] if argv is None else list(argv)
    return args[0] if args and args[0] in commands.NAMES else None


def _unrecognised(
    parser: argparse.ArgumentParser, args: argparse.Namespace, extras: list[str]
) -> NoReturn:
    """Refuse arguments no option takes, in the words of the command they were given to.

    argparse's own refusal comes from the top-level parser: it shows ``pathfinder COMMAND``'s
    usage, not the command's, and leaves a typo (``--seeds`` for ``--seed``) to be guessed.
    """
    sub = _subparser(parser, getattr(args, "command", None))
    target = sub or parser
    message = f"unrecognized arguments: {' '.join(extras)}"
    options = [o for a in target._actions for o in a.option_strings if o.startswith("--")]
    for extra in extras:
        if not extra.startswith("-"):
            continue
        close = difflib.get_close_matches(extra.split("=", 1)[0], options, n=1, cutoff=0.6)
        if close:
            message += f" (did you mean {close[0]}?)"
            break
    target.error(message)


def _subparser(
    parser: argparse.ArgumentParser, command: str | None
) -> argparse.ArgumentParser | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            return action.choices[command]
    return None


def main(argv: Sequence[str] | None = None) -> int:
    # Imported here, not above: ``entry`` sets up the collector before the heavy imports.
    from pydantic import ValidationError

    from pathfinder.maze.model import MazeError

    parser = build_parser(argv)
    args, extras = parser.parse_known_args(argv)
    if extras:
        _unrecognised(parser, args, extras)
    if _usual_gc_thresholds is not None and args.command not in _HEADLESS_COMMANDS:
        gc.set_threshold(*_usual_gc_thresholds)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2
    try:
        if args.command in _HEADLESS_COMMANDS:
            from pathfinder.runtime.event_loop import use_fast_loop

            use_fast_loop()
        return int(args.handler(args) or 0)
    except ValidationError as exc:  # an option's value a settings model refused
        print(f"pathfinder: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except (MazeError, UsageError) as exc:
        print(f"pathfinder: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def one_line(exc: Any) -> str:
    """A pydantic ``ValidationError`` as the option that was wrong: ``--port 70000: ...``.

    pydantic's own text is four lines with a link; a command line error is one.
    A top-level field is named as the option that sets it (``cycle_ms`` is
    ``--cycle-ms``), a nested one by its dotted path.
    """
    parts = []
    for error in exc.errors():
        loc = [str(p) for p in error.get("loc", ())]
        name = "--" + loc[0].replace("_", "-") if len(loc) == 1 else ".".join(loc) or "value"
        given = error.get("input")
        shown = f" {given!r}" if isinstance(given, str) else f" {given}"
        if isinstance(given, dict | list) or len(shown) > 40:
            shown = ""
        parts.append(f"{name}{shown}: {error['msg']}")
    return "; ".join(parts)


def entry() -> int:
    """``main`` for a process of its own: the console script and ``python -m pathfinder``.

    Its collector runs less often while it starts (``_START_UP_GC_THRESHOLDS``),
    and numpy starts no BLAS threads (``_BLAS_THREADS``).
    The process ends right after, and the interpreter's last garbage collection
    would walk every object still alive (pydantic's schemas, numpy: ≈ 40 ms of
    a short run's shut-down).  Frozen objects are skipped by it; streams are
    still flushed and atexit handlers still run.  The headless commands skip
    pydantic's plugin search and end the process as soon as they are done
    (``_end_process``).  Not in ``main``, which tests call many times in one process.
    """
    global _usual_gc_thresholds
    for name, value in _BLAS_THREADS.items():
        os.environ.setdefault(name, value)  # before anything imports numpy
    headless = _command_named(None) in _HEADLESS_COMMANDS
    if headless:
        _without_pydantic_plugins()  # before pydantic builds its first model
    _usual_gc_thresholds = gc.get_threshold()
    gc.set_threshold(*_START_UP_GC_THRESHOLDS)
    try:
        code = main()
    except SystemExit as exc:  # --help, or argparse refusing an option
        if not headless or not (exc.code is None or isinstance(exc.code, int)):
            raise
        code = 0 if exc.code is None else int(exc.code)
    finally:
        gc.freeze()
    if headless:
        _end_process(code)
    return code


def _without_pydantic_plugins() -> None:
    """Let pydantic skip its plugin search, unless the user chose which plugins to load.

    Only pydantic's documented switch is used (its loader module is still
    imported): a private stand-in would save ≈ 9 ms more, but would break every
    run the day pydantic changes that module.
    """
    os.environ.setdefault(_PYDANTIC_PLUGINS_VAR, "__all__")


def _end_process(code: int) -> None:
    """End a headless command's process now: its output is out and its files are closed.

    The interpreter's own shut-down (tearing down every module, the event
    loop's leftovers, numpy's and pydantic's objects) costs ≈ 6–10 ms of a
    short run and changes nothing a user sees.  The atexit handlers still run
    and both streams are flushed first; with a thread still running, or a
    stream that cannot be flushed (a closed pipe), the interpreter ends as usual.
    """
    if threading.active_count() > 1:
        return
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        return
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(entry())
