"""Settings of the CiberRato client and of our CiberRato-compatible emulator.

Defaults are the PathFinder competition's (Labs/PathFinder/PathFinderDefaultConfig.xml
of the CiberRato tools), so an emulator started with no options behaves like the
official simulator on a PathFinder lab.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from pathfinder.ciberrato.protocol import MAX_DATAGRAM_BYTES
from pathfinder.config import ConfigModel
from pathfinder.robots.ciberrato import (
    COLLISION_PENALTY,
    COMPASS_NOISE,
    CYCLE_MS,
    GPS_LIN_NOISE,
    MOTORS_NOISE,
    OBSTACLE_NOISE,
)


class ClientConfig(ConfigModel):
    """How the client finds, registers with and watches a simulator.

    The IR mount angles it registers are the robot profile's (``robot.ir_sensors``), which
    the connection hands the client: they are not a setting of their own.
    """

    removed: ClassVar[dict[str, str]] = {
        "ir_angles": "the IR mount angles registered are the profile's robot.ir_sensors angles",
    }

    host: str = Field("127.0.0.1", description="simulator address")
    port: int = Field(6000, ge=1, le=65535, description="simulator main port")
    robot_id: int = Field(1, ge=0, description="grid position; 0 = first free")
    robot_name: str = Field("pathfinder", min_length=1, description="shown by viewers only")
    start_sim: bool = Field(
        False, description="register as a viewer too and send Start (headless runs)"
    )
    start_retry_s: float = Field(
        0.5,
        gt=0,
        description="with start_sim, send Start again this often until the run starts: the "
        "simulator ignores a Start that lands in the cycle it first registers a robot",
    )
    register_retry_s: float = Field(
        0.25, gt=0, description="resend the registration this often: the simulator binds late"
    )
    register_timeout_s: float = Field(
        10.0, gt=0, description="give up registering after this long (the bind takes 1–3 s)"
    )
    lost_after_s: float = Field(
        1.0, gt=0, description="no Measures for this long = the link is lost"
    )
    first_measures_s: float = Field(
        5.0,
        gt=0,
        description="patience for the first Measures after registering (a busy simulator "
        "can take over a second to set a new robot up); after that, lost_after_s applies",
    )
    max_datagram_bytes: int = Field(
        MAX_DATAGRAM_BYTES, ge=512, description="bigger datagrams are counted and dropped"
    )
    measures_queue: int = Field(
        4, ge=1, description="Measures waiting for the agent; older ones are dropped and counted"
    )


class EmulatorConfig(ConfigModel):
    """The emulated simulator's parameters (the CiberRato ``Parameters`` it announces)."""

    host: str = Field("127.0.0.1", description="address to listen on")
    port: int = Field(6000, ge=0, le=65535, description="main port; 0 picks a free one")
    sim_time: int = Field(5000, ge=1, description="run length in cycles")
    cycle_ms: float = Field(
        float(CYCLE_MS), gt=0, description="timer period when not in lockstep, ms"
    )
    lockstep: bool = Field(
        False, description="next cycle as soon as every robot has answered the last Measures"
    )
    lockstep_idle_s: float = Field(
        1.0, gt=0, description="in lockstep, run a cycle anyway after this long without answers"
    )
    motors_noise: float = Field(MOTORS_NOISE, ge=0, description="σ of the motor gain, percent")
    obstacle_noise: float = Field(OBSTACLE_NOISE, ge=0, description="σ added to an IR value")
    compass_noise: float = Field(COMPASS_NOISE, ge=0, description="σ of the compass, degrees")
    line_sensor_true_prob: float = Field(
        0.98, ge=0, le=1, description="chance a line-sensor bit is right"
    )
    gps: bool = Field(False, description="send GPS (off in PathFinder)")
    gps_lin_noise: float = Field(GPS_LIN_NOISE, ge=0, description="σ of GPS X and Y")
    score_sensor: bool = Field(False, description="send <Score> in Measures")
    collision_wall_penalty: float = Field(
        COLLISION_PENALTY, ge=0, description="score lost per wall collision"
    )
    collision_robot_penalty: float = Field(
        COLLISION_PENALTY, ge=0, description="score lost per robot collision"
    )
    start_on_register: bool = Field(
        False, description="start when the first robot registers (no viewer Start needed)"
    )
    robots: int | None = Field(
        None,
        ge=1,
        le=100,
        description="hold a Start (a viewer's, or start_on_register's) until this many robots "
        "have registered, so several robots set off together; unset: start at once",
    )
    seed: int = Field(1, description="noise seed: same maze, seed, config → same run")
    max_viewers: int = Field(
        8,
        ge=1,
        description="viewers served at once; a new one beyond this replaces the oldest "
        "(each costs a socket and a status datagram per robot per cycle)",
    )
    viewer_ttl_s: float = Field(
        3600.0,
        gt=0,
        description="a viewer that sends nothing (no View, Start or Stop) for this long is "
        "dropped; a real viewer registers again when restarted",
    )

    def without_noise(self) -> EmulatorConfig:
        return self.model_copy(
            update={
                "motors_noise": 0.0,
                "obstacle_noise": 0.0,
                "compass_noise": 0.0,
                "gps_lin_noise": 0.0,
                "line_sensor_true_prob": 1.0,
            }
        )
