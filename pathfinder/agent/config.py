"""Configuration of the agent: filters, motion, survey, localiser, behaviours.

Every threshold a behaviour uses is here with the reason for its default, so
tuning never means editing a behaviour.  Distances are in the unit the code
compares them in (cm for IR readings, metres for poses).
"""

from __future__ import annotations

from enum import StrEnum
from typing import ClassVar

from pydantic import Field, field_validator, model_validator

from pathfinder.agent.planner import PathPurpose
from pathfinder.config import ConfigModel, IRModelConfig, RobotConfig

BEHAVIOUR_NAMES: tuple[str, ...] = (
    "StopAtBeaconArea",
    "StopAtStartingPosition",
    "Recover",
    "AvoidCollision",
    "GiveWay",
    "CorrectPosition",
    "FollowPath",
    "ReturnHome",
    "ExploreLabyrinth",
)
"What a priority list may name; the behaviour registry holds exactly these classes."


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


class ReturnFrom(StrEnum):
    """Where the return starts once the route home is chosen, if the arena took it already."""

    target = "target"  # back to the target first, as where no arena credits the return
    company = "company"  # from where the robot stands, once the run has company
    always = "always"  # from where the robot stands, alone too


class FilterConfig(ConfigModel):
    """The paper's sensor module."""

    buffer_size: int = Field(5, ge=1, le=50, description="circular buffer length (the paper's 5)")
    ir_max_cm: float = Field(
        70.0,
        description="IR distances are clamped to ir.min_range_cm…this (the paper's 10…70 cm)",
        gt=0,
        le=200,
    )
    ground_black_fraction: float = Field(
        0.5,
        description="weighted share of black line sensors that counts as black floor",
        ge=0,
        le=1,
    )


class KnownRouteConfig(ConfigModel):
    """How a route through cells already mapped is driven: at the robot's limit.

    The way home, the way back to the target after the proof: every side of
    every cell on them is known, so nothing needs the exploring margins (a
    slower cruise so the looks keep up, braking early enough to decide at a
    centre).  Straights run at ``cruise``, corners at the speed the outer wheel
    allows, and braking plans with more of the slew limit.
    """

    enabled: bool = Field(True, description="drive known routes with this profile")
    purposes: tuple[PathPurpose, ...] = Field(
        (PathPurpose.HOME, PathPurpose.TO_TARGET),
        description="the path purposes that are known routes (every step mapped open)",
    )
    frontier: bool = Field(
        True,
        description="the explorer's routes to the frontier too, up to two cells before it "
        "(the cells on the way are mapped; the last two are where it looks)",
    )
    cruise: float = Field(
        100.0, gt=0, le=100, description="straight-line speed on a known route (0.63 m/s)"
    )
    corner_speed: float = Field(
        70.0,
        gt=0,
        le=100,
        description="speed round a known route's half-cell arc: its outer wheel runs "
        "(1 + half the wheel base / radius) × this, 96 on the MR32, a little room left to "
        "steer (75, at the limit, ran wide of a U-bend into a post); entered arc_lead_s "
        "early, so that the motors' lag does not carry the robot wide of the arc",
    )
    brake_share: float = Field(
        0.8,
        gt=0,
        le=1,
        description="share of the slew limit's deceleration braking plans with (never less "
        "than motion.brake_share)",
    )
    arc_lead_s: float = Field(
        0.1,
        ge=0,
        le=0.5,
        description="a straight hands over to an arc this much travel time earlier, for the "
        "motors' lag (never less than motion.arc_lead_s)",
    )
    corner_radius_cells: float = Field(
        0.5,
        ge=0.5,
        le=1.0,
        description="a known route's corner with room either side (two cells of straight) is "
        "taken on an arc up to this wide, in cells: its outer wheel as fast as on the half-cell "
        "arc, the inner post passed √2·(radius − half a cell) nearer; 0.5, off: 0.6 and 0.75 "
        "gave no shorter returns on our simulator, and 0.75 one high-noise run lost",
    )
    diagonals: bool = Field(
        False,
        description="a staircase (diagonal_corners or more corners a cell apart, turning left "
        "and right in turn) is driven on the diagonal through its cells' edge middles, at cruise; "
        "off: the line passes posts 4.5 cm clear, and the pose the localiser holds as the robot "
        "turns onto it is 1–3° off in heading (its σ says 0.4–1.7°, 0.7–1.1° off even with no "
        "noise), so at high noise returns came 0.4–1 cm from a post and one hit it; on arcs the "
        "body keeps 11 cm from every post, for 2–4 % more return time",
    )
    diagonal_corners: int = Field(
        3,
        ge=2,
        le=100,
        description="the fewest corners a staircase needs to be driven on the diagonal: the "
        "two eighth turns cost about what two half-cell arcs do, and each corner more on the "
        "diagonal saves about 0.3 s",
    )
    diagonal_turn_cells: float = Field(
        1.0,
        ge=0.5,
        le=2,
        description="radius of the eighth turns onto and off a diagonal, in cells: on a "
        "cell the wheels' swing at the slew limit is a small part of the turn (on half a "
        "cell it was all of it, and the robot came out 10° short, into a post)",
    )
    diagonal_side_cm: float = Field(
        0.0,
        ge=0,
        le=100,
        description="the side reflex's distance on a diagonal (behaviours.avoid_side_cm "
        "elsewhere): there the side sensors, along the grid, pass each post at about 11.5 cm "
        "with the body 4.5 cm clear of it, so below the sensors' 10 cm floor (0) only the "
        "front reflex acts",
    )


