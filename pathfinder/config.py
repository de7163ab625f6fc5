"""Every tunable number of the robot, the arena, the simulator and the agent.

Defaults come from ``docs/robot-model.md`` (the MR32 board, the paper, and the
CiberRato simulator used by the same course).  Behaviours read these models and
never carry literals of their own, so a user can tune a run from one file.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Any, ClassVar, Final

from pydantic import BaseModel, ConfigDict, Field, model_validator

from pathfinder.types import Cell

FULL_SPEED: Final = 100.0
"""A wheel command at full speed forwards (−FULL_SPEED: backwards): the scale of the agent's
wheel targets, of ``RobotConnection.send_motors`` and of the MR32's MOTORS message.  Each
robot maps it onto its own motors (``RobotConfig.command_max``, ``max_speed_mps``)."""


class ConfigModel(BaseModel):
    """The base of every configuration model: unknown keys are errors, values never change."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    removed: ClassVar[dict[str, str]] = {}
    """Keys an older version had, each with what to do instead: an old file that still
    gives one is told so, rather than "extra inputs are not permitted"."""

    @model_validator(mode="before")
    @classmethod
    def _no_removed_keys(cls, data: Any) -> Any:
        if cls.removed and isinstance(data, dict):
            for key in data:
                if key in cls.removed:
                    raise ValueError(f"{key} was removed: {cls.removed[key]}")
        return data


class PoseSource(StrEnum):
    """Where the robot's pose between wall fixes comes from."""

    odometry = "odometry"  # wheel encoders, reported by the robot (MR32)
    commands_and_compass = "commands_and_compass"  # dead reckoning from the powers sent (CiberRato)


ROLES = ("left", "front", "right")
"""The range sensors every profile names: behaviours and the survey ask for them by role."""


class IRSensorConfig(ConfigModel):
    """One range sensor on the body edge, pointing outwards; behaviours find it by ``name``."""

    name: str = Field(
        pattern=r"^[a-z][a-z0-9_]{0,19}$",
        description="left, front and right are required roles; others (e.g. back) are extra looks",
    )
    angle_deg: float = Field(ge=-180, le=180, description="mounting angle, CCW from straight ahead")
    radius_m: float = Field(
        0.1, ge=0, le=1, description="distance of the sensor from the body centre"
    )
    beam_half_angle_deg: float = Field(
        4.0,
        ge=0,
        le=90,
        description="half-width of the beam; the reading is the nearest obstacle inside it",
    )


class RobotConfig(ConfigModel):
    """The robot profile: everything the agent assumes about the robot it drives.

    The defaults are the MR32 (``robots/mr32.py``); ``pathfinder/robots/`` holds the
    others (``ciberrato``).  Our simulator also builds its MR32 from this model.
    """

    name: str = Field("mr32", pattern=r"^[a-z][a-z0-9_-]{0,39}$", description="the profile's name")
    pose_source: PoseSource = Field(
        PoseSource.odometry,
        description="odometry: the robot reports its pose; commands_and_compass: dead-reckon "
        "it from the motor commands sent, through the motor model, with the compass",
    )
    command_max: float = Field(
        100.0, gt=0, le=1e4, description="the robot's native motor command at full speed"
    )
    ground_sensors: int = Field(5, ge=1, le=16, description="black-floor sensors")

    wheel_base_m: float = Field(0.165, le=2, gt=0, description="wheel-to-wheel distance")
    wheel_diameter_m: float = Field(0.0806, le=1, gt=0, description="nominal wheel diameter")
    ticks_per_rev: int = Field(
        1000, le=1_000_000, gt=0, description="encoder pulses per wheel turn (100 x gear 10)"
    )
    body_radius_m: float = Field(0.1, le=1, gt=0, description="the body is about 20 cm wide")
    max_speed_mps: float = Field(0.63, le=10, gt=0, description="wheel speed at command FULL_SPEED")
    cycle_ms: int = Field(
        40, le=1000, gt=0, description="application loop period (SENSORS frame period)"
    )
    physics_ms: int = Field(10, le=1000, gt=0, description="odometry / physics sub-step period")
    motor_lag: float = Field(
        0.5,
        ge=0,
        lt=1,
        description="first-order lag per motor_model_ms: out = (1-lag)*in + lag*prev",
    )
    motor_model_ms: int = Field(
        50,
        le=1000,
        gt=0,
        description="period motor_lag and motor_sigma are stated for (CiberRato's cycle)",
    )
    ir_sensors: tuple[IRSensorConfig, ...] = (
        IRSensorConfig(name="left", angle_deg=45.0),
        IRSensorConfig(name="front", angle_deg=0.0),
        IRSensorConfig(name="right", angle_deg=-45.0),
    )
    ground_sensor_forward_m: float = Field(
        0.06, ge=-1, le=1, description="line sensors sit ahead of the centre"
    )
    ground_sensor_spacing_m: float = Field(
        0.012, ge=0, le=0.1, description="lateral spacing of the 5 line sensors"
    )

    @model_validator(mode="after")
    def _check(self) -> RobotConfig:
        if self.cycle_ms % self.physics_ms:
            raise ValueError(
                f"robot.cycle_ms ({self.cycle_ms}) must be a multiple of "
                f"robot.physics_ms ({self.physics_ms})"
            )
        names = [s.name for s in self.ir_sensors]
        missing = [role for role in ROLES if role not in names]
        if missing or len(set(names)) != len(names):
            raise ValueError(
                "robot.ir_sensors must name left, front and right once each "
                f"(other names may follow, each once), not {sorted(names)}"
            )
        return self


