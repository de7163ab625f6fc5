"""Every timing and size of the serial link, PC side and robot side.

Defaults are the numbers link protocol v1 prescribes (docs/robot-link-v1.md);
change them only to talk to a robot that is known to differ, or in tests.
"""

from __future__ import annotations

from pydantic import ConfigDict, Field

from pathfinder.config import ConfigModel


class LinkConfig(ConfigModel):
    """The PC (runtime) side of the link."""

    baud: int = Field(115200, gt=0, description="serial speed, 8N1")
    hello_timeout_s: float = Field(0.5, gt=0, description="wait for HELLO_ACK per try")
    hello_tries: int = Field(3, ge=1, description="HELLOs sent before giving up")
    command_resend_s: float = Field(0.1, gt=0, description="COMMAND resend period until its ACK")
    command_max_resends: int = Field(
        5, ge=0, description="resends after the first send; then the command fails"
    )
    motors_ttl_ms: int = Field(200, ge=1, le=1000, description="MOTORS validity on the robot")
    stale_s: float = Field(0.2, gt=0, description="a SENSORS frame older than this is stale")
    link_loss_s: float = Field(1.0, gt=0, description="no valid frame this long: link lost")
    backoff_initial_s: float = Field(0.2, gt=0, description="first reconnect delay")
    backoff_max_s: float = Field(5.0, gt=0, description="reconnect delays never exceed this")
    backoff_factor: float = Field(2.0, ge=1, description="delay growth per failed attempt")
    backoff_jitter: float = Field(
        0.25, ge=0, lt=1, description="each delay is scaled by a random factor in 1 ± jitter"
    )
    frame_queue: int = Field(
        32, ge=1, description="SENSORS frames held for a slow reader; the oldest is dropped"
    )
    close_timeout_s: float = Field(
        1.0, gt=0, description="wall-time bound on the OS closing the port before it is aborted"
    )


class FirmwareConfig(ConfigModel):
    """The robot side, as the emulated firmware implements it."""

    # Built when first made: only the emulators make one, while every headless run imports
    # this module for LinkConfig (≈ 1 ms of its start-up).
    model_config = ConfigDict(defer_build=True)

    firmware: int = Field(1, ge=0, le=0xFFFF, description="HELLO_ACK.firmware reported")
    link_loss_s: float = Field(1.0, gt=0, description="no valid frame this long: disarm")
    link_stats_s: float = Field(1.0, gt=0, description="LINK_STATS period")
    tx_buffer_bytes: int = Field(
        512, ge=64, description="output queued while nobody reads the port; beyond it frames drop"
    )
    max_catch_up_cycles: int = Field(
        25, ge=1, description="cycles replayed after a stall before the schedule is reset"
    )
    lockstep_idle_s: float = Field(
        0.05, gt=0, description="lockstep emulator: wall time to wait for MOTORS before ticking"
    )