class MotionConfig(ConfigModel):
    """Motion primitives and the slew limiter (units: wheel command −100…100)."""

    slew_step: float = Field(
        5.0, gt=0, description="largest change of a wheel command per cycle", le=100
    )
    cruise: float = Field(
        90.0,
        description="straight-line speed through known cells (≈0.57 m/s); braking caps it",
        gt=0,
        le=100,
    )
    brake_share: float = Field(
        0.6,
        gt=0,
        le=1,
        description="share of the slew limit's deceleration that braking profiles plan with",
    )
    brake_lead_s: float = Field(
        0.1, ge=0, description="motor lag: braking starts this much travel time early", le=1
    )
    turn_lead_s: float = Field(
        0.05,
        ge=0,
        le=1,
        description="motor lag of a turn in place: braking plans with the turn the lag still "
        "adds after a stop (turn rate × this)",
    )
    turn_below_mps: float = Field(
        0.04, ge=0, description="a turn in place waits until the robot rolls slower than this", le=1
    )
    min_drive: float = Field(
        8.0, description="smallest forward command that still moves", ge=0, le=100
    )
    heading_gain: float = Field(
        60.0, description="steering command per radian of heading error", ge=0, le=10000
    )
    heading_damping: float = Field(
        12.0,
        ge=0,
        description="steering command per rad/s of turn rate (damps the motor lag)",
        le=1000,
    )
    cross_track_gain: float = Field(
        4.0, description="rad of heading correction per metre off line", ge=0, le=1000
    )
    max_correction_rad: float = Field(
        0.12, gt=0, description="largest heading correction steered for being off the line", le=1.5
    )
    rotate_max: float = Field(
        60.0, description="fastest wheel speed of an in-place rotation", gt=0, le=100
    )
    rotate_min: float = Field(
        6.0, description="smallest rotation command that still turns", ge=0, le=100
    )
    rotate_first_rad: float = Field(
        0.15, description="from rest, turn in place first beyond this heading error", gt=0, le=3.15
    )
    steer_max_rad: float = Field(
        0.6,
        gt=0,
        description="while rolling, steer out heading errors up to this; turn beyond",
        le=3.2,
    )
    corner_speed: float = Field(
        55.0, gt=0, description="speed round the half-cell arc at a corner of a known path", le=100
    )
    tight_corner_m: float = Field(
        0.12,
        gt=0,
        description="a corner decided too late for the half-cell arc is taken on an arc down "
        "to this radius, slower by √(radius / half a cell); at half a cell or more, never",
        le=1,
    )
    exit_swing_share: float = Field(
        0.75,
        ge=0,
        le=2,
        description="an arc hands over once its heading is within what the turn still runs "
        "on: this share of the wheels' swing out of it, plus brake_lead_s",
    )
    arc_lead_s: float = Field(
        0.0,
        ge=0,
        le=0.5,
        description="a straight hands over to the arc after it this much travel time "
        "earlier too, for the motors' lag (known routes: motion.known_route.arc_lead_s)",
    )
    rejoin_m: float = Field(
        0.05,
        gt=0,
        description="setting off this far off a route's first line, go to its start first",
        le=1,
    )
    arrive_m: float = Field(
        0.02, description="a waypoint is reached within this distance", gt=0, le=0.5
    )
    align_rad: float = Field(
        0.03, description="a rotation is done within this heading error", gt=0, le=1
    )
    reverse_speed: float = Field(
        15.0, description="backing-off speed of AvoidCollision", gt=0, le=100
    )
    back_gain: float = Field(
        66.0, description="reverse command per metre past a waypoint", ge=0, le=10000
    )
    back_max_m: float = Field(
        0.1, description="overshoot beyond which reversing speeds up no more", ge=0, le=1
    )
    hold_line_m: float = Field(
        0.05, description="this near a waypoint, steer by the segment only", ge=0, le=1
    )
    square_up: bool = Field(
        True,
        description="from rest, a route's straight squares up to its own heading (the looks "
        "on the way want the grid); off (known routes): to the heading that steers back onto "
        "its line, since squared up beside a wall the side reflex fired as it set off",
    )
    known_route: KnownRouteConfig = KnownRouteConfig()

    def for_known_route(self) -> MotionConfig:
        """These settings with the known-route profile's speeds and braking in place."""
        known = self.known_route
        if not known.enabled:
            return self
        return self.model_copy(
            update={
                "cruise": max(self.cruise, known.cruise),
                "corner_speed": max(self.corner_speed, known.corner_speed),
                "brake_share": max(self.brake_share, known.brake_share),
                "arc_lead_s": max(self.arc_lead_s, known.arc_lead_s),
                "square_up": False,
            }
        )

    @model_validator(mode="after")
    def _ordered(self) -> MotionConfig:
        _less("motion", self, "min_drive", "cruise", strict=False)
        _less("motion", self, "rotate_min", "rotate_max", strict=False)
        _less("motion", self, "align_rad", "rotate_first_rad")
        _less("motion", self, "rotate_first_rad", "steer_max_rad", strict=False)
        return self