class IRModelConfig(ConfigModel):
    """The Sharp sensor's response: ``ADC = gain / d_cm + offset``.

    That is the inverse of the paper's law ``d_cm = 6200 / (ADC - 80)``.  The beam's
    width is each sensor's (``IRSensorConfig.beam_half_angle_deg``): the agent and the
    simulated world read the same number.
    """

    removed: ClassVar[dict[str, str]] = {
        "cone_half_angle_deg": "the beam's half-width is each sensor's "
        "robot.ir_sensors[].beam_half_angle_deg, which the agent and the simulator both read",
    }

    gain: float = Field(6200.0, gt=0, le=1e6, description="the paper's numerator")
    offset: float = Field(80.0, ge=0, le=4095, description="ADC at infinite distance")
    min_range_cm: float = Field(
        10.0, gt=0, le=500, description="closer objects read as this distance"
    )
    max_range_cm: float = Field(
        80.0, gt=0, le=500, description="beyond this the sensor sees nothing"
    )
    cone_rays: int = Field(
        3, le=64, ge=1, description="rays cast across the beam; the nearest hit wins"
    )

    @model_validator(mode="after")
    def _check(self) -> IRModelConfig:
        if not 0 < self.min_range_cm < self.max_range_cm:
            raise ValueError(
                f"ir: need 0 < min_range_cm ({self.min_range_cm}) "
                f"< max_range_cm ({self.max_range_cm})"
            )
        return self


class ArenaConfig(ConfigModel):
    """The labyrinth's geometry (walls centred on the grid lines, posts at the corners)."""

    cell_m: float = Field(0.45, gt=0, le=10, description="cell pitch of the labyrinth grid")
    wall_thickness_m: float = Field(
        0.02, gt=0, lt=0.2, description="walls and corner posts, centred on the grid lines"
    )
    area_size_m: float = Field(
        0.35, gt=0, le=10, description="side of the black start / target squares"
    )
    outer_wall_inset_m: float | None = Field(
        None,
        ge=0,
        lt=0.1,
        description="how far the outer walls' faces stand inside the arena's outer grid "
        "lines (none: like every wall, half wall_thickness_m; a CiberRato lab's border is "
        "its edge: 0)",
    )

    @model_validator(mode="after")
    def _fits(self) -> ArenaConfig:
        # an inverted geometry puts walls where the agent believes there is floor
        if not self.wall_thickness_m < self.cell_m:
            raise ValueError(
                f"arena.wall_thickness_m ({self.wall_thickness_m}) must be < "
                f"arena.cell_m ({self.cell_m})"
            )
        if not self.area_size_m <= self.cell_m - self.wall_thickness_m:
            raise ValueError(
                f"arena.area_size_m ({self.area_size_m}) must fit inside a cell: at most "
                f"arena.cell_m - arena.wall_thickness_m ({self.cell_m - self.wall_thickness_m:g})"
            )
        return self

    def cell_of(self, x: float, y: float) -> Cell:
        """The cell that contains the point ``(x, y)`` (metres, origin at the south-west corner)."""
        cell = self.cell_m
        return (math.floor(x / cell), math.floor(y / cell))

    def centre(self, cell: Cell) -> tuple[float, float]:
        """The centre of ``cell`` in metres."""
        pitch = self.cell_m
        return ((cell[0] + 0.5) * pitch, (cell[1] + 0.5) * pitch)


