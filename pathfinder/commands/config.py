"""``pathfinder config``: print the default agent configuration as commented TOML.

``pathfinder config > agent.toml``, edit, then ``pathfinder run --config agent.toml``.
Every value carries its documented default and the reason for it.
"""

from __future__ import annotations

import argparse
import json
from enum import Enum

from pydantic import BaseModel

from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.run_config import RunConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "config", help="print the agent configuration as commented TOML", description=__doc__
    )
    p.add_argument(
        "--config", metavar="FILE", help="show this file's configuration instead of the defaults"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of TOML")
    p.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    config = load_run_config(args.config) if args.config else RunConfig()
    if args.json:
        print(json.dumps(config.model_dump(mode="json"), indent=2))
    else:
        print(to_toml(config), end="")
    return 0


def _value(v: object) -> str:
    if isinstance(v, Enum):
        v = v.value
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)


def to_toml(model: BaseModel, prefix: str = "") -> str:
    """A TOML document of ``model``: scalars first, then one table per sub-model."""
    lines: list[str] = []
    tables: list[str] = []
    for name, field in type(model).model_fields.items():
        value = getattr(model, name)
        key = f"{prefix}{name}"
        if isinstance(value, BaseModel):
            tables.append(f"\n[{key}]\n" + to_toml(value, f"{key}."))
        elif isinstance(value, tuple) and value and isinstance(value[0], BaseModel):
            for item in value:
                tables.append(f"\n[[{key}]]\n" + to_toml(item, f"{key}."))
        else:
            if field.description:
                lines.append(f"# {field.description}")
            # TOML has no null: an unset option is shown commented out
            lines.append(f"# {name} = (unset)" if value is None else f"{name} = {_value(value)}")
    return "\n".join(lines) + ("\n" if lines else "") + "".join(tables)
