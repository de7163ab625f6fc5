"""Issue 11, Major 5: no configuration value can make the robot drive blind or backwards, and a
non-finite wheel target never becomes a motor command."""

from __future__ import annotations

import asyncio
import math
import random
from pathlib import Path
from typing import Any

import pytest
from link_support import ScriptedRobot, wait_until
from pydantic import BaseModel, ValidationError

from pathfinder.agent.motion import SlewLimiter, WheelTargets
from pathfinder.clock import ManualClock
from pathfinder.errors import UsageError
from pathfinder.link.config import LinkConfig
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.wire_messages import Motors
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.run_config import RunConfig


def numeric_fields(model: type[BaseModel], prefix: str = "") -> list[tuple[str, Any]]:
    out = []
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            out.extend(numeric_fields(annotation, f"{path}."))
        elif annotation in (int, float) or str(annotation) in ("float | None",):
            out.append((path, info))
    return out


def with_value(path: str, value: object) -> dict[str, Any]:
    data: dict[str, Any] = {}
    node = data
    *parents, leaf = path.split(".")
    for part in parents:
        node = node.setdefault(part, {})
    node[leaf] = value
    return data


FIELDS = numeric_fields(RunConfig)


def test_the_walk_finds_the_fields() -> None:
    names = {p for p, _ in FIELDS}
    assert {"motion.cruise", "ir.min_range_cm", "robot.wheel_base_m", "arena.cell_m"} <= names
    assert len(FIELDS) > 80


@pytest.mark.parametrize(("path", "info"), FIELDS, ids=[p for p, _ in FIELDS])
def test_every_number_is_finite_and_bounded(path: str, info: Any) -> None:
    bounds = {type(m).__name__ for m in info.metadata}
    assert bounds & {"Le", "Lt"} and bounds & {"Ge", "Gt"}, f"{path} has no range"
    for bad in (math.nan, math.inf, -math.inf, 1e308):
        with pytest.raises(ValidationError) as error:
            RunConfig.model_validate(with_value(path, bad))
        assert ".".join(map(str, error.value.errors()[0]["loc"])) == path


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        ("[motion]\ncruise = nan\n", "motion.cruise: must be a finite number, not nan"),
        ("[motion]\ncruise = -45\n", "motion.cruise: must be greater than 0, not -45"),
        ("[motion]\nrotate_max = -28\n", "motion.rotate_max: must be greater than 0, not -28"),
        ("[filter]\nir_max_cm = 9\n", "filter.ir_max_cm (9.0) must exceed ir.min_range_cm (10.0)"),
        ("[motion]\nmin_drive = 50\ncruise = 40\n", "motion.min_drive (50.0) must be <="),
        ("[survey]\nside_window_m = [0.2, 0.1]\n", "survey.side_window_m"),
        (
            "[arena]\nwall_thickness_m = 0.1\ncell_m = 0.08\n",
            "arena.wall_thickness_m (0.1) must be <",
        ),
        ("[arena]\narea_size_m = 0.44\n", "arena.area_size_m (0.44) must fit inside a cell"),
    ],
)
def test_a_bad_file_is_a_load_error_naming_the_field(
    tmp_path: Path, toml: str, message: str
) -> None:
    path = tmp_path / "run.toml"
    path.write_text(toml)
    with pytest.raises(UsageError) as error:
        load_run_config(path)
    assert message in str(error.value)


def test_a_non_finite_target_is_zero_never_full_speed() -> None:
    assert WheelTargets(math.nan, 30.0).clamped() == WheelTargets(0.0, 30.0)
    assert WheelTargets(math.inf, -math.inf).clamped() == WheelTargets(0.0, 0.0)
    assert WheelTargets(250.0, -250.0).clamped() == WheelTargets(100.0, -100.0)


def test_the_slew_limiter_counts_non_finite_targets_and_sends_zero() -> None:
    slew = SlewLimiter(5.0)
    assert slew.update(WheelTargets(math.nan, math.nan)) == (0, 0)
    assert slew.update(WheelTargets(math.inf, 10.0)) == (0, 5)
    assert slew.non_finite == 2
    assert slew.update(WheelTargets(10.0, 10.0)) == (5, 8) and slew.non_finite == 2


async def test_the_serial_link_sends_zero_for_a_non_finite_speed_and_counts_it() -> None:
    robot = ScriptedRobot()
    conn = SerialConnection(robot.path, LinkConfig(), ManualClock(100.0), rng=random.Random(3))
    try:
        await asyncio.wait_for(conn.connect(), 3)
        await conn.send_motors(math.nan, 40)
        await conn.send_motors(20, math.inf)
        await wait_until(lambda: len(robot.of(Motors)) >= 2)
        assert robot.of(Motors)[-2:] == [Motors(0, 40, 200), Motors(20, 0, 200)]
        assert conn.status().counters["tx_nonfinite"] == 2
    finally:
        await conn.close()
        robot.close()