class SurveyConfig(ConfigModel):
    """How wall sightings are turned into map connections."""

    max_beam_deg: float = Field(
        10.0,
        ge=0,
        le=90,
        description="a beam wider than this (half-width) is predicted over its cone, "
        "which reads the nearest thing inside it; a narrower one along its axis",
    )

    front_wall_cm: float = Field(
        25.0, description="stopped at a centre: a front wall reads ≈11.5 cm", gt=0, le=200
    )
    front_free_cm: float = Field(35.0, description="…and an open side reads ≥ 56 cm", gt=0, le=200)
    look_window_m: tuple[float, float] = Field(
        (0.02, 0.4),
        description="moving looks at a cell count from this far before its centre to this near",
    )
    wall_tolerance_cm: float = Field(
        3.0,
        gt=0,
        description="a reading this near the predicted wall (or nearer) votes wall",
        le=50,
    )
    wall_tolerance_rel: float = Field(
        0.06,
        ge=0,
        description="…plus this share of the predicted distance (beam width, noise)",
        le=1,
    )
    min_separation_cm: float = Field(
        8.0,
        gt=0,
        description="a look is taken only where wall and opening read this far apart; a "
        "reading this far beyond the wall's tolerance votes open",
        le=100,
    )
    post_margin_m: float = Field(
        0.04,
        ge=0,
        description="rays meeting a side this near one of its posts are not used",
        le=0.2,
    )
    post_sigmas: float = Field(
        2.0,
        ge=0,
        le=10,
        description="…nor where the pose's doubt (this many σ of the localiser, along the "
        "side, plus heading σ × range) could move the hit onto a post",
    )
    min_incidence: float = Field(
        0.3, gt=0, le=1, description="rays more grazing than this (cosine to the wall) are not used"
    )
    cone_margin_m: float = Field(
        0.1,
        ge=0,
        le=0.2,
        description="a wide beam's cone must meet a side this far from its grid corners: "
        "the post's half-width, the pose's error and a margin (a post in the cone reads short)",
    )
    min_samples: int = Field(
        3, ge=1, description="votes needed for a moving look's verdict", le=100
    )
    agreement: float = Field(
        0.8, gt=0.5, le=1, description="share of the votes that must agree for a verdict"
    )
    sure_samples: int = Field(
        2,
        ge=1,
        le=100,
        description="…but this many sure votes, none against, decide too (min_samples or "
        "more: off): a wall read within sure_wall_share of its tolerance of the predicted "
        "wall, an opening read sure_open_tolerances beyond it",
    )
    sure_wall_share: float = Field(
        0.5,
        ge=0,
        le=1,
        description="a wall vote this near the predicted wall (share of its tolerance, "
        "either way) is sure; false ones read near the edge (past a post) or short",
    )
    sure_open_tolerances: float = Field(
        3.0,
        ge=2,
        le=50,
        description="an open vote this many tolerances beyond the predicted wall is sure; "
        "false ones (a pose 8 cm off, a far reading's noise) read 2-2.6 beyond",
    )
    on_line_m: float = Field(
        0.08, description="largest lateral offset for moving looks", gt=0, le=0.5
    )
    on_axis_rad: float = Field(
        0.35,
        description="largest heading error for any look (0.35: the side looks of the next "
        "cell start in the last part of an arc, in time to take its corner on an arc too)",
        gt=0,
        le=1.6,
    )
    front_on_axis_rad: float = Field(
        0.2,
        gt=0,
        le=1.6,
        description="…and for a moving look with the front sensor, which reads the far wall "
        "from afar, where a heading error moves its hit the most",
    )
    centre_m: float = Field(
        0.035, description="a front look needs the robot this near a centre", gt=0, le=0.5
    )
    settle_cycles: int = Field(
        5, description="cycles stopped before a front look (buffer refresh)", ge=0, le=100
    )
    look_cycles: int = Field(
        7, ge=1, description="cycles facing a side before a look counts as undecided", le=100
    )
    max_front_looks: int = Field(
        3,
        ge=1,
        description="undecided looks at one side before its midpoint decides (never stuck)",
        le=100,
    )

    @model_validator(mode="after")
    def _ordered(self) -> SurveyConfig:
        _less("survey", self, "front_wall_cm", "front_free_cm", strict=False)
        lo, hi = self.look_window_m
        if not 0 <= lo < hi <= 1:
            raise ValueError(f"survey.look_window_m: need 0 <= start ({lo}) < end ({hi}) <= 1 m")
        return self


class LocaliserConfig(ConfigModel):
    """The wall-based pose corrector that feeds CorrectPosition and the filter offsets.

    Which beams are wide cones is the survey's ``max_beam_deg``: the survey, the localiser
    and the obstacle watch read one number.
    """

    removed: ClassVar[dict[str, str]] = {
        "max_beam_deg": "set survey.max_beam_deg: the survey, the localiser and the obstacle "
        "watch share it",
    }

    cone_margin_deg: float = Field(
        5.0,
        ge=0,
        le=45,
        description="a wide cone's range corrects the pose only when the wall's normal lies "
        "this far inside the cone (the nearest point it sees is then the wall's foot)",
    )
    wide_beams: bool = Field(
        True,
        description="use wide cones at all (their ranges fix the distance to a wall, the "
        "lateral offset in a corridor, which dead reckoning alone lets drift)",
    )

    enabled: bool = True
    sigma_per_m: float = Field(
        0.02, description="position drift σ added per metre travelled (slip at speed)", ge=0, le=1
    )
    sigma_theta_per_rad: float = Field(
        0.06, description="heading drift σ per radian turned", ge=0, le=1
    )
    sigma_theta_per_m: float = Field(
        0.06,
        description="heading drift σ per metre travelled: a 0.5 % wheel mismatch alone turns the "
        "heading 1.6° a metre, and long straights at speed must not outrun the walls",
        ge=0,
        le=1,
    )
    ir_sigma_m: float = Field(0.006, description="σ of one IR range at short distance", gt=0, le=1)
    ir_sigma_rel: float = Field(0.03, description="extra σ per metre of range", ge=0, le=1)
    max_range_m: float = Field(0.42, description="only walls nearer than this are used", gt=0, le=2)
    gate_m: float = Field(
        0.1, description="readings further than this from the prediction are ignored", gt=0, le=1
    )
    gate_sigmas: float = Field(
        3.0, gt=0, description="…and readings beyond this many σ of it", le=100
    )
    gate_follows_doubt: bool = Field(
        True, description="widen the distance gate with the filter's doubt (up to max_doubt_m)"
    )
    max_doubt_m: float = Field(
        0.15, gt=0, description="never widen past this: walls 45 cm apart blur", le=1
    )
    post_margin_m: float = Field(
        0.03, description="ignore hits this near a cell corner", ge=0, le=0.5
    )
    min_incidence_cos: float = Field(
        0.35, description="ignore rays more grazing than ~70°", ge=0, le=1
    )
    diagonal_posts_m: float = Field(
        0.2,
        ge=0,
        le=1,
        description="on a diagonal, a side range this short or shorter is read as the post it "
        "passes (the grid corner on its ray where a known wall meets) and fixes the pose "
        "along that ray: there no wall is near, and a turn's 1.5° of heading error had put "
        "the robot 3 cm off with σ 0.5–0.8 cm, into a post (0: no post fixes)",
    )
    diagonal_heading_deg: float = Field(
        1.5,
        ge=0,
        le=45,
        description="heading σ added (in quadrature) as the robot turns onto a diagonal, so "
        "that the posts passed weigh against odometry: the filter held 0.8° of heading error "
        "there against a true 1.5°, and no wall is near to show it (0: none added)",
    )
    reacquire_after: int = Field(
        4,
        ge=1,
        description="cycles in which more usable ranges were rejected than used before the "
        "filter doubts itself",
        le=1000,
    )
    reacquire_inflation: float = Field(
        4.0, ge=1, description="covariance growth when it does", le=1000
    )
    learn_drift: bool = Field(
        True,
        description="estimate the heading drift per metre driven (wheels of slightly "
        "different size) along with the pose, and take it out of the odometry as it goes",
    )
    drift_prior_rad_per_m: float = Field(
        0.015,
        ge=0,
        le=1,
        description="σ of that drift before any wall is seen (0.015 rad/m: wheels 0.25 % "
        "apart on a 16.5 cm wheel base; walls soon teach a larger one)",
    )
    drift_walk_per_m: float = Field(
        0.002,
        ge=0,
        le=1,
        description="how far the drift may wander, σ in rad/m per √metre driven",
    )
    drift_max_rad_per_m: float = Field(
        0.1, ge=0, le=1, description="largest drift believed (0.1 rad/m: wheels 1.65 % apart)"
    )