class NoisePreset(StrEnum):
    none = "none"
    default = "default"
    high = "high"


class NoiseConfig(ConfigModel):
    """Every random effect of the simulator; each draw comes from one seeded generator."""

    motor_sigma: float = Field(
        0.015, ge=0, description="multiplicative motor noise per motor_model_ms (CiberRato)"
    )
    wheel_diameter_sigma: float = Field(
        0.001, ge=0, description="relative error of each true wheel diameter, drawn once per run"
    )
    wheel_base_sigma: float = Field(
        0.005, ge=0, description="relative error of the true wheel base, drawn once per run"
    )
    slip_sigma: float = Field(0.01, ge=0, description="relative wheel slip per physics step")
    ir_sigma_adc: float = Field(4.0, ge=0, description="additive ADC noise on each IR reading")
    ir_sigma_rel: float = Field(
        0.01, ge=0, description="multiplicative distance noise on each IR reading"
    )
    ground_flip_prob: float = Field(0.0, ge=0, le=1, description="chance a ground bit reads wrong")

    @classmethod
    def preset(cls, name: NoisePreset | str) -> NoiseConfig:
        """The named presets of docs/robot-model.md."""
        try:
            preset = NoisePreset(name)
        except ValueError:
            choices = ", ".join(p.value for p in NoisePreset)
            raise ValueError(f"noise preset must be one of {choices}, not {name!r}") from None
        if preset is NoisePreset.none:
            return cls(
                motor_sigma=0,
                wheel_diameter_sigma=0,
                wheel_base_sigma=0,
                slip_sigma=0,
                ir_sigma_adc=0,
                ir_sigma_rel=0,
                ground_flip_prob=0,
            )
        if preset is NoisePreset.high:
            return cls(
                motor_sigma=0.03,
                wheel_diameter_sigma=0.003,
                wheel_base_sigma=0.01,
                slip_sigma=0.02,
                ir_sigma_adc=8.0,
                ir_sigma_rel=0.03,
                ground_flip_prob=0.002,
            )
        return cls()


class PacingConfig(ConfigModel):
    """How a simulator played on the wall clock (the dashboard's ``--speed``) keeps time.

    The world steps only when the runtime has answered the cycle, so these change
    how fast a run is shown, never the run itself.
    """

    catch_up_s: float = Field(
        0.25,
        ge=0,
        le=10,
        description="wall seconds a late run may make up at full pace before it starts "
        "afresh from now (after a stop, or on a machine too slow for the speed)",
    )
    measure_s: float = Field(
        1.0, gt=0, le=60, description="wall seconds over which the speed reached is measured"
    )
    kept_share: float = Field(
        0.9,
        gt=0,
        le=1,
        description="below this share of the asked speed, the link status says it is not kept",
    )


class SimConfig(ConfigModel):
    """Everything the simulated world needs besides the maze and the seed."""

    robot: RobotConfig = RobotConfig()
    arena: ArenaConfig = ArenaConfig()
    ir: IRModelConfig = IRModelConfig()
    noise: NoiseConfig = NoiseConfig()
    battery_dv: int = Field(112, description="reported battery voltage, decivolts")
    pacing: PacingConfig = PacingConfig()
    wanderers: int = Field(
        0,
        ge=0,
        le=10,
        description="obstacles that are not walls walking the maze cell to cell (a foot, "
        "another robot); the IR sees them and driving into one is a collision",
    )
    wanderer_radius_m: float = Field(0.08, gt=0, le=0.2, description="a wanderer's radius")
    wanderer_speed_mps: float = Field(
        0.15, ge=0, le=2, description="a wanderer's walking speed (0: it stands still)"
    )
