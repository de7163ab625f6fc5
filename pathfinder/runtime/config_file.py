"""Loading a RunConfig from a TOML or JSON file, with errors that name the file."""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import ValidationError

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
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise UsageError(f"{path}: {where}: {first['msg']}") from None