class TrackingConfig(ConfigModel):
    """How the agent tells moving from standing still, and when a cell is entered."""

    still_m: float = Field(
        0.0008, description="per cycle: moving less is standing still", gt=0, le=0.1
    )
    still_rad: float = Field(
        0.004, description="per cycle: turning less is not turning", gt=0, le=0.5
    )
    enter_margin_m: float = Field(
        0.035, description="a cell is entered this far inside it", ge=0, le=0.5
    )
    fresh_looks: int = Field(
        5, description="cycles after stopping that ranges still correct the pose", ge=0, le=100
    )


class BehaviourConfig(ConfigModel):
    avoid_front_cm: float = Field(
        10.0, description="front reading at or below this is too close", ge=0, le=200
    )
    avoid_side_cm: float = Field(
        11.0, description="side reading at or below this is too close", ge=0, le=200
    )
    avoid_min_speed_mps: float = Field(
        0.02,
        ge=0,
        description="AvoidCollision ignores a robot slower than this turning in place",
        le=1,
    )
    avoid_release_cm: float = Field(
        2.0, description="let go only this much clearer (no flicker)", ge=0, le=100
    )
    avoid_turn_share: float = Field(
        0.6, description="turning away runs at this share of reverse_speed", ge=0, le=1
    )
    avoid_wedged_cycles: int = Field(
        10,
        ge=0,
        le=1000,
        description="AvoidCollision clearing the front with the collision flag on this many "
        "cycles running, the front clear and a back or side reading touching, is wedged: it "
        "drives away from the touch instead (0: off)",
    )
    avoid_wedged_cm: float = Field(
        3.0, description="…a back or side reading at or below this is touching", ge=0, le=50
    )
    avoid_wedged_away_cycles: int = Field(
        10,
        ge=1,
        le=1000,
        description="…driving away at reverse_speed for at most this many cycles, then standing "
        "until the touch is over",
    )
    correct_threshold_m: float = Field(
        0.05, description="CorrectPosition: off by more than 5 cm", gt=0, le=1
    )
    correct_lateral_m: float = Field(
        0.03,
        ge=0,
        description="CorrectPosition: this little sideways, drive along the axis only",
        le=0.2,
    )
    correct_rest_cycles: int = Field(
        2, ge=1, description="…while at rest this many cycles", le=1000
    )
    home_tolerance_m: float = Field(
        0.06, description="StopAtStartingPosition: this near the centre", gt=0, le=1
    )
    home_approach: bool = Field(
        True,
        description="StopAtStartingPosition: before finishing, creep along the heading onto "
        "the start point itself, stand still while the start cell's walls fix the pose, and "
        "creep again if they moved it (CiberRato scores the distance left to the start point)",
    )
    home_precision_m: float = Field(
        0.02,
        gt=0,
        le=0.1,
        description="…the final approach ends this near the start point along the heading",
    )
    home_lateral_m: float = Field(
        0.03,
        ge=0,
        le=0.1,
        description="…a start point still further than this beside the heading after the "
        "creep along it is faced (a turn in place), then crept onto along the line to it",
    )
    home_approach_speed: float = Field(
        30.0, gt=0, le=100, description="…and creeps no faster than this (wheel command)"
    )
    home_settle_cycles: int = Field(
        1,
        ge=1,
        le=100,
        description="…standing still this many cycles before it checks (the walls correct "
        "the pose for tracking.fresh_looks cycles after a stop)",
    )
    home_approach_tries: int = Field(
        3, ge=1, le=10, description="…creeping at most this many times"
    )
    home_approach_s: float = Field(
        4.0, gt=0, le=60, description="…and for at most this long in all"
    )
    explore_corners: bool = Field(
        True, description="exploring, turn into a side cell on the move when its walls are known"
    )
    explore_dead_end_m: float = Field(
        0.1,
        ge=0,
        le=0.2,
        description="exploring, stop this far before the centre of a cell seen to be a dead "
        "end: its floor (the target?) is seen from there, and the turn round needs no more "
        "room (0: drive to its centre); never so far that the ground sensors would stop "
        "within explore_dead_end_floor_m of the target area's edge",
    )
    explore_dead_end_floor_m: float = Field(
        0.06,
        ge=0,
        le=0.2,
        description="…the ground sensors stop at least this far inside a dead end's target "
        "area (arena.area_size_m, robot.ground_sensor_forward_m), for the pose's own error",
    )
    explore_start_exit: bool = Field(
        True,
        description="exploring, set off through the start cell's last unknown side without "
        "stopping to look at it when its other sides are all walls seen for sure: the start "
        "cell has a way out, and a look on the way still stops the robot if it reads a wall",
    )
    explore_past_sides: bool = Field(
        False,
        description="exploring, drive on straight through a cell whose side walls are still "
        "unknown when straight on is where a stop there would go next; the side sensors "
        "look at them in passing (for side sensors that see a cell's walls only from inside it)",
    )
    explore_turn_cost: float = Field(
        1.0,
        ge=0,
        description="choosing where to explore or prove next, a 90° turn costs this many "
        "cells (the next frontier is the nearest in travel time, not in cells)",
        le=100,
    )
    explore_look_turns: bool = Field(
        True,
        description="choosing the nearest frontier, a visited cell's unknown side costs the "
        "turn to face it for a look (explore_turn_cost a quarter turn); a cell never visited "
        "is entered on the move",
    )
    proof_on_the_move: bool = Field(
        True,
        description="proving, the explorer drives the proof's legs itself and, once the cell "
        "being entered needs no look, drives on along the proof's next leg instead of "
        "stopping there to choose it (off: FollowPath drives each leg to its end and stops)",
    )
    proof_checks_glances: bool = Field(
        False,
        description="the proof front-looks at every wall seen only on the move that would "
        "otherwise allow a shorter route (safer, much slower)",
    )
    return_from: ReturnFrom = Field(
        ReturnFrom.company,
        description="where the return starts once the proof is done (complete, not needed or "
        "cut short) if the arena has already credited the return (CiberRato accepts the "
        "ReturningLed on the target's first visit; our simulator and the MR32 never say so, "
        "and there the robot always drives back to the target first): target = drive back "
        "to the target first anyway; company = go home from where the robot stands once the "
        "run has company (the second trip into the target's dead end meets the robots queued "
        "there and earns nothing); always = from where it stands, alone too",
    )
    turn_cost: float = Field(
        0.0, ge=0, description="extra path cost per 90° turn, in cells", le=100
    )
    searching: tuple[str, ...] = Field(
        default=(
            "StopAtBeaconArea",
            "Recover",
            "AvoidCollision",
            "GiveWay",
            "CorrectPosition",
            "FollowPath",
            "ExploreLabyrinth",
        ),
        description="priority list until the target is found, highest first",
    )
    returning: tuple[str, ...] = Field(
        default=(
            "StopAtStartingPosition",
            "Recover",
            "AvoidCollision",
            "GiveWay",
            "CorrectPosition",
            "FollowPath",
            "ReturnHome",
        ),
        description="priority list on the way home, highest first",
    )
    avoid_wedged_unseen: bool = Field(
        True,
        description="AvoidCollision backing with the collision flag on avoid_wedged_cycles "
        "cycles running, the front clear and no sensor reading the touch, takes the touch "
        "for behind (CiberRato flags a robot only while it moves towards what it hits) and "
        "drives straight away from it, as wedged: a robot behind the axle, outside the rear "
        "beam's cone, read 8.7 cm with the bodies touching (docs/agent.md, twenty-first round)",
    )
    avoid_keep_turn: bool = Field(
        True,
        description="AvoidCollision held behind keeps the side it turns away from once chosen: "
        "chosen afresh each cycle from side readings whose noise is larger than their "
        "difference, a robot turned back and forth in place against another robot, each "
        "flicker of its noisy forward speed a collision counted",
    )

    @field_validator("searching", "returning")
    @classmethod
    def _known_behaviours(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        for name in names:
            if name not in BEHAVIOUR_NAMES:
                raise ValueError(f"unknown behaviour {name!r}; known: {', '.join(BEHAVIOUR_NAMES)}")
        return names


class ObstacleConfig(ConfigModel):
    """Things that are not walls: another robot, a foot, a cable (see docs/agent.md).

    A range reading clearly shorter than the nearest wall the map allows along
    that ray is an obstacle.  It never becomes a wall: the robot slows for it,
    waits, routes around it or gives way, and the run ends "not found" or "no
    way home" only when walls close every way.
    """

    enabled: bool = Field(True, description="watch for obstacles that are not walls")
    margin_cm: float = Field(
        5.0,
        ge=0,
        le=100,
        description="a reading this much shorter than the nearest wall the map allows (plus "
        "margin_rel of it) is an obstacle",
    )
    margin_rel: float = Field(
        0.25, ge=0, le=1, description="…plus this share of that distance (beam width, noise)"
    )
    watch_cm: float = Field(
        45.0, gt=0, le=200, description="obstacles nearer than this are acted upon"
    )
    stop_cm: float = Field(
        22.0,
        ge=0,
        le=100,
        description="the approach to an obstacle ahead (or behind, backing) brakes to stop "
        "this far from it",
    )
    patience_s: float = Field(
        2.0,
        gt=0,
        le=600,
        description="held by an obstacle this long, the cell it stands in is blocked",
    )
    rank: int = Field(
        0,
        ge=0,
        le=1000,
        description="this robot's place among the robots of one arena (CiberRato: its robot "
        "id; 1 has right of way): rank k waits patience_s + rank_wait_s × (ranks − k) before "
        "giving way; 0 (unknown) waits a random share of rank_wait_s × ranks",
    )
    ranks: int = Field(
        5, ge=1, le=1000, description="how many ranks there are (a PathFinder grid: 5 robots)"
    )
    rank_wait_s: float = Field(
        1.5,
        ge=0,
        le=600,
        description="how much longer each rank waits than the one below it: more than a turn "
        "on the spot, so the other has set off before this one's patience runs out",
    )
    returning_wait_s: float = Field(
        0.0,
        ge=0,
        le=600,
        description="a robot on its way home waits this much longer than its rank says before "
        "giving way: more than the ranks' whole spread (rank_wait_s × (ranks − 1)), so of a "
        "robot driving home and one still searching, the searching one gives way first, "
        "whatever their ids; 0: the rank alone decides",
    )
    block_s: float = Field(
        12.0,
        gt=0,
        le=3600,
        description="a blocked cell is routed around (or waited for) this long, then tried again",
    )
    block_repeat_factor: float = Field(
        2.0,
        ge=1,
        le=10,
        description="each time the same cell is found blocked again, it is avoided this many "
        "times longer: what stands there try after try (a robot that is home) is left alone",
    )
    block_max_s: float = Field(
        96.0,
        gt=0,
        le=3600,
        description="the longest a repeatedly blocked cell is avoided before it is tried again",
    )
    wait_near_cells: float = Field(
        6.0,
        ge=0,
        le=1000,
        description="exploring, a blocked cell on the nearest way on is waited for (from a "
        "place to pass) when every other field left to explore is at least this many cells "
        "farther (a quarter turn counts as behaviours.explore_turn_cost cells); 0 never waits",
    )
    wait_near_s: float = Field(
        24.0,
        ge=0,
        le=3600,
        description="…and only for a block that lifts within this long (what is found there "
        "again and again, a robot that is home, is not waited for)",
    )
    wait_near_times: int = Field(
        1,
        ge=0,
        le=1000,
        description="…and only for a cell found held at most this many times: a robot that "
        "is home stands in its start cell for good, and an explorer waiting for the cells "
        "behind it kept coming back to it until its time ran out; 0: any",
    )
    home_yields: int = Field(
        3,
        ge=0,
        le=100,
        description="back home with something that is not a wall in an open cell next to the "
        "start (a robot shut in behind it, once this one stands there for good), the robot "
        "makes room this many times at most before it finishes all the same",
    )
    home_room_s: float = Field(
        1.0,
        ge=0,
        le=60,
        description="making room at home, the robot holds off finishing until it has left its "
        "start cell, or this long plus give_way_wait_s (no place to pass: it waits at home), "
        "even when what it makes room for is out of sight",
    )
    make_room_waiting: bool = Field(
        False,
        description="exploring or proving, a robot that waits for a blocked cell right next "
        "to it makes room for what stands there first (GiveWay), once for each block: it is "
        "most often another robot waiting for this one to move (off: not measured to help "
        "yet, docs/agent.md, ninth round)",
    )
    pass_round: int = Field(
        0,
        ge=0,
        le=20,
        description="giving way, a robot held up on its way to the place to pass backs off to "
        "another one round the new block (at most this many times on one way there), or "
        "waits (at most block_s) for the way there to clear and then backs off on, instead of "
        "waiting where it stands (in the target's only exit, jamming the robot inside); and "
        "one with no place to pass tries its way again after give_way_wait_s however often "
        "that cell was found held.  0 = off, the default: on our emulator it cost more runs "
        "than it saved (docs/agent.md, eleventh round); measured at 3",
    )
    pressed_next_door: bool = Field(
        False,
        description="an obstacle read inside the robot's own cell counts as standing in the "
        "next cell along the beam (its middle a quarter cell beyond its face): a robot home "
        "then makes room for one pressed against it (off: not measured to help yet)",
    )
    coming_cm: float = Field(
        0.0,
        ge=0,
        le=100,
        description="something ahead whose front range fell, cycle after cycle over "
        "coming_cycles, this much more than 1 + closing_share times what the robot drove "
        "towards it is coming the other way: the approach limit brakes for it even where the "
        "map allows a wall there (it blocks no cell and writes no wall); 0 = off, the "
        "default: on our emulator it cost more runs than it saved (docs/agent.md, tenth round)",
    )
    halt_cm: float = Field(
        0.0,
        ge=0,
        le=100,
        description="something the obstacle watch calls an obstacle ahead nearer than this, "
        "the robot driving at it faster than halt_speed: the wheels stop at once, past the "
        "slew limiter (as for stale data), instead of ramping down over several cycles; two "
        "robots meeting head-on see each other only about 20 cm apart and each needs about 10 "
        "cm to stop at the slew limit; 0 = off, the default: on our emulator, at 22, 52 "
        "collisions instead of 83 but 113 robots home instead of 115 (docs/agent.md, "
        "thirteenth round)",
    )
    halt_speed: float = Field(
        60.0,
        ge=0,
        le=100,
        description="…only while the robot drives faster than this (wheel command, from its "
        "measured speed): slower, two robots seen 20 cm apart stop apart at the slew limit, "
        "and halting for every slow approach (30) cost robots home on our emulator",
    )
    coming_cycles: int = Field(
        2,
        ge=1,
        le=50,
        description="…over this many cycles, the heading steady (a turning beam sweeps)",
    )
    head_on_cm: float = Field(
        0.0,
        ge=0,
        le=100,
        description="something the obstacle watch calls an obstacle ahead nearer than this, "
        "whose front range fell over coming_cycles faster than the robot drove towards it "
        "(head_on_share, head_on_fall_cm: it comes the other way), stops the wheels at once, "
        "past the slew limiter: two robots head-on in a one-cell corridor see each other only "
        "17-20 cm apart, and ramping down each drives about 10 cm more; unlike halt_cm it "
        "leaves alone what stands or drives away; 0 = off (docs/agent.md, seventeenth and "
        "twenty-first rounds)",
    )
    head_on_share: float = Field(
        0.25,
        ge=0,
        le=10,
        description="…the range fell more than 1 + this share of what the robot drove along "
        "the beam (a wall comes nearer only by that)",
    )
    head_on_fall_cm: float = Field(
        2.0,
        ge=0,
        le=100,
        description="…plus this much (the range's noise at 20-30 cm)",
    )
    head_on_speed: float = Field(
        30.0,
        ge=0,
        le=100,
        description="…only while the robot drives faster than this (wheel command, from its "
        "measured speed): a robot standing has no ramp to cut, and stopped facing another its "
        "range's noise alone reads as closing now and then; halted then, it could not turn "
        "away (ExploreLabyrinth's arcs); on our emulator 60 (0.38 m/s: below it the ramp stops "
        "short enough) lost fewer robots in the five-robot traffic round the start cells "
        "(docs/agent.md, twenty-first round)",
    )
    company_cruise: float = Field(
        0.0,
        ge=0,
        le=100,
        description="once the run has company (company_cycles), and within company_near_s of "
        "the last obstacle sighting, no forward command is faster than this (wheel command): "
        "another robot reads like a wall that may stand ahead until 10-20 cm off, too late to "
        "stop from exploring speed, and two robots closing need about 45 cm; 0 = off",
    )
    company_near_s: float = Field(
        0.0,
        ge=0,
        le=3600,
        description="…the cap holds this long after the last sighting; 0: for the rest of the "
        "run once it has company",
    )
    company_cells: float = Field(
        0.0,
        ge=0,
        le=100,
        description="…and only this many cells or nearer from where company was seen within "
        "company_near_s (0: doubt_s), never longer ago than doubt_s: sightings are kept that "
        "long; 0: anywhere",
    )
    give_way_wait_s: float = Field(
        4.0,
        ge=0,
        le=600,
        description="giving way, the robot waits this long in the passing place",
    )
    stopped_margin_cm: float = Field(
        6.0,
        ge=0,
        le=100,
        description="a look stopped at a centre that reads this much beyond where the wall "
        "would be, but short of an opening, sees an obstacle: it decides nothing",
    )
    near_share: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="once the run has company, a look from a centre that reads nearer than "
        "this share of where the wall it looks at would read (from the centre or from where "
        "the robot stands, whichever is nearer) sees an obstacle, and so does a moving look "
        "(of the wall it predicts): at 9 cm, margin_cm + margin_rel let another robot "
        "pressed against this one at 2-4 cm vote wall; 0 = off (docs/agent.md, ninth and "
        "fifteenth rounds)",
    )
    suspect_s: float = Field(
        1.5,
        ge=0,
        le=60,
        description="a wall read this near in time (and within a cell) to an obstacle sighting "
        "may have been the obstacle itself passing: it stays (or becomes) unknown",
    )
    doubt_s: float = Field(
        20.0,
        ge=0,
        le=600,
        description="with company, a wall read within this long and doubt_cells of an obstacle "
        "sighting (or on a side a beam once ran through, or two looks disagreed on) stays "
        "doubtful: every proof and the last look before 'target not found' count it as "
        "possibly open, and only a look this long after, with nothing seen near since, "
        "confirms it",
    )
    doubt_cells: float = Field(
        3.0, ge=0, le=10, description="…within this many cells of the side's middle"
    )
    recheck_doubts: bool = Field(
        False,
        description="with company, a doubted wall between a visited cell and one never "
        "visited is a place left to explore like an unknown side: the explorer goes and "
        "looks at it again (once per doubt), instead of only when nothing else is left",
    )
    bump_hold_s: float = Field(
        0.5,
        ge=0,
        le=10,
        description="after a collision the beams did not see coming (a robot touched askew, "
        "between the cones), act this long as if an obstacle stood against the front",
    )
    bump_repeat_s: float = Field(
        3.0,
        ge=0,
        le=60,
        description="a touch again within this long after the last one's hold doubles the "
        "hold (the reflex backs off further): a robot rubbing a post or pushing another on "
        "the same line does not stay pinned",
    )
    bump_hold_max_s: float = Field(
        4.0, ge=0, le=60, description="…up to this long; a touch after a quiet spell starts over"
    )
    closing_cycles: int = Field(
        0,
        ge=0,
        le=100,
        description="a range that, over this many cycles, closes faster than the robot's own "
        "motion along the beam explains (by closing_cm, in both halves of the window) is "
        "something moving towards it (a robot met head-on), not a wall: it votes nothing, "
        "and the run has company (0: off, the default: on the real simulator five robots at "
        "CycleTime 10 met every figure less often with it; docs/agent.md, eighth round)",
    )
    closing_cm: float = Field(
        6.0,
        gt=0,
        le=100,
        description="…by this much over the window, at least half of it in each half",
    )
    closing_share: float = Field(
        0.5,
        ge=0,
        le=10,
        description="…beyond 1 + this share of the distance driven along the beam (far "
        "readings are coarse)",
    )
    company_cycles: int = Field(
        4,
        ge=1,
        le=1000,
        description="an obstacle seen this many cycles in a row means the robot has company: "
        "from then on glanced walls are re-checked and beams through a side remembered",
    )
    clear_cycles: int = Field(
        4,
        ge=1,
        le=1000,
        description="a blocked cell next to the robot that the beam looking into it sees "
        "empty this many cycles in a row (clear to a third of the way across it) is tried "
        "again at once: what stood there has moved",
    )
    seed: int = Field(0, ge=0, le=2**32 - 1, description="seeds the random wait of rank 0")
    home_pocket_wait_s: float = Field(
        30.0,
        ge=0,
        le=3600,
        description="back home with company met, a robot whose start cell is the only known "
        "way to a cell next to it (a pocket it may shut) holds off finishing this long at "
        "most (home_pocket_quiet_s ends it sooner), "
        "standing there awake: a robot that has finished stays for good and shuts in whatever "
        "explores in there, while one still awake makes room for what comes out (home_yields); "
        "never "
        "past the time limit less budget.margin_s (docs/agent.md, sixteenth round); 0: "
        "finish at once",
    )
    pass_at_junction: bool = Field(
        True,
        description="giving way, the place to pass is a cell off the line entered from a "
        "junction (a cell with three sides or more not walls), not just the nearest cell off "
        "it: round a bend of a corridor the other robot follows, and the two gave way to "
        "each other by turns (docs/agent.md, sixteenth round)",
    )
    home_pocket_quiet_s: float = Field(
        15.0,
        ge=0,
        le=3600,
        description="the pocket hold (home_pocket_wait_s) ends once nothing not a wall has "
        "been seen behind the start or within home_pocket_near moves of it for this long, "
        "from the robot's arrival on: the map cannot tell a pocket from a side never "
        "explored, and a robot shut in shows itself soon (docs/agent.md, twentieth round); "
        "0: the whole wait",
    )
    home_pocket_near: int = Field(
        2,
        ge=0,
        le=100,
        description="what is seen this many moves from the start or nearer (through sides "
        "not known walls) may be on its way into the pocket behind it: it keeps the pocket "
        "hold going (home_pocket_quiet_s)",
    )
    junction_seen_sides: bool = Field(
        False,
        description="with pass_at_junction, a cell the robot has been in is a junction only "
        "by its sides known open: a side it stood by and left undecided (a wall doubted with "
        "company near) made a bend pass for a junction, and the robot made room round the "
        "bend only (docs/agent.md, twentieth round)",
    )
    doubt_after_s: float = Field(
        5.0,
        ge=0,
        le=600,
        description="a wall read within this long before something lasting is seen within a "
        "cell of its line is doubted from then on (as if read with company near): a robot "
        "standing just across a line reads exactly like its wall and is seen as something "
        "only once it moves, often after suspect_s (docs/agent.md, nineteenth round); 0: off",
    )


