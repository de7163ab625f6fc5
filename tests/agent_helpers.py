"""Small builders for behaviour and agent unit tests."""

from __future__ import annotations

from pathfinder.agent.behaviours.blackboard import Context, Phase
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.sensor_filters import Perception
from pathfinder.config import ArenaConfig, IRModelConfig, RobotConfig
from pathfinder.robots.mr32 import MR32Observer
from pathfinder.testing.mock import blank_frame
from pathfinder.types import Cell, EdgeState, Heading, Pose

GEOMETRY = ArenaConfig()
CELL = GEOMETRY.cell_m
_BLANK = MR32Observer(RobotConfig(), IRModelConfig())(blank_frame())


def centre(cell: Cell) -> tuple[float, float]:
    return GEOMETRY.centre(cell)


def perception(
    pose: Pose, ir_cm=(70.0, 70.0, 70.0), *, black: bool = False, t: float = 0.0
) -> Perception:
    return Perception(
        t=t,
        received_s=t,
        pose=pose,
        pose_avg=pose,
        ir_cm=tuple(ir_cm),
        ir_latest_cm=tuple(ir_cm),
        ground=(1.0 if black else 0.0,) * 5,
        black=black,
        status=1,
        offset_seq=0,
        observation=_BLANK,
        left_cm=ir_cm[0],
        front_cm=ir_cm[1],
        right_cm=ir_cm[2],
    )


def context(
    pose: Pose,
    *,
    ir_cm=(70.0, 70.0, 70.0),
    black: bool = False,
    phase: Phase = Phase.SEARCHING,
    size: tuple[int, int] = (3, 3),
    start: Cell = (0, 0),
    config: AgentConfig | None = None,
) -> Context:
    gmap = GridMap(size[0], size[1], start)
    ctx = Context(config or AgentConfig(), gmap, pose=pose, phase=phase)
    ctx.perception = perception(pose, ir_cm, black=black)
    return ctx


def at(cell: Cell, heading: Heading, dx: float = 0.0, dy: float = 0.0) -> Pose:
    x, y = centre(cell)
    return Pose(x + dx, y + dy, heading.angle)


def open_all(gmap: GridMap) -> None:
    for cell in gmap.cells():
        gmap.visit(cell)
        for side in Heading:
            if gmap.contains(side.step(cell)):
                gmap.set_connection(cell, side, EdgeState.FREE, 3)
