"""Each robot's module: its facts once, and the agent settings a source brings with its robot."""

from __future__ import annotations

import math

from pathfinder.arena import Arena
from pathfinder.ciberrato.config import ClientConfig
from pathfinder.ciberrato.physics import IR_APERTURE
from pathfinder.ciberrato.protocol import Actions
from pathfinder.maze.files import load_builtin
from pathfinder.maze.lab_xml import parse_lab, to_lab_xml
from pathfinder.robots import ciberrato
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import CiberRatoSource, SerialSource, SimSource
from pathfinder.types import Heading


def test_a_simulated_or_serial_mr32_keeps_the_users_configuration():
    config = RunConfig()
    sim = SimSource(load_builtin("5x5-small"))
    assert sim.agent_config(config) is config
    assert SerialSource("/dev/null").agent_config(config) is config


def test_a_ciberrato_source_brings_its_robot_and_its_rank():
    source = CiberRatoSource(
        ClientConfig(robot_id=3), Arena(14, 7, (0, 0), Heading.E, ciberrato.ROBOT.arena)
    )
    config = source.agent_config(RunConfig())
    assert config.robot == ciberrato.ROBOT.config and config.robot.name == "ciberrato"
    assert config.obstacles.rank == 3  # the higher id gives way (docs/ciberrato.md)
    assert config.motion.cruise == ciberrato.MOTION["cruise"]
    assert config.survey.front_wall_cm == ciberrato.SURVEY["front_wall_cm"]


def test_the_users_own_settings_win_over_the_robots():
    mine = RunConfig().model_copy(
        update={"motion": RunConfig().motion.model_copy(update={"cruise": 70.0})}
    )
    assert ciberrato.ROBOT.agent_config(mine).motion.cruise == 70.0


def test_the_ciberrato_robot_keeps_its_known_routes_on_arcs_and_the_rest_of_the_profile():
    """Its body would pass the posts of a diagonal about 1.5 cm clear: no diagonals.

    A nested section (``motion.known_route``) changes only the field the robot
    names; the rest of the known-route profile stays the default one.
    """
    known = ciberrato.ROBOT.agent_config(RunConfig()).motion.known_route
    assert known.diagonals is False
    assert known.model_dump(exclude={"diagonals"}) == RunConfig().motion.known_route.model_dump(
        exclude={"diagonals"}
    )


def test_the_physics_the_protocol_and_the_lab_reader_read_the_robots_facts():
    assert math.radians(ciberrato.IR_CONE_DEG) == IR_APERTURE
    assert Actions(1.0, -1.0).left == ciberrato.MOTOR_LIMIT  # clamped at the motor limit
    maze = load_builtin("5x5-small")
    lab, grid = to_lab_xml(maze)
    assert f'Width="{ciberrato.UNITS_PER_CELL * maze.width}"' in lab
    back = parse_lab(lab, grid, source="lab.xml", grid_source="grid.xml", name=maze.name)
    assert (back.width, back.horizontal, back.vertical) == (
        maze.width,
        maze.horizontal,
        maze.vertical,
    )


def test_the_ciberrato_robot_decides_every_side_on_three_votes():
    """Two sure votes cost its five-robot runs honesty (walls where the lab has none, read
    off robots standing on a side's line): it keeps three, the MR32 takes two sure ones."""
    survey = ciberrato.ROBOT.agent_config(RunConfig()).survey
    assert survey.sure_samples >= survey.min_samples == 3
    assert RunConfig().survey.sure_samples == 2