class BudgetConfig(ConfigModel):
    """The competition's clock: plan every leg to be home before it."""

    time_limit_s: float | None = Field(
        None,
        gt=0,
        description="robot seconds the run may take (CiberRato: its SimTime); the robot plans "
        "to be home before it, cutting the proof short if it must; unset: no limit",
        le=1000000.0,
    )
    margin_s: float = Field(5.0, ge=0, description="kept in reserve beyond the estimates", le=3600)
    estimate_factor: float = Field(
        1.15,
        ge=1,
        description="route time estimates are stretched by this (err on the slow side)",
        le=10,
    )


class WatchdogConfig(ConfigModel):
    """Progress watchdog: a robot that makes no progress recovers instead of waiting."""

    enabled: bool = True
    stall_s: float = Field(
        20.0,
        gt=0,
        description="no new cell, phase change or path step for this long is a stall",
        le=3600,
    )
    settle_cycles: int = Field(
        8, ge=1, description="cycles standing still while walls re-localise the pose", le=1000
    )
    backoff_m: float = Field(
        0.06, ge=0, description="reverse this far when a wall is in front", le=0.5
    )
    backoff_front_cm: float = Field(
        16.0, description="back off only when the front reading is below this", ge=0, le=100
    )
    backoff_max_s: float = Field(
        3.0,
        gt=0,
        le=60,
        description="back off for at most this long: something behind that the approach limit "
        "stops for (another robot) holds the robot still, and it squares up from where it is",
    )


