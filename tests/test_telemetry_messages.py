"""The telemetry a run publishes is what ``pathfinder.telemetry.messages`` declares."""

from __future__ import annotations

from typing import Any, get_type_hints, is_typeddict

from pathfinder.maze.files import load_builtin
from pathfinder.recording.mcap_schemas import SCHEMAS
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import MESSAGES


def mismatches(message: dict[str, Any], declared: type, where: str) -> list[str]:
    """Fields missing from or not declared in ``message``, nested TypedDicts included."""
    hints = get_type_hints(declared)
    required = declared.__required_keys__  # type: ignore[attr-defined]
    out = [f"{where}: {k} missing" for k in sorted(required - message.keys())]
    out += [f"{where}: {k} not declared" for k in sorted(message.keys() - hints.keys())]
    for key, tp in hints.items():
        if is_typeddict(tp) and isinstance(message.get(key), dict):
            out += mismatches(message[key], tp, f"{where}.{key}")
    return out


async def test_every_published_message_has_exactly_the_declared_fields():
    hub = TelemetryHub()
    sub = hub.subscribe(maxsize=1_000_000)
    summary = await headless_run(SimSource(load_builtin("tiny-3x2"), seed=1), RunConfig(), hub)
    assert summary["outcome"] == "home"
    assert summary["ciberrato"] is None  # no scoring simulator behind our own
    seen: dict[str, int] = {}
    problems: list[str] = []
    while (message := sub.get_nowait()) is not None:
        kind = message["type"]
        seen[kind] = seen.get(kind, 0) + 1
        assert kind in MESSAGES, f"undeclared message type {kind!r}"
        problems += mismatches(message, MESSAGES[kind], kind)
    assert not problems, "\n".join(sorted(set(problems)))
    assert {"robot", "sensors", "arbiter", "motors", "map", "log", "link"} <= seen.keys()
    assert seen["robot"] == 1 and seen["summary"] == 1 and "competition" not in seen


def test_the_mcap_schemas_follow_the_declarations():
    assert SCHEMAS.keys() == MESSAGES.keys()
    sensors = SCHEMAS["sensors"]["properties"]
    # the raw record is the source's own (the MR32's frame, CiberRato's Measures): open
    assert sensors["raw"] == {"type": "object", "additionalProperties": {}}
    ir_cm = sensors["filtered"]["properties"]["ir_cm"]  # keyed by the profile's sensor names
    assert ir_cm["additionalProperties"] == {"anyOf": [{"type": "number"}, {"type": "null"}]}
    robot = SCHEMAS["robot"]["properties"]
    assert robot["sensors"]["items"]["properties"].keys() == {"name", "angle_deg", "unit"}
    leds = SCHEMAS["competition"]["properties"]["leds"]["properties"]
    assert leds.keys() == {"visiting", "returning", "end"}
    assert sensors["filtered"]["properties"]["odometry"]["properties"].keys() == {"x", "y", "theta"}
    arbiter = SCHEMAS["arbiter"]["properties"]
    assert arbiter["true_pose"]["anyOf"][1] == {"type": "null"}
    assert arbiter["tests"] == {"type": "object", "additionalProperties": {"type": "boolean"}}
