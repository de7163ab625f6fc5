"""Configuration of the agent: filters, motion, survey, localiser, behaviours.

Every threshold a behaviour uses is here with the reason for its default, so
tuning never means editing a behaviour.  Distances are in the unit the code
compares them in (cm for IR readings, metres for poses).
"""

from __future__ import annotations

from enum import StrEnum

from pydantic import Field, field_validator, model_validator

from pathfinder.config import ConfigModel, IRModelConfig, RobotConfig

BEHAVIOUR_NAMES: tuple[str, ...] = (
    "StopAtBeaconArea",
    "StopAtStartingPosition",
    "AvoidCollision",
    "CorrectPosition",
    "FollowPath",
    "ReturnHome",
    "ExploreLabyrinth",
)
"""What a priority list may name; the behaviour registry holds exactly these classes."""


def _less(section: str, model: ConfigModel, low: str, high: str, *, strict: bool = True) -> None:
    """A cross-field check naming both fields: a bound that is inverted drives into walls."""
    a, b = getattr(model, low), getattr(model, high)
    if a > b or (strict and a == b):
        sign = "<" if strict else "<="
        raise ValueError(f"{section}.{low} ({a}) must be {sign} {section}.{high} ({b})")


class Strategy(StrEnum):
    """How the robot decides it may go home."""

    proven = "proven"  # explore until the known route home is provably the shortest
    paper = "paper"  # the paper: Dijkstra over what is known once the target is found


class FilterConfig(ConfigModel):
    """The paper's sensor module."""

    buffer_size: int = Field(5, ge=1, le=50, description="circular buffer length (the paper's 5)")
    ir_max_cm: float = Field(
        70.0,
        gt=0,
        le=200,
        description="IR distances are clamped to ir.min_range_cm…this (the paper's 10…70 cm)",
    )
    ground_black_fraction: float = Field(
        0.5,
        ge=0,
        le=1,
        description="weighted share of black line sensors that counts as black floor",
    )


class MotionConfig(ConfigModel):
    """Motion primitives and the slew limiter (units: wheel command −100…100)."""

    slew_step: float = Field(
        5.0, le=100, gt=0, description="largest change of a wheel command per cycle"
    )
    cruise: float = Field(
        45.0, gt=0, le=100, description="straight-line speed between cells (≈0.28 m/s)"
    )
    approach_gain: float = Field(
        220.0, ge=0, le=10_000, description="speed per metre left to the waypoint"
    )
    min_drive: float = Field(
        8.0, ge=0, le=100, description="smallest forward command that still moves"
    )
    heading_gain: float = Field(
        90.0, ge=0, le=10_000, description="steering command per radian of heading error"
    )
    cross_track_gain: float = Field(
        4.0, ge=0, le=1000, description="rad of heading correction per metre off line"
    )
    rotate_max: float = Field(28.0, gt=0, le=100, description="wheel speed of an in-place rotation")
    rotate_gain: float = Field(
        60.0, ge=0, le=10_000, description="rotation command per radian left"
    )
    rotate_min: float = Field(
        6.0, ge=0, le=100, description="smallest rotation command that still turns"
    )
    rotate_first_rad: float = Field(
        0.15, gt=0, le=3.15, description="turn in place first beyond this heading error"
    )
    arrive_m: float = Field(
        0.02, gt=0, le=0.5, description="a waypoint is reached within this distance"
    )
    align_rad: float = Field(
        0.03, gt=0, le=1, description="a rotation is done within this heading error"
    )
    reverse_speed: float = Field(
        15.0, gt=0, le=100, description="backing-off speed of AvoidCollision"
    )
    back_gain: float = Field(
        66.0, ge=0, le=10_000, description="reverse command per metre past a waypoint"
    )
    back_max_m: float = Field(
        0.1, ge=0, le=1, description="overshoot beyond which reversing speeds up no more"
    )
    hold_line_m: float = Field(
        0.05, ge=0, le=1, description="this near a waypoint, steer by the segment only"
    )

    @model_validator(mode="after")
    def _ordered(self) -> MotionConfig:
        _less("motion", self, "min_drive", "cruise", strict=False)
        _less("motion", self, "rotate_min", "rotate_max", strict=False)
        _less("motion", self, "align_rad", "rotate_first_rad")
        return self


