"""The CiberRato simulator's robot in its PathFinder labs: every fact about it, held once.

Four IR sensors (we register them at 0°, +90°, −90° and 180°, so a stop
sees every side of its cell), each the nearest obstacle in a ±30° cone; one
target sensor; no encoders (pose from the commands sent and the compass);
motor powers ±0.15; 50 ms cycles.  Its lab is a scale model of the Path
Finder arena: a cell is 2 lab units, which we take as the competition's
45 cm, so one unit (a robot diameter) is 22.5 cm.

The physics (``ciberrato/physics.py``), the protocol, the emulator, the lab
reader (``maze/lab_xml.py``) and the connection read these; the agent gets
them through ``ROBOT.agent_config``.
"""

from __future__ import annotations

from typing import Any

from pathfinder.config import (
    ArenaConfig,
    IRModelConfig,
    IRSensorConfig,
    PoseSource,
    RobotConfig,
)
from pathfinder.robots.robot import Config, Robot

UNITS_PER_CELL = 2  # lab units per labyrinth cell
UNIT_M = 0.45 / UNITS_PER_CELL  # metres per lab unit
ROBOT_RADIUS = 0.5  # units: the robot is one unit across
MOTOR_LIMIT = 0.15  # units per cycle at full power, per wheel; the simulator clamps to ±this
CYCLE_MS = 50  # the simulator's cycle: its physics is per cycle
WALL_HALF = 0.1  # units: walls are 0.2 thick about the grid lines
IR_CONE_DEG = 30.0  # each IR value is the nearest obstacle within ±30°
IR_SENSOR_COUNT = 4
DEFAULT_IR_ANGLES: tuple[float, float, float, float] = (0.0, 60.0, -60.0, 180.0)
"""The simulator's mount angles (degrees from the heading) when a registration names none."""
IR_ANGLES = (("front", 0.0), ("left", 90.0), ("right", -90.0), ("back", 180.0))
TARGET_RADIUS = 1.0  # units: PathFinder labs' target discs (Radius 1)

# The simulator's default parameters (what a reply that omits them means, and what
# our emulator announces unless told otherwise).
MOTORS_NOISE = 1.5  # σ of the motor gain, percent
OBSTACLE_NOISE = 0.1  # σ added to an IR value (1/d)
COMPASS_NOISE = 2.0  # σ of the compass, degrees
GPS_LIN_NOISE = 0.5  # σ of GPS X and Y, units
COLLISION_PENALTY = 2.0  # score lost per collision, with a wall or a robot


def robot() -> RobotConfig:
    u = UNIT_M
    radius = ROBOT_RADIUS * u
    return RobotConfig(
        name="ciberrato",
        pose_source=PoseSource.commands_and_compass,
        command_max=MOTOR_LIMIT,
        ground_sensors=1,
        wheel_base_m=2 * radius,
        body_radius_m=radius,
        max_speed_mps=MOTOR_LIMIT * u / (CYCLE_MS / 1000.0),
        cycle_ms=CYCLE_MS,
        physics_ms=CYCLE_MS,
        motor_lag=0.5,  # each cycle an output goes halfway to its input
        motor_model_ms=CYCLE_MS,
        ir_sensors=tuple(
            IRSensorConfig(
                name=name,
                angle_deg=angle,
                radius_m=radius,
                beam_half_angle_deg=IR_CONE_DEG,
            )
            for name, angle in IR_ANGLES
        ),
        ground_sensor_forward_m=0.0,  # the target sensor looks at the centre
        ground_sensor_spacing_m=0.0,
    )


def arena() -> ArenaConfig:
    u = UNIT_M
    reach = TARGET_RADIUS - ROBOT_RADIUS  # the target sensor fires within this of its centre
    return ArenaConfig(
        cell_m=UNITS_PER_CELL * u,
        wall_thickness_m=2 * WALL_HALF * u,
        area_size_m=2 * reach * u,
        outer_wall_inset_m=0.0,  # the lab's border is its edge, not a wall about the line
    )


# Side sensors at ±90° read the side walls 9 cm off at a cell centre: the reflex
# must not take that for a crash, and the stopped look's thresholds sit lower.
BEHAVIOURS = dict(
    avoid_front_cm=3.0,
    avoid_side_cm=2.5,
    avoid_release_cm=1.0,
    # Its side sensors see a cell's side walls only from inside it: drive on through
    # and let them look in passing, rather than stop in every cell.
    explore_past_sides=True,
    # Scored by the distance left to the start point (4.5 cm a point on the default
    # lab): the final approach ends nearer it than the MR32's, which only must stop on
    # its start square.
    home_precision_m=0.005,
    home_lateral_m=0.015,
    home_settle_cycles=3,
)
# Three votes for every side (no sure votes, survey.sure_samples): alone in a lab two sure
# votes saved 11 % of the median cycles, but with company (five robots, our 8 x 5 lab, seeds 1-12)
# robots met every figure 33 times of 60 against 43, with 27 walls where the lab has none
# against 9: a robot standing on a side's line reads exactly like its wall.
SURVEY = dict(front_wall_cm=20.0, front_free_cm=28.0, sure_samples=3)
# Corridors are 40.5 cm between faces for a 22.5 cm robot (MR32: 43 for 20): 9 cm a
# side.  Its wheels never slip and the motor lag is the only limit on braking: a steep
# slew planned with nearly all of it stops from cruise in about 8 cm, so the robot
# brakes late enough for the cone looks, which decide only near a centre, to let it
# drive on.  Measured on 48 runs of our own labs (bench_ciberrato_runs): faster turns
# in place (rotate_max 80) or abrupt stops (slew 40) cost collisions and lost looks.
MOTION = dict(
    corner_speed=55.0,
    cruise=85.0,
    slew_step=25.0,
    brake_share=0.9,
    turn_lead_s=0.05,  # the lag halves the output each 50 ms cycle: ω·50 ms still to turn
    # Its known routes stay on quarter arcs: on a diagonal its 22.5 cm body would pass the
    # 4.5 cm posts about 1.5 cm clear (the MR32's 20 cm body passes the 2 cm posts 4.5 cm clear).
    known_route={"diagonals": False},
)
# Its heading comes from the compass (the dead reckoner fuses it), so the odometry has
# no steady drift per metre to learn: wheels that never slip, motor noise that averages.
LOCALISER = dict(learn_drift=False)

ROBOT = Robot(
    name="ciberrato",
    config=robot(),
    arena=arena(),
    tuned={
        "behaviours": BEHAVIOURS,
        "survey": SURVEY,
        "motion": MOTION,
        "localiser": LOCALISER,
    },
    sections={"robot": robot(), "ir": IRModelConfig(min_range_cm=1.0, max_range_cm=80.0)},
)


def ranked(base: Config, robot_id: int) -> Config:
    """``base`` with the robot's rank among the robots of one arena (its CiberRato id).

    Of two robots held up by each other, the higher rank (the lower id) waits
    longer, so the other gives way first (``obstacles.rank``).  A rank the user
    set is kept.
    """
    config: Any = base  # an AgentConfig or a RunConfig: both have the obstacles section
    obstacles = config.obstacles
    if obstacles.rank != 0:
        return base
    return base.model_copy(update={"obstacles": obstacles.model_copy(update={"rank": robot_id})})
