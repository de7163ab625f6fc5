"""The final approach onto the start point, and the outer walls' faces it is measured from.

CiberRato scores the distance still left to the start point when the EndLed comes
(1 point per 1 % of the way home: 4.5 cm on the default lab).  Before the final
approach the robot finished about 3 cm short of its start point (a route ends within
``motion.arrive_m`` and the motors' lag stops it early), and a start cell on the
lab's border added as much again: the border is the lab's edge, not a wall centred
on the grid line, so its ranges read 2.25 cm long.
"""

from __future__ import annotations

import math

import pytest
from agent_helpers import at, context

from pathfinder.agent.behaviours.blackboard import Phase
from pathfinder.agent.behaviours.stop_at_starting_position import StopAtStartingPosition
from pathfinder.agent.config import AgentConfig
from pathfinder.agent.gridmap import GridMap
from pathfinder.agent.localiser import Localiser, cast_known
from pathfinder.agent.motion import STOP, Motion, creep_onto
from pathfinder.config import ArenaConfig
from pathfinder.maze.files import resolve_maze
from pathfinder.robots.ciberrato import ROBOT as CIBERRATO
from pathfinder.robots.ciberrato import UNIT_M, UNITS_PER_CELL
from pathfinder.types import EdgeState, Heading, Pose

CIBERRATO_CONFIG = CIBERRATO.agent_config(AgentConfig())


def _home_ctx(pose: Pose, config: AgentConfig | None = None):
    return context(pose, phase=Phase.RETURNING, config=config)


@pytest.mark.parametrize("config", [AgentConfig(), CIBERRATO_CONFIG], ids=["mr32", "ciberrato"])
def test_a_robot_short_of_its_start_point_creeps_onto_it_before_it_finishes(config):
    b = StopAtStartingPosition()
    ctx = _home_ctx(at((0, 0), Heading.S, dy=0.03), config)  # 3 cm short, facing south
    assert b.test(ctx)
    b.initialise(ctx)
    ctx.still_cycles = 5
    t = b.execute(ctx)
    assert t.left > 0 and t.right > 0  # forwards, on towards the point
    assert b.state is StopAtStartingPosition.State.APPROACHING
    assert ctx.phase is Phase.RETURNING  # not done: the robot is not on it yet
    ctx.pose = at((0, 0), Heading.S, dy=0.002)  # there now, just stopping
    ctx.still_cycles = 0
    assert b.execute(ctx) == STOP
    assert b.state is StopAtStartingPosition.State.SETTLING
    assert ctx.phase is Phase.RETURNING  # stands still first: the walls fix the pose
    ctx.still_cycles = config.behaviours.home_settle_cycles
    b.execute(ctx)
    assert ctx.phase is Phase.HOME


def test_a_robot_past_its_start_point_backs_onto_it():
    b = StopAtStartingPosition()
    ctx = _home_ctx(at((0, 0), Heading.S, dy=-0.03), CIBERRATO_CONFIG)
    assert b.test(ctx)
    t = b.execute(ctx)
    assert t.left < 0 and t.right < 0


def test_a_start_point_left_beside_the_robot_is_faced_and_crept_onto():
    b = StopAtStartingPosition()
    cfg = CIBERRATO_CONFIG
    ctx = _home_ctx(at((0, 0), Heading.S, dx=0.03), cfg)  # on it along, 3 cm beside it
    b.execute(ctx)  # the creep along the heading has nothing to do
    assert b.state is StopAtStartingPosition.State.SETTLING
    ctx.still_cycles = cfg.behaviours.home_settle_cycles
    assert b.execute(ctx) == STOP  # settled, and still 3 cm beside it
    t = b.execute(ctx)  # so it faces the point
    assert b.state is StopAtStartingPosition.State.FACING
    assert t.left * t.right < 0  # a turn in place
    assert ctx.phase is Phase.RETURNING


def test_the_final_approach_can_be_turned_off():
    cfg = AgentConfig()
    off = cfg.model_copy(
        update={"behaviours": cfg.behaviours.model_copy(update={"home_approach": False})}
    )
    b = StopAtStartingPosition()
    ctx = _home_ctx(at((0, 0), Heading.S, dy=0.03), off)
    ctx.still_cycles = 1
    assert b.execute(ctx) == STOP
    assert ctx.phase is Phase.HOME  # 3 cm short, as before the approach