class DeadReckoningConfig(ConfigModel):
    """The pose of a robot without encoders (profile pose source ``commands_and_compass``).

    The heading is a one-state Kalman filter: the motor model predicts it, with
    an uncertainty that grows with how hard the wheels turn; the compass
    corrects it.  Defaults are CiberRato's PathFinder noise levels.
    """

    compass_sigma_deg: float = Field(
        2.0, gt=0, le=90, description="compass noise σ (CiberRato's CompassNoise)"
    )
    compass_step_deg: float = Field(
        1.0, ge=0, le=10, description="the compass reports whole steps of this"
    )
    motor_sigma: float = Field(
        0.015,
        ge=0,
        le=1,
        description="relative noise of each wheel's output per cycle (CiberRato's MotorsNoise)",
    )
    at_rest_share: float = Field(
        0.01,
        ge=0,
        le=1,
        description="wheel outputs below this share of full speed: the robot stands, its "
        "heading is held (the compass's noise would only make it look as if it turned)",
    )
    frame_turn_max_deg: float | None = Field(
        None,
        ge=0,
        le=45,
        description="how far the walls' heading corrections may turn the frame away from "
        "the compass, degrees: past it the compass takes the rest back (0: it takes back "
        "every turn; unset: none, a turn stays in the frame for good; docs/agent.md, 'The "
        "compass and a turn the walls got wrong')",
    )
    max_catch_up_cycles: int = Field(
        50,
        ge=1,
        le=10_000,
        description="cycles the robot is taken to have moved, under its last command, "
        "between two observations (the agent skipped Measures, or some were lost); a "
        "longer gap is counted as this many",
    )