class SurveyConfig(ConfigModel):
    """How wall sightings are turned into map connections."""

    front_wall_cm: float = Field(
        25.0, gt=0, le=200, description="stopped at a centre: a front wall reads ≈11.5 cm"
    )
    front_free_cm: float = Field(35.0, gt=0, le=200, description="…and an open side reads ≥ 56 cm")
    approach_window_m: tuple[float, float] = Field(
        (0.05, 0.16), description="along-track distance before a centre where approach looks count"
    )
    approach_wall_cm: float = Field(
        20.0, gt=0, le=200, description="front reading minus distance left, wall"
    )
    approach_free_cm: float = Field(
        35.0, gt=0, le=200, description="front reading minus distance left, open"
    )
    side_window_m: tuple[float, float] = Field(
        (0.06, 0.16), description="the 45° rays hit the next cell's side walls from here"
    )
    side_wall_cm: float = Field(
        24.0, gt=0, le=200, description="a side wall reads ≈20 cm from the window"
    )
    side_free_cm: float = Field(
        31.0, gt=0, le=200, description="an open side reads ≥ 32 cm from the window"
    )
    min_samples: int = Field(
        3, le=100, ge=1, description="side/approach samples needed for a verdict"
    )
    on_line_m: float = Field(
        0.05, gt=0, le=0.5, description="largest lateral offset for side looks"
    )
    on_axis_rad: float = Field(0.12, gt=0, le=1.6, description="largest heading error for any look")
    centre_m: float = Field(
        0.035, gt=0, le=0.5, description="a front look needs the robot this near a centre"
    )
    settle_cycles: int = Field(
        5, ge=0, le=100, description="cycles stopped before a front look (buffer refresh)"
    )
    look_cycles: int = Field(
        7, le=100, ge=1, description="cycles facing a side before a look counts as undecided"
    )
    max_front_looks: int = Field(
        3,
        le=100,
        ge=1,
        description="undecided looks at one side before its midpoint decides (never stuck)",
    )

    @model_validator(mode="after")
    def _ordered(self) -> SurveyConfig:
        _less("survey", self, "front_wall_cm", "front_free_cm", strict=False)
        _less("survey", self, "approach_wall_cm", "approach_free_cm", strict=False)
        _less("survey", self, "side_wall_cm", "side_free_cm", strict=False)
        for name in ("approach_window_m", "side_window_m"):
            lo, hi = getattr(self, name)
            if not 0 <= lo < hi <= 1:
                raise ValueError(f"survey.{name}: need 0 <= start ({lo}) < end ({hi}) <= 1 m")
        return self


class LocaliserConfig(ConfigModel):
    """The wall-based pose corrector that feeds CorrectPosition and the filter offsets."""

    enabled: bool = True
    sigma_per_m: float = Field(
        0.01, ge=0, le=1, description="position drift σ added per metre travelled"
    )
    sigma_theta_per_rad: float = Field(
        0.06, ge=0, le=1, description="heading drift σ per radian turned"
    )
    sigma_theta_per_m: float = Field(
        0.03, ge=0, le=1, description="heading drift σ per metre travelled"
    )
    ir_sigma_m: float = Field(0.006, gt=0, le=1, description="σ of one IR range at short distance")
    ir_sigma_rel: float = Field(0.03, ge=0, le=1, description="extra σ per metre of range")
    max_range_m: float = Field(0.42, gt=0, le=2, description="only walls nearer than this are used")
    gate_m: float = Field(
        0.10, gt=0, le=1, description="readings further than this from the prediction are ignored"
    )
    gate_sigmas: float = Field(
        3.0, le=100, gt=0, description="…and readings beyond this many σ of it"
    )
    max_doubt_m: float = Field(
        0.15, le=1, gt=0, description="never widen past this: walls 45 cm apart blur"
    )
    post_margin_m: float = Field(
        0.03, ge=0, le=0.5, description="ignore hits this near a cell corner"
    )
    min_incidence_cos: float = Field(
        0.35, ge=0, le=1, description="ignore rays more grazing than ~70°"
    )
    reacquire_after: int = Field(
        4,
        le=1000,
        ge=1,
        description="cycles of only-rejected ranges before the filter doubts itself",
    )
    reacquire_inflation: float = Field(
        4.0, le=1000, ge=1, description="covariance growth when it does"
    )