def test_an_outer_wall_face_stands_where_the_arena_says():
    """The localiser predicts a CiberRato border wall from the lab's edge, an inner one from
    half a wall off its line."""
    geometry = CIBERRATO.arena
    m = GridMap(3, 3, (0, 1))
    m.visit((0, 1))
    m.set_connection((0, 1), Heading.E, EdgeState.OCCUPIED, 3)
    loc = Localiser(CIBERRATO_CONFIG.localiser, CIBERRATO_CONFIG.robot.ir_sensors, geometry, 10)
    borders = loc.borders(m)
    assert borders[:4] == (0, 3, 0, 3)  # the arena frame: its outer lines are known
    cell, half_t = geometry.cell_m, geometry.wall_thickness_m / 2
    x, y = cell / 2, 1.5 * cell
    west = cast_known(m, cell, half_t, x, y, math.pi, 1.0, 0.0, borders)
    east = cast_known(m, cell, half_t, x, y, 0.0, 1.0, 0.0, borders)
    assert west is not None and west.distance == pytest.approx(cell / 2)
    assert east is not None and east.distance == pytest.approx(cell / 2 - half_t)
    # a robot whose outer walls are like every other wall (the MR32's arena)
    mr32 = Localiser(AgentConfig().localiser, AgentConfig().robot.ir_sensors, ArenaConfig(), 10)
    assert mr32.borders(m)[:4] == (-1, -1, -1, -1)


def test_an_outer_line_is_known_in_the_start_frame_only_once_visits_pin_it():
    loc = Localiser(
        CIBERRATO_CONFIG.localiser, CIBERRATO_CONFIG.robot.ir_sensors, CIBERRATO.arena, 10
    )
    m = GridMap(5, 3, (2, 1), extent=(3, 2))  # a 3 x 2 arena somewhere around its start
    assert loc.borders(m)[:4] == (-1, -1, -1, -1)
    m.visit((0, 1))
    m.visit((0, 2))
    assert loc.borders(m)[:4] == (0, 3, 1, 3)


async def _end_cm(maze, seed: int) -> float:
    from pathfinder.testing.ciberrato_runs import run_on_emulator

    run = await run_on_emulator(maze, seed)
    assert run.summary["outcome"] == "home"
    assert run.summary["collisions"] == 0
    assert run.summary["return_cells"] == maze.shortest_return_length()
    truth = run.connection.truth
    assert truth is not None
    sx, sy = ((maze.start[0] + 0.5) * UNITS_PER_CELL, (maze.start[1] + 0.5) * UNITS_PER_CELL)
    return math.hypot(truth.x - sx, truth.y - sy) * UNIT_M * 100


async def test_a_ciberrato_robot_ends_on_its_start_point():
    """lab-8x8 starts against the west border: before, seed 2 ended 7.0 cm off (1, 3: 5.7,
    5.5), the robot believing itself 3 cm off with its x and y 2 cm wrong from the border."""
    maze = resolve_maze("lab-8x8.xml", None, require_target=True)
    assert await _end_cm(maze, 2) < 1.5


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3, 4])
async def test_a_ciberrato_robot_ends_on_its_start_point_every_seed(seed):
    maze = resolve_maze("lab-8x8.xml", None, require_target=True)
    assert await _end_cm(maze, seed) < 2.0


def _motion() -> Motion:
    cfg = AgentConfig()
    r = cfg.robot
    return Motion.for_robot(
        cfg.motion,
        cycle_s=r.cycle_ms / 1000,
        max_speed_mps=r.max_speed_mps,
        wheel_base_m=r.wheel_base_m,
    )


def test_a_creep_brakes_for_the_point_and_never_crawls_below_what_moves_the_wheels():
    motion = _motion()
    goal = (0.0, 0.0)
    far, _ = creep_onto(Pose(-0.05, 0, 0), goal, 0.0, motion, precision_m=0.005, cap=30)
    near, _ = creep_onto(Pose(-0.007, 0, 0), goal, 0.0, motion, precision_m=0.005, cap=30)
    assert far.left == far.right == 30  # capped
    assert motion.config.min_drive <= near.left < far.left  # slower near it, still moving
    back, _ = creep_onto(Pose(0.03, 0, 0), goal, 0.0, motion, precision_m=0.005, cap=30)
    assert back.left < 0 and back.right < 0  # past it: backwards, no turn
    done = creep_onto(Pose(0.004, 0.02, 0), goal, 0.0, motion, precision_m=0.005, cap=30)
    assert done == (STOP, True)  # along the axis only: what is beside it is not its job
    rolling = creep_onto(
        Pose(-0.01, 0, 0), goal, 0.0, motion, precision_m=0.005, cap=30, speed_mps=0.2
    )
    assert rolling == (STOP, False)  # the lag carries it there: coast