class FleetConfig(ConfigModel):
    """The fleet channel: Pathfinder robots in one CiberRato lab tell each other where they
    are (``agent/fleet.py``, docs/agent.md).  Only CiberRato has a channel; elsewhere
    nothing is heard and this changes nothing.  Another robot's walls only align the two
    frames: they never enter this robot's map."""

    enabled: bool = Field(
        False,
        description="say where this robot is and hear the others; off: say nothing, and "
        "what is heard is ignored",
    )
    hear_cells: float = Field(
        4.0,
        gt=0,
        le=64,
        description="a robot heard is this many cells at most from this one (CiberRato: "
        "8 lab units, a cell is 2)",
    )
    hear_slack_cells: float = Field(
        0.5,
        ge=0,
        le=4,
        description="…plus this much for both poses' dead-reckoning error, when an offset "
        "between two frames is ruled out by a hearing",
    )
    sides_per_say: int = Field(
        6,
        ge=0,
        le=8,
        description="decided sides (walls and openings) sent with each message, round-robin",
    )
    align_sides: int = Field(
        12,
        ge=1,
        le=1000,
        description="an offset between two frames is taken only with this many of the "
        "speaker's sides the same on this robot's map at it…",
    )
    align_contradictions: int = Field(
        1,
        ge=0,
        le=1000,
        description="…at most this many the other way (either map may hold a robot taken "
        "for a wall; more, and an offset taken is given up)…",
    )
    align_margin: int = Field(
        5,
        ge=1,
        le=1000,
        description="…and this many more than at any other offset the hearings allow "
        "(agreeing sides minus contradiction_weight × contradicted ones)",
    )
    contradiction_weight: int = Field(
        3,
        ge=1,
        le=100,
        description="a side the other way counts this many agreeing ones against an offset "
        "(about half a maze's sides are open: a wrong offset agrees on many by chance)",
    )
    sight_votes: int = Field(
        6,
        ge=0,
        le=1000,
        description="an offset is also taken when this many IR sightings of something that "
        "is no wall fit it (a robot heard, moved since its last vote, seen where it says it "
        "is), three times as many as fit any other (0: sightings never place a robot)",
    )
    sight_m: float = Field(
        0.05,
        ge=0,
        le=0.5,
        description="a sighting fits an offset when it lies within the robot's radius plus "
        "this of where the robot says it is",
    )
    align_every_s: float = Field(
        0.5, gt=0, le=60, description="a speaker not yet placed is matched again this often"
    )
    fresh_s: float = Field(
        0.5,
        gt=0,
        le=10,
        description="where a placed robot last said it was counts for this long",
    )
    body_cells: float = Field(
        0.25, gt=0, le=1, description="a robot's radius in cells (CiberRato: half a cell across)"
    )
    body_margin_m: float = Field(
        0.05,
        ge=0,
        le=0.5,
        description="a wall is not written on a line a placed robot's body comes within this "
        "of (its pose is a cycle or two old, and dead-reckoned)",
    )
    company: bool = Field(
        False,
        description="hearing another robot switches the survey's company caution on at once "
        "(off: measured worse, robots then take longer over looks where they meet and "
        "collide more: 0 → 9 collisions on our three-robot lab)",
    )
    company_s: float = Field(
        5.0,
        gt=0,
        le=600,
        description="another robot heard within this long means company near (the caution "
        "the obstacles section switches on after a first sighting)",
    )
    traffic: bool = Field(
        True,
        description="the traffic rule between placed robots (with the channel on): of two "
        "whose next cells conflict (head-on, or both into one cell) the one without the way "
        "(searching against returning, else the higher id) backs off or holds still",
    )
    hold_s: float = Field(
        3.0,
        ge=0,
        le=60,
        description="a robot holding still for one with the way holds at most this long; "
        "then the obstacles' own patience and give-way settle it",
    )
    yield_again_s: float = Field(
        6.0,
        ge=0,
        le=600,
        description="a robot gives way (backs off) to the same robot from the same cell at "
        "most once this long (meanwhile it holds still): backing off again and again is "
        "a livelock",
    )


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
    budget: BudgetConfig = BudgetConfig()
    watchdog: WatchdogConfig = WatchdogConfig()
    obstacles: ObstacleConfig = ObstacleConfig()
    dead_reckoning: DeadReckoningConfig = DeadReckoningConfig()
    fleet: FleetConfig = FleetConfig()

    @model_validator(mode="after")
    def _clamp_within_sensor(self) -> AgentConfig:
        if not self.ir.min_range_cm < self.filter.ir_max_cm:
            raise ValueError(
                f"filter.ir_max_cm ({self.filter.ir_max_cm}) must exceed ir.min_range_cm "
                f"({self.ir.min_range_cm})"
            )
        return self