class TrackingConfig(ConfigModel):
    """How the agent tells moving from standing still, and when a cell is entered."""

    still_m: float = Field(
        0.0008, gt=0, le=0.1, description="per cycle: moving less is standing still"
    )
    still_rad: float = Field(
        0.004, gt=0, le=0.5, description="per cycle: turning less is not turning"
    )
    enter_margin_m: float = Field(
        0.035, ge=0, le=0.5, description="a cell is entered this far inside it"
    )
    fresh_looks: int = Field(
        5, ge=0, le=100, description="cycles after stopping that ranges still correct the pose"
    )


class BehaviourConfig(ConfigModel):
    avoid_front_cm: float = Field(
        10.0, ge=0, le=200, description="front reading at or below this is too close"
    )
    avoid_side_cm: float = Field(
        11.0, ge=0, le=200, description="side reading at or below this is too close"
    )
    avoid_release_cm: float = Field(
        2.0, ge=0, le=100, description="let go only this much clearer (no flicker)"
    )
    avoid_turn_share: float = Field(
        0.6, ge=0, le=1, description="turning away runs at this share of reverse_speed"
    )
    correct_threshold_m: float = Field(
        0.05, gt=0, le=1, description="CorrectPosition: off by more than 5 cm"
    )
    correct_rest_cycles: int = Field(
        2, le=1000, ge=1, description="…while at rest this many cycles"
    )
    home_tolerance_m: float = Field(
        0.06, gt=0, le=1, description="StopAtStartingPosition: this near the centre"
    )
    turn_cost: float = Field(
        0.0, le=100, ge=0, description="extra path cost per 90° turn, in cells"
    )
    searching: tuple[str, ...] = Field(
        default=(
            "StopAtBeaconArea",
            "AvoidCollision",
            "CorrectPosition",
            "FollowPath",
            "ExploreLabyrinth",
        ),
        description="priority list until the target is found, highest first",
    )
    returning: tuple[str, ...] = Field(
        default=(
            "StopAtStartingPosition",
            "AvoidCollision",
            "CorrectPosition",
            "FollowPath",
            "ReturnHome",
        ),
        description="priority list on the way home, highest first",
    )

    @field_validator("searching", "returning")
    @classmethod
    def _known_behaviours(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        for name in names:
            if name not in BEHAVIOUR_NAMES:
                raise ValueError(f"unknown behaviour {name!r}; known: {', '.join(BEHAVIOUR_NAMES)}")
        return names


class AgentConfig(ConfigModel):
    strategy: Strategy = Field(
        Strategy.proven,
        description="proven: come home by a route proven shortest; paper: known map only",
    )
    robot: RobotConfig = RobotConfig()
    ir: IRModelConfig = IRModelConfig()
    filter: FilterConfig = FilterConfig()
    motion: MotionConfig = MotionConfig()
    survey: SurveyConfig = SurveyConfig()
    localiser: LocaliserConfig = LocaliserConfig()
    behaviours: BehaviourConfig = BehaviourConfig()
    tracking: TrackingConfig = TrackingConfig()

    @model_validator(mode="after")
    def _clamp_within_sensor(self) -> AgentConfig:
        if not self.ir.min_range_cm < self.filter.ir_max_cm:
            raise ValueError(
                f"filter.ir_max_cm ({self.filter.ir_max_cm}) must exceed "
                f"ir.min_range_cm ({self.ir.min_range_cm})"
            )
        return self
