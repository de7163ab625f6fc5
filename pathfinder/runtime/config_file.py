"""Loading a RunConfig from a TOML or JSON file, with errors that name the file.

Every mistake in the file is reported at once (a tuner fixing one per run would
start four runs for four typos), each with the line it is on where the file
says it, and an unknown key with the nearest known one.  The wording is ours,
not pydantic's: "did you mean motion.cruise?" rather than "Extra inputs are not
permitted".
"""

from __future__ import annotations

import difflib
import json
import re
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from pathfinder.errors import UsageError
from pathfinder.limits import MAX_CONFIG_FILE_BYTES, TooLarge, read_capped
from pathfinder.runtime.run_config import RunConfig


def load_run_config(path: str | Path) -> RunConfig:
    path = Path(path)
    kind = "JSON" if path.suffix == ".json" else "TOML"
    try:
        raw = read_capped(path, MAX_CONFIG_FILE_BYTES)
    except TooLarge:
        raise UsageError(
            f"{path}: larger than the maximum configuration file of {MAX_CONFIG_FILE_BYTES} bytes"
        ) from None
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the configuration: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8").removeprefix("\ufeff")  # editors on Windows add a BOM
    except UnicodeDecodeError as exc:
        raise UsageError(
            f"{path}: not a text file (byte {exc.start} is not UTF-8); expected {kind}"
        ) from None
    import tomllib  # here: a run without a configuration file never parses TOML (start-up)

    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UsageError(f"{path}: not valid {kind}: {exc}") from None
    except RecursionError:
        raise UsageError(f"{path}: not valid {kind}: nested too deeply") from None
    if not isinstance(data, dict):
        raise UsageError(f"{path}: the configuration must be a {kind} object of sections")
    try:
        return RunConfig.model_validate(data)
    except ValidationError as exc:
        problems = config_problems(exc, RunConfig, text if kind == "TOML" else None)
        count = f"{len(problems)} mistakes" if len(problems) > 1 else "a mistake"
        raise UsageError(
            f"{path}: {count} in the configuration:\n"
            + "\n".join(f"  {path}{line}" for line in problems)
        ) from None


def config_problems(exc: ValidationError, model: type[BaseModel], toml: str | None) -> list[str]:
    """One line per mistake: ``:LINE: key: what is wrong`` (the line where the TOML says)."""
    found: list[tuple[int, str]] = []
    for error in exc.errors():
        loc = tuple(str(p) for p in error["loc"])
        key = ".".join(loc) + ": " if loc else ""  # a check across fields names its own
        line = _toml_line(toml, loc) if toml is not None and loc else None
        where = f":{line}" if line is not None else ""
        found.append((line or 1 << 30, f"{where}: {key}{_explain(error, model, loc)}"))
    return [text for _line, text in sorted(found, key=lambda item: item[0])]


def _explain(error: Any, model: type[BaseModel], loc: tuple[str, ...]) -> str:
    kind, value = error["type"], error.get("input")
    if kind == "extra_forbidden":
        known = _keys_at(model, loc[:-1])
        near = difflib.get_close_matches(loc[-1], known, n=1, cutoff=0.6)
        prefix = ".".join(loc[:-1])
        if near:
            return f"unknown key; did you mean {prefix + '.' if prefix else ''}{near[0]}?"
        return "unknown key" + (f" (known here: {', '.join(sorted(known))})" if known else "")
    if kind == "missing":
        return "required, but missing"
    message = str(error["msg"])
    message = message.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    message = re.sub(r"^Input should be\b", "must be", message)
    for theirs, ours in _PLAIN_WORDS:
        message = message.replace(theirs, ours)
    message = re.sub(r"^Input\b", "the value", message)
    if isinstance(value, str | int | float | bool):
        message += f", not {value!r}"
    return message


_PLAIN_WORDS = (
    ("a valid number, unable to parse string as a number", "a number"),
    ("a valid integer, got a number with a fractional part", "a whole number"),
    ("a valid integer, unable to parse string as an integer", "a whole number"),
    ("a valid boolean, unable to interpret input", "true or false"),
    ("a valid dictionary or instance of", "a section of"),
)


def _keys_at(model: type[BaseModel], path: tuple[str, ...]) -> list[str]:
    """The keys the model takes at this path of sections (none past a non-model field)."""
    for part in path:
        field = model.model_fields.get(part)
        annotation = field.annotation if field is not None else None
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return list(model.model_fields)


def _toml_line(text: str, loc: tuple[str, ...]) -> int | None:
    """The line number of ``loc``'s key in a TOML text: under its ``[section]`` header, or
    as a dotted key; None when the file does not say it in a way this finds."""
    *sections, key = loc
    header = ".".join(sections)
    current = ""
    key_re = re.compile(rf"^\s*(?:\"{re.escape(key)}\"|{re.escape(key)})\s*=")
    dotted_re = re.compile(rf"^\s*{re.escape('.'.join(loc))}\s*=")
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        m = re.match(r"^\[\s*([^\]]+?)\s*\]", stripped)
        if m and not stripped.startswith("[["):
            current = m.group(1).replace(" ", "")
            continue
        if current == header and key_re.match(raw):
            return number
        if current == "" and dotted_re.match(raw):
            return number
    if header:  # the whole section is wrong (e.g. not a table): its header's line
        for number, raw in enumerate(text.splitlines(), start=1):
            if raw.strip().replace(" ", "") == f"[{header}]":
                return number
    return None
