"""The robot profiles that ship, and the agent settings each one needs.

A profile (``RobotConfig``) is what the agent assumes about the robot it
drives; ``agent_config`` puts one into an ``AgentConfig`` together with the
few agent thresholds that depend on the robot's build (where its sensors sit
decides what a wall at the cell's side reads).

* ``mr32`` — the MR32 of the paper: three narrow Sharp IR sensors (left and
  right at ±45°), five line sensors, wheel odometry, 40 ms cycles.
* ``ciberrato`` — the CiberRato simulator's robot in its PathFinder labs:
  four IR sensors (we register them at 0°, +90°, −90° and 180°, so a stop
  sees every side of its cell), each the nearest obstacle in a ±30° cone; one
  target sensor; no encoders (pose from the commands sent and the compass);
  motor powers ±0.15; 50 ms cycles.  Its lab is a scale model of the Path
  Finder arena: a cell is 2 lab units, which we take as the competition's
  45 cm, so one unit (a robot diameter) is 22.5 cm.
"""

from __future__ import annotations

from pathfinder.config import (
    ArenaConfig,
    IRModelConfig,
    IRSensorConfig,
    PoseSource,
    RobotConfig,
)

CIBERRATO_UNITS_PER_CELL = 2.0  # lab units per labyrinth cell
CIBERRATO_UNIT_M = 0.45 / CIBERRATO_UNITS_PER_CELL  # metres per lab unit
CIBERRATO_ROBOT_RADIUS = 0.5  # units: the robot is one unit across
CIBERRATO_MOTOR_LIMIT = 0.15  # units per cycle at full power, per wheel
CIBERRATO_CYCLE_MS = 50  # the simulator's cycle: its physics is per cycle
CIBERRATO_WALL_HALF = 0.1  # units: walls are 0.2 thick about the grid lines
CIBERRATO_IR_CONE_DEG = 30.0  # each IR value is the nearest obstacle within ±30°
CIBERRATO_IR_ANGLES = (("front", 0.0), ("left", 90.0), ("right", -90.0), ("back", 180.0))


def mr32() -> RobotConfig:
    return RobotConfig()


def ciberrato() -> RobotConfig:
    u = CIBERRATO_UNIT_M
    radius = CIBERRATO_ROBOT_RADIUS * u
    return RobotConfig(
        name="ciberrato",
        pose_source=PoseSource.commands_and_compass,
        command_max=CIBERRATO_MOTOR_LIMIT,
        ground_sensors=1,
        wheel_base_m=2 * radius,
        body_radius_m=radius,
        max_speed_mps=CIBERRATO_MOTOR_LIMIT * u / (CIBERRATO_CYCLE_MS / 1000.0),
        cycle_ms=CIBERRATO_CYCLE_MS,
        physics_ms=CIBERRATO_CYCLE_MS,
        motor_lag=0.5,  # each cycle an output goes halfway to its input
        motor_model_ms=CIBERRATO_CYCLE_MS,
        ir_sensors=tuple(
            IRSensorConfig(
                name=name,
                angle_deg=angle,
                radius_m=radius,
                beam_half_angle_deg=CIBERRATO_IR_CONE_DEG,
            )
            for name, angle in CIBERRATO_IR_ANGLES
        ),
        ground_sensor_forward_m=0.0,  # the target sensor looks at the centre
        ground_sensor_spacing_m=0.0,
    )


def ciberrato_arena() -> ArenaConfig:
    u = CIBERRATO_UNIT_M
    reach = 1.0 - CIBERRATO_ROBOT_RADIUS  # the target sensor fires within this of its centre
    return ArenaConfig(
        cell_m=CIBERRATO_UNITS_PER_CELL * u,
        wall_thickness_m=2 * CIBERRATO_WALL_HALF * u,
        area_size_m=2 * reach * u,
    )


PROFILES = {"mr32": mr32, "ciberrato": ciberrato}


def agent_config(profile: str, base: object) -> object:
    """``base`` (an AgentConfig or a RunConfig) set up for ``profile``.

    Only what the build changes is touched; everything else (speeds, strategy,
    budget) stays the user's.
    """
    from pydantic import BaseModel

    assert isinstance(base, BaseModel)

    def tuned(section: BaseModel, **values: float) -> BaseModel:
        """``values`` where the user kept the default (their own settings win)."""
        defaults = type(section)()
        keep = {k: v for k, v in values.items() if getattr(section, k) == getattr(defaults, k)}
        return section.model_copy(update=keep)

    if profile not in PROFILES:
        raise ValueError(f"unknown robot profile {profile!r}; known: {', '.join(PROFILES)}")
    robot = PROFILES[profile]()
    if profile == "mr32":
        return base.model_copy(update={"robot": robot})
    cfg = base
    # Side sensors at ±90° read the side walls 9 cm off at a cell centre: the reflex
    # must not take that for a crash, and the stopped look's thresholds sit lower.
    behaviours = tuned(
        cfg.behaviours,  # type: ignore[attr-defined]
        avoid_front_cm=3.0,
        avoid_side_cm=2.5,
        avoid_release_cm=1.0,
        # Its side sensors see a cell's side walls only from inside it: drive on through
        # and let them look in passing, rather than stop in every cell.
        explore_past_sides=True,
    )
    survey = tuned(cfg.survey, front_wall_cm=20.0, front_free_cm=28.0)  # type: ignore[attr-defined]
    # Corridors are 40.5 cm between faces for a 22.5 cm robot (MR32: 43 for 20): 9 cm a
    # side.  Its wheels never slip and the motor lag is the only limit on braking: a steep
    # slew planned with nearly all of it stops from cruise in about 8 cm, so the robot
    # brakes late enough for the cone looks, which decide only near a centre, to let it
    # drive on.  Measured on 48 runs of our own labs (bench_ciberrato_runs): faster turns
    # in place (rotate_max 80) or abrupt stops (slew 40) cost collisions and lost looks.
    motion = tuned(
        cfg.motion,  # type: ignore[attr-defined]
        corner_speed=55.0,
        cruise=85.0,
        slew_step=25.0,
        brake_share=0.9,
        turn_lead_s=0.05,  # the lag halves the output each 50 ms cycle: ω·50 ms still to turn
    )
    # Its heading comes from the compass (the dead reckoner fuses it), so the odometry has
    # no steady drift per metre to learn: wheels that never slip, motor noise that averages.
    localiser = tuned(cfg.localiser, learn_drift=False)  # type: ignore[attr-defined]
    ir = IRModelConfig(min_range_cm=1.0, max_range_cm=80.0)
    return base.model_copy(
        update={
            "robot": robot,
            "ir": ir,
            "behaviours": behaviours,
            "survey": survey,
            "motion": motion,
            "localiser": localiser,
        }
    )


def ranked(base: object, robot_id: int) -> object:
    """``base`` with the robot's rank among the robots of one arena (its CiberRato id).

    Of two robots held up by each other, the higher rank (the lower id) waits
    longer, so the other gives way first (``obstacles.rank``).  A rank the user
    set is kept.
    """
    from pydantic import BaseModel

    assert isinstance(base, BaseModel)
    obstacles = base.obstacles  # type: ignore[attr-defined]
    if obstacles.rank != 0:
        return base
    return base.model_copy(update={"obstacles": obstacles.model_copy(update={"rank": robot_id})})
