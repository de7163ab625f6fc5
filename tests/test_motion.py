import itertools
import math

import pytest

from pathfinder.agent.config import AgentConfig, MotionConfig
from pathfinder.agent.motion import (
    STOP,
    Leg,
    LegPhase,
    Motion,
    SlewLimiter,
    WheelTargets,
    curve,
    rotate_in_place,
    straight_line,
)
from pathfinder.agent.route import RouteDriver
from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.maze.model import Maze
from pathfinder.sim.world import World
from pathfinder.types import Pose, wrap_angle

CFG = MotionConfig()
ROBOT = AgentConfig().robot
MOTION = Motion.for_robot(
    CFG,
    cycle_s=ROBOT.cycle_ms / 1000,
    max_speed_mps=ROBOT.max_speed_mps,
    wheel_base_m=ROBOT.wheel_base_m,
)


def test_slew_limits_change_to_five_per_cycle():
    s = SlewLimiter(5)
    seq = [s.update(WheelTargets(20, 20)) for _ in range(5)]
    assert seq == [(5, 5), (10, 10), (15, 15), (20, 20), (20, 20)]


def test_the_side_that_changes_more_sets_the_pace():
    s = SlewLimiter(5)
    seq = [s.update(WheelTargets(50, 10)) for _ in range(11)]
    # the left wheel needs 50, the right 10: the right follows at a fifth of the pace
    assert seq[:4] == [(5, 1), (10, 2), (15, 3), (20, 4)]
    assert seq[9] == (50, 10)
    assert seq[10] == (50, 10)


def test_slew_reverses_through_zero_and_clamps():
    s = SlewLimiter(5)
    s.left = s.right = 10
    assert [s.update(WheelTargets(-10, 10)) for _ in range(4)] == [
        (5, 10),
        (0, 10),
        (-5, 10),
        (-10, 10),
    ]
    s = SlewLimiter(5)
    s.left = s.right = 98
    assert s.update(WheelTargets(150, 150)) == (100, 100)


def test_rotate_in_place_turns_the_short_way():
    targets, done = rotate_in_place(0.0, math.pi / 2, MOTION)  # turn left
    assert not done and targets.left < 0 < targets.right
    targets, done = rotate_in_place(0.1, -3.0, MOTION)  # −171° is shorter the right way
    assert targets.left > 0 > targets.right
    assert rotate_in_place(0.0, 0.01, MOTION) == (WheelTargets(0, 0), True)


def test_straight_line_steers_back_onto_the_line():
    # the line runs north along x = 0.225; the robot is 3 cm east of it, facing north
    targets, done = straight_line(
        Pose(0.255, 0.3, math.pi / 2), (0.225, 0.225), (0.225, 0.675), MOTION
    )
    assert not done
    assert targets.right > targets.left  # steer left, towards the line
    assert targets.left > 0


def test_straight_line_slows_near_the_goal_and_stops_there():
    far, _ = straight_line(Pose(0.225, 0.3, math.pi / 2), (0.225, 0.225), (0.225, 1.125), MOTION)
    near, _ = straight_line(Pose(0.225, 1.05, math.pi / 2), (0.225, 0.225), (0.225, 1.125), MOTION)
    assert far.left == pytest.approx(CFG.cruise)
    assert near.left < far.left
    assert straight_line(Pose(0.225, 1.12, math.pi / 2), (0.225, 0.225), (0.225, 1.125), MOTION)[1]


def test_curve_wheel_ratio():
    assert curve(40, math.inf, 0.165) == WheelTargets(40, 40)
    c = curve(40, 0.5, 0.165)
    assert c.right > c.left
    assert (c.left + c.right) / 2 == pytest.approx(40)
    assert c.right / c.left == pytest.approx((0.5 + 0.0825) / (0.5 - 0.0825))


def _drive_point_mass(goal_m: float, start_speed: float) -> float:
    """Where a robot that obeys the slew limiter exactly comes to rest, braking by the profile."""
    slew = SlewLimiter(CFG.slew_step)
    slew.left = slew.right = start_speed
    mps_per_unit = ROBOT.max_speed_mps / 100
    x, speed = 0.0, start_speed
    for _ in range(2000):
        pose = Pose(x, 0.0, 0.0)
        targets, done = straight_line(
            pose, (0.0, 0.0), (goal_m, 0.0), MOTION, speed_mps=speed * mps_per_unit
        )
        left, _right = slew.update(targets)
        speed = left
        x += speed * mps_per_unit * ROBOT.cycle_ms / 1000
        if done and speed == 0:
            break
    return x


def test_braking_profile_runs_at_cruise_and_still_stops_at_the_goal():
    far, _ = straight_line(Pose(0.0, 0.0, 0.0), (0.0, 0.0), (1.8, 0.0), MOTION)
    assert far.left == pytest.approx(CFG.cruise)  # 1.8 m out: no braking yet
    # from full cruise the slew limiter alone decides the stop: it must not overshoot
    for goal in (0.45, 0.9, 1.8):
        rest = _drive_point_mass(goal, CFG.cruise)
        assert goal - 0.03 <= rest <= goal + CFG.arrive_m


def test_a_leg_turns_on_the_spot_first_then_drives_and_arrives():
    leg = Leg((0.225, 0.225), (0.225, 1.125))  # due north
    t = leg.step(Pose(0.225, 0.225, 0.0), MOTION)  # facing east, at rest
    assert leg.phase is LegPhase.TURNING and t.left < 0 < t.right
    t = leg.step(Pose(0.225, 0.3, math.pi / 2), MOTION)
    assert leg.phase is LegPhase.DRIVING and t.left > 0 and t.right > 0
    t = leg.step(Pose(0.225, 1.124, math.pi / 2), MOTION)
    assert leg.phase is LegPhase.ARRIVED and t == WheelTargets(0, 0)


def test_a_leg_a_few_centimetres_long_stops_turning_once_driving_reaches_the_goal():
    # The pose from a real run (gen-8x8-seed32-loops0.3, seed 3): 3 cm east of the centre,
    # 0.1 rad off its bearing.  Squaring up to within align_rad never ended there (each
    # turn shifted the pose and the bearing with it): CorrectPosition spun for 20 s.
    goal = (2.925, 2.925)
    pose = Pose(2.9548, 2.9314, -2.882)
    bearing = math.atan2(goal[1] - pose.y, goal[0] - pose.x)
    assert abs(wrap_angle(bearing - pose.theta)) > CFG.align_rad
    leg = Leg((2.9558, 2.9609), goal)
    t = leg.step(pose, MOTION)
    assert leg.phase is LegPhase.DRIVING and t.left > 0 and t.right > 0
    # far from its goal a leg still squares up to align_rad before it drives
    far = Leg((0.225, 0.225), (0.225, 1.125))
    far.step(Pose(0.225, 0.225, math.pi / 2 - 0.1), MOTION)
    assert far.phase is LegPhase.TURNING


def test_a_rolling_leg_steers_out_a_small_error_instead_of_turning_on_the_spot():
    leg = Leg((0.225, 0.225), (0.225, 1.125), phase=LegPhase.DRIVING)
    t = leg.step(Pose(0.225, 0.5, math.pi / 2 + 0.3), MOTION, speed_mps=0.4)
    assert t.left > 0 and t.right > 0 and t.left > t.right  # steering right, still rolling


def test_a_route_turns_its_corners_on_half_cell_arcs_round_the_inner_post():
    c = 0.45
    route = RouteDriver([(0.225, 0.225), (0.225, 0.225 + 2 * c), (0.225 + c, 0.225 + 2 * c)], c / 2)
    kinds = [type(p).__name__ for p in route.pieces]
    assert kinds == ["_Straight", "_Arc", "_Straight"]
    arc = route.pieces[1]
    assert arc.centre == pytest.approx((0.45, 0.9))  # the corner cell's inner corner
    assert arc.sign == -1  # north, then east: a right turn


def test_a_route_runs_into_its_corner_without_stopping():
    c = 0.45
    route = RouteDriver([(0.225, 0.225), (0.225, 0.225 + 2 * c), (0.225 + c, 0.225 + 2 * c)], c / 2)
    kw = {"wheel_base_m": ROBOT.wheel_base_m}
    start = route.step(Pose(0.225, 0.225, math.pi / 2), MOTION, **kw)
    assert start.left > 0 and start.right > 0  # facing the way already: off it goes
    # rolling north, on the arc's entry: it swings right at the corner speed, not stopping
    t = route.step(Pose(0.225, 0.225 + 2 * c - c / 2, math.pi / 2), MOTION, speed_mps=0.35, **kw)
    assert t.left > t.right > 0
    assert (t.left + t.right) / 2 == pytest.approx(CFG.corner_speed, rel=0.1)
    route.step(Pose(0.225 + c, 0.225 + 2 * c, 0.0), MOTION, **kw)
    assert route.arrived


def test_a_route_set_off_from_beside_its_line_first_goes_to_its_start():
    c = 0.45
    # pushed 10 cm east of the centre of the first cell by a reflex
    route = RouteDriver(
        [(0.225, 0.225), (0.225, 0.225 + c)], c / 2, start=Pose(0.325, 0.225, math.pi / 2)
    )
    assert route.rejoin is not None and route.rejoin.end == (0.225, 0.225)
    t = route.step(Pose(0.325, 0.225, math.pi / 2), MOTION, wheel_base_m=ROBOT.wheel_base_m)
    assert t.left > 0 > t.right or t.left < 0 < t.right  # turning to face the centre first


def test_route_append_extends_a_straight_or_adds_a_corner():
    c = 0.45
    route = RouteDriver([(0.225, 0.225), (0.225, 0.675)], c / 2)
    route.append((0.225, 1.125))
    assert route.points == [(0.225, 0.225), (0.225, 1.125)]
    route.append((0.675, 1.125))
    assert len(route.points) == 3 and [type(p).__name__ for p in route.pieces] == [
        "_Straight",
        "_Arc",
        "_Straight",
    ]


def _drive_route(route: RouteDriver, pose: Pose, cycles: int) -> list[Pose]:
    """Close the loop on a kinematic robot: slew limiter, the profile's motor lag, unicycle."""
    return [p for p, _speed in _drive_until(route, pose, cycles)]


def test_an_s_bend_stays_on_its_arcs():
    """Two corners a cell apart turning opposite ways: the wheels swing twice as far.

    The second arc must still run round its inner post at half a cell, so the
    body keeps its clearance (the side sensors read the walls it expects, and
    no reflex fires mid-route).
    """
    c = 0.45
    h = c / 2
    # north, right into the east at (0, 1), left back into the north at (1, 1)
    points = [(h, h), (h, c + h), (c + h, c + h), (c + h, 3 * c + h)]
    route = RouteDriver(points, h)
    poses = _drive_route(route, Pose(h, h, math.pi / 2), 400)
    assert route.arrived
    second = route.pieces[2]
    assert type(second).__name__ == "_Arc" and second.sign == 1
    ox, oy = second.centre
    # while in the second corner cell, how far from its arc's radius the robot runs
    inside = [p for p in poses if c <= p.x <= 2 * c and c <= p.y <= 2 * c]
    worst = max(abs(math.hypot(p.x - ox, p.y - oy) - h) for p in inside)
    assert worst < 0.03


def _spin(motion: Motion, robot, target: float, cycles: int = 120) -> tuple[float, int]:
    """Turn in place from rest towards ``target`` through the slew limiter and motor lag.

    Returns the heading error once the robot has come to rest after the turn
    said it was done, and the cycles that took.
    """
    slew = SlewLimiter(motion.config.slew_step)
    dt = robot.cycle_ms / 1000
    units = robot.max_speed_mps / 100.0
    wl = wr = omega = theta = 0.0
    done_at = None
    for i in range(cycles):
        targets, done = rotate_in_place(theta, target, motion, omega)
        if done and done_at is None:
            done_at = i
        cl, cr = slew.update(STOP if done_at is not None else targets)
        wl += (cl - wl) * robot.motor_lag
        wr += (cr - wr) * robot.motor_lag
        omega = (wr - wl) * units / robot.wheel_base_m
        theta += omega * dt
    assert done_at is not None
    return math.degrees(abs(target - theta)), done_at


def test_a_fast_turn_in_place_plans_for_the_motor_lag():
    """The CiberRato robot's motors keep turning it for a cycle or two after a stop.

    Braking that plans with the turn the lag still adds ends the turn in line;
    without it the robot swings past and sets off askew (it drove into a wall
    that way on one of our labs).
    """
    from pathfinder.robots.ciberrato import ROBOT

    config = ROBOT.agent_config(AgentConfig())
    robot = config.robot
    assert config.motion.turn_lead_s > 0

    def motion_of(cfg: MotionConfig) -> Motion:
        return Motion.for_robot(
            cfg,
            cycle_s=robot.cycle_ms / 1000,
            max_speed_mps=robot.max_speed_mps,
            wheel_base_m=robot.wheel_base_m,
        )

    planned, _ = _spin(motion_of(config.motion), robot, math.pi / 2)
    unplanned, _ = _spin(
        motion_of(config.motion.model_copy(update={"turn_lead_s": 0.0})), robot, math.pi / 2
    )
    assert planned < 2.0  # degrees: within about the alignment tolerance
    assert unplanned > 2 * planned


def _spin_in_simulator(cfg: MotionConfig, target: float) -> float:
    """A turn in place from rest in our simulator (no noise); degrees off ``target`` at rest."""
    motion = Motion.for_robot(
        cfg,
        cycle_s=ROBOT.cycle_ms / 1000,
        max_speed_mps=ROBOT.max_speed_mps,
        wheel_base_m=ROBOT.wheel_base_m,
    )
    world = World(Maze.from_walls(1, 1, []), SimConfig(noise=NoiseConfig.preset("none")), 0)
    slew = SlewLimiter(cfg.slew_step)
    theta, omega, done = world.true_pose.theta, 0.0, False
    for _ in range(150):
        targets, aligned = rotate_in_place(theta, target, motion, omega)
        done = done or aligned
        world.step(*slew.update(STOP if done else targets))
        now = world.true_pose.theta
        omega, theta = wrap_angle(now - theta) / (ROBOT.cycle_ms / 1000), now
    assert done and abs(omega) < 1e-3
    return abs(math.degrees(wrap_angle(target - theta)))


def test_the_mr32_ends_a_quarter_turn_in_place_in_line():
    """Its motors lag too: braking that did not plan for it swung the robot past.

    In the simulator without noise a quarter turn ended 4.5° past (in the bench's
    runs, setting off at once, a median 10°).

    Set off that askew, a look far ahead met a side wall instead of the far wall
    it predicted, and mapped a wall that is not there (16x16-loops, seed 2).
    """
    assert CFG.turn_lead_s > 0
    planned = _spin_in_simulator(CFG, 0.0)
    unplanned = _spin_in_simulator(CFG.model_copy(update={"turn_lead_s": 0.0}), 0.0)
    assert planned < 1.5
    assert unplanned > 3.0


def test_no_turn_lead_leaves_a_turn_as_it_was():
    # none configured: the same commands whatever the turn rate
    motion = Motion.for_robot(
        CFG.model_copy(update={"turn_lead_s": 0.0}),
        cycle_s=ROBOT.cycle_ms / 1000,
        max_speed_mps=ROBOT.max_speed_mps,
        wheel_base_m=ROBOT.wheel_base_m,
    )
    for omega in (-3.0, 0.0, 2.5):
        assert rotate_in_place(0.0, 1.0, motion, omega) == rotate_in_place(0.0, 1.0, motion)


def test_setting_off_from_rest_at_a_corner_does_not_spin_round_past_its_exit():
    """A reflex can stop the robot right at a corner's arc; the route then starts there.

    Driven from rest, the arc's wheel speeds only turn the robot on the spot, on
    round past the exit.  The route sets off from the corner cell instead: to
    its centre, a quarter turn, and on.
    """
    c = 0.45
    h = c / 2
    points = [(h, h), (h, c + h), (c + h, c + h)]  # north, then east at (0, 1)
    start = Pose(h + 0.05, c - 0.01, math.pi / 2)  # at rest 1 cm before the arc, pushed aside
    route = RouteDriver(points, h, start=start)
    poses = _drive_route(route, start, 400)
    assert route.arrived
    turned = sum(
        abs(math.remainder(b.theta - a.theta, math.tau)) for a, b in itertools.pairwise(poses)
    )
    assert turned < math.radians(150)  # a quarter turn and squaring up: not a spin (≈ 450°)
    end = poses[-1]
    assert math.dist((end.x, end.y), points[-1]) < 0.03


def _drive_until(
    route: RouteDriver, pose: Pose, cycles: int, hook=None, motion: Motion = MOTION
) -> list[tuple[Pose, float]]:
    """Drive ``route`` in closed loop (slew limiter, the profile's motor lag, unicycle).

    ``hook(pose, speed, omega)`` is called every cycle before the route steps (to
    extend the route on the way, as the explorer does); returns (pose, speed) each cycle.
    """
    slew = SlewLimiter(CFG.slew_step)
    dt = ROBOT.cycle_ms / 1000
    units = ROBOT.max_speed_mps / 100.0
    wl = wr = omega = speed = 0.0
    out = [(pose, 0.0)]
    for _ in range(cycles):
        if route.arrived:
            break
        if hook is not None:
            hook(pose, speed, omega)
        t = route.step(pose, motion, wheel_base_m=ROBOT.wheel_base_m, omega=omega, speed_mps=speed)
        cl, cr = slew.update(t)
        wl += (cl - wl) * ROBOT.motor_lag
        wr += (cr - wr) * ROBOT.motor_lag
        speed = (wl + wr) / 2 * units
        omega = (wr - wl) * units / ROBOT.wheel_base_m
        theta = pose.theta + omega * dt / 2
        pose = Pose(
            pose.x + speed * dt * math.cos(theta),
            pose.y + speed * dt * math.sin(theta),
            pose.theta + omega * dt,
        )
        out.append((pose, speed))
    return out


def test_a_corner_decided_too_late_for_the_half_cell_arc_is_taken_on_a_tighter_one():
    """The explorer may learn a cell's sides only ~25 cm before its centre (just out of an arc).

    Too late for the half-cell arc, the corner is taken on a tighter, slower one
    instead of braking to a stop, turning on the spot and setting off again; the
    robot keeps rolling and stays in the corridor.
    """
    c = 0.45
    h = c / 2
    route = RouteDriver([(h, h), (h, 2 * c + h)], h)  # north two cells, to (0, 2)
    decided: list[float] = []

    def decide(pose: Pose, speed: float, omega: float) -> None:
        left = 2 * c + h - pose.y
        if decided or left > 0.25:  # the half-cell arc needs 27 cm at this speed
            return
        r = route.corner_radius(pose, MOTION, ROBOT.wheel_base_m, speed, omega, turn=-1)
        # the half-cell arc needs more room than is left; with tight corners off, no corner
        off = CFG.model_copy(update={"tight_corner_m": h})
        plain = Motion.for_robot(
            off,
            cycle_s=ROBOT.cycle_ms / 1000,
            max_speed_mps=ROBOT.max_speed_mps,
            wheel_base_m=ROBOT.wheel_base_m,
        )
        assert route.corner_radius(pose, plain, ROBOT.wheel_base_m, speed, omega, turn=-1) is None
        assert r is not None and CFG.tight_corner_m <= r < h
        route.append((c + h, 2 * c + h), r)  # right, into (1, 2)
        decided.append(r)

    trace = _drive_until(route, Pose(h, h, math.pi / 2), 400, decide)
    assert decided and route.arrived
    end, _ = trace[-1]
    assert math.dist((end.x, end.y), (c + h, 2 * c + h)) < 0.05  # at the centre it stops at
    # from the decision until it is in the next cell, it never comes to a stop
    after = [(p, v) for p, v in trace if p.y > 2 * c + h - 0.25 and p.x < c + 0.05]
    assert min(v for _p, v in after[1:]) > 0.1
    # and it keeps clear of the corner cell's walls (body radius 10 cm in a 45 cm cell)
    assert all(p.y < 3 * c - 0.1 and p.x > 0.1 for p, _v in trace)


def test_a_straight_past_its_goal_facing_back_drives_to_it_instead_of_backing_away():
    # Backing up along the line would take a robot facing the other way further off.
    goal = (0.0, 0.0)
    pose = Pose(0.1, 0.06, math.pi)  # 10 cm past the goal of a west→east line, 6 cm off it
    targets, done = straight_line(pose, (-1.0, 0.0), goal, MOTION, moving=True)
    assert not done
    # facing west, the goal is ahead of it: it drives forward, not back (eastwards)
    assert targets.left > 0 and targets.right > 0


def test_pushed_aside_past_a_routes_start_it_does_not_drive_back_to_it():
    """A reflex left the robot half-way into the next cell, a few cm off the line.

    Driving back to the route's first point took it back into the cell it had
    left (two cells more on the way home); it steers back onto the line instead.
    """
    c = 0.45
    h = c / 2
    points = [(h, h), (h + 2 * c, h)]  # east along the row, from (0, 0) to (2, 0)
    start = Pose(h + 0.2, h + 0.06, 0.0)  # 20 cm along, 6 cm off the line, at rest
    route = RouteDriver(points, h, start=start)
    trace = _drive_until(route, start, 400)
    assert route.arrived
    assert min(p.x for p, _v in trace) > h + 0.15  # never back towards (0, 0)'s centre


@pytest.mark.parametrize("wide_m", [0.0, 0.04])
def test_out_of_a_corner_the_robot_turns_onto_the_next_line_not_past_it(wide_m: float) -> None:
    """The turn runs on while the wheels swing out of the arc and the motors lag behind.

    Handed over only once the arc's bearing was done, the robot swung 14° past the
    next straight's heading (20° when it came in wide of the arc, pushed out by the
    last corner), drifted across the corridor and set off the side reflex.
    """
    c = 0.45
    h = c / 2
    # north into the corner cell (0, 1), right, then east two cells; set off from (0, 0)
    # `wide_m` west of the line: wide of a right-hand corner
    points = [(h, h), (h, c + h), (3 * c + h, c + h)]
    route = RouteDriver(points, h, start=Pose(h - wide_m, h, math.pi / 2), rejoin_m=0.05)
    poses = _drive_route(route, Pose(h - wide_m, h, math.pi / 2), 400)
    assert route.arrived
    after = [p for p in poses if p.x > c]  # out of the corner cell, on the way east
    past = max(-math.degrees(wrap_angle(p.theta)) for p in after)  # turned right of east
    assert past < 8.0
    assert max(abs(p.y - (c + h)) for p in after) < 0.03  # and stays on the line


def test_the_known_route_profile_brakes_harder_within_the_same_slew_limit():
    known = MOTION.with_config(CFG.for_known_route())
    assert known.config.cruise == 100.0 and known.corner_speed == 70.0
    assert known.config.arc_lead_s == 0.1 and CFG.arc_lead_s == 0.0  # exploring: as it was
    # braking from cruise to rest takes the same slew limit's share: v² / 2a
    share = known.config.brake_share / CFG.brake_share
    assert known.linear_brake**2 == pytest.approx(MOTION.linear_brake**2 * share)
    assert known.config.slew_step == CFG.slew_step  # the limiter itself is the robot's
    disabled = CFG.known_route.model_copy(update={"enabled": False})
    off = CFG.model_copy(update={"known_route": disabled})
    assert off.for_known_route() is off


def test_a_known_route_is_driven_faster_on_the_same_arcs():
    """The known-route profile: the same S-bend and straights, in less time, on its arcs."""
    c = 0.45
    h = c / 2
    points = [(h, h), (h, c + h), (c + h, c + h), (c + h, 4 * c + h)]
    known = MOTION.with_config(CFG.for_known_route())
    cycles = {}
    for name, motion in (("explore", MOTION), ("known", known)):
        route = RouteDriver(points, h)
        poses = [p for p, _ in _drive_until(route, Pose(h, h, math.pi / 2), 600, motion=motion)]
        assert route.arrived
        cycles[name] = len(poses)
        second = route.pieces[2]
        ox, oy = second.centre
        inside = [p for p in poses if c <= p.x <= 2 * c and c <= p.y <= 2 * c]
        assert max(abs(math.hypot(p.x - ox, p.y - oy) - h) for p in inside) < 0.04
        # out of the S-bend at the outer wheel's limit: within 4 cm of the last line
        assert max(abs(p.x - (c + h)) for p in poses if p.y > 2.5 * c) < 0.04
    assert cycles["known"] < 0.9 * cycles["explore"]


def test_a_known_route_set_off_beside_its_line_heads_back_onto_it_from_the_start():
    """Squared up to the line's own heading beside a wall, the side reflex fired the moment
    the robot moved, it turned away, squared up again, and so on for seconds.  On a known
    route (no looks to take) it sets off already steering back onto the line."""
    c = 0.45
    h = c / 2
    points = [(h, h), (h, 4 * c + h)]  # north along x = h
    start = Pose(h - 0.04, h + 0.1, math.pi / 2)  # 4 cm west of the line, facing north
    known = MOTION.with_config(CFG.for_known_route())
    first = RouteDriver(points, h, start=start).step(start, known, wheel_base_m=ROBOT.wheel_base_m)
    assert first.left > 0 > first.right  # a turn on the spot to the right, towards the line
    squared = RouteDriver(points, h, start=start).step(
        start, MOTION, wheel_base_m=ROBOT.wheel_base_m
    )
    assert squared.left > 0 and squared.right > 0  # exploring: squared up already, drives
    route = RouteDriver(points, h, start=start)
    poses = [p for p, _ in _drive_until(route, start, 400, motion=known)]
    assert route.arrived
    assert min(p.x for p in poses) >= start.x - 0.005  # never nearer the west wall
    assert all(abs(p.x - h) < 0.02 for p in poses if p.y > 2 * c)  # on its line


def test_a_route_ended_short_stops_before_its_last_centre():
    c = 0.45
    route = RouteDriver([(0.225, 0.225), (0.225, 0.225 + 2 * c)], c / 2)
    route.end_short(0.1)
    assert route.goal == pytest.approx((0.225, 0.225 + 2 * c - 0.1))
    route.end_short(5.0)  # longer than its last straight: left as it is
    assert route.goal == pytest.approx((0.225, 0.225 + 2 * c - 0.1))


def test_a_route_set_off_while_still_turning_waits_for_the_turn_to_die_down():
    # Handed over by a reflex in the middle of an arc: on the line's heading now, but
    # turning at 2 rad/s, which the slew limiter and the motors' lag carry on for a while.
    c = 0.45
    route = RouteDriver([(0.225, 0.225), (0.225, 0.225 + 3 * c)], c / 2)
    kw = {"wheel_base_m": ROBOT.wheel_base_m, "speed_mps": 0.3}
    pose = Pose(0.225, 0.3, math.pi / 2)
    assert route.step(pose, MOTION, omega=-2.0, **kw) == STOP
    t = RouteDriver([(0.225, 0.225), (0.225, 0.225 + 3 * c)], c / 2).step(pose, MOTION, **kw)
    assert t.left > 0 and t.right > 0  # not turning: it drives on


def _staircase_drive(diagonals: bool) -> tuple[RouteDriver, list[Pose]]:
    """A known route north, then a staircase of four corners (E, N, E, N), then north."""
    c = 0.45
    h = c / 2
    cells = [(0, 0), (0, 2), (1, 2), (1, 3), (2, 3), (2, 5)]
    points = [(x * c + h, y * c + h) for x, y in cells]
    known = MOTION.with_config(CFG.for_known_route())
    route = RouteDriver(points, h, diagonals=diagonals, eighth_radius=c)
    poses = [p for p, _ in _drive_until(route, Pose(h, h, math.pi / 2), 600, motion=known)]
    return route, poses


def test_a_known_staircase_is_driven_on_the_diagonal_faster_and_clear_of_the_posts():
    """Corners a cell apart turning left and right in turn: one straight line at 45°.

    Through the edge middles of the corner cells instead of four half-cell arcs
    at corner speed, the robot runs at cruise; the line keeps 15.9 cm from the
    posts on either side, so the 20 cm body stays clear of every post.
    """
    c = 0.45
    arcs_route, arcs = _staircase_drive(False)
    diagonal_route, diagonal = _staircase_drive(True)
    assert arcs_route.arrived and diagonal_route.arrived
    assert diagonal_route.staircases == [(1, 4)] and arcs_route.staircases == []
    assert len(diagonal) < 0.9 * len(arcs)
    posts = [(i * c, j * c) for i in range(5) for j in range(8)]
    body = ROBOT.body_radius_m + 0.01 * math.sqrt(2)  # to a 2 cm post's corner
    clearance = min(math.dist((p.x, p.y), post) for p in diagonal for post in posts) - body
    assert clearance > 0.025
    # on the diagonal itself (between the two eighth turns) it holds the 45° line
    line = [p for p in diagonal if 2.3 * c < p.y < 3.2 * c]
    assert line and max(abs((p.y - p.x) - 1.5 * c) / math.sqrt(2) for p in line) < 0.02


def _known_corner(wide_radius: float | None) -> tuple[RouteDriver, list[Pose]]:
    """A known route: north three cells, a right-hand corner, east three cells."""
    c = 0.45
    h = c / 2
    points = [(h, h), (h, 3 * c + h), (3 * c + h, 3 * c + h)]
    known = MOTION.with_config(CFG.for_known_route())
    route = RouteDriver(points, h, wide_radius=wide_radius)
    poses = [p for p, _ in _drive_until(route, Pose(h, h, math.pi / 2), 600, motion=known)]
    return route, poses


def test_a_known_corner_between_long_straights_is_taken_on_a_wider_arc_sooner_and_clear():
    """Two cells or more of straight either side: the arc widens to 0.75 of a cell.

    Its outer wheel runs as fast as on the half-cell arc, so the corner is taken
    faster; the robot still leaves it on the next straight's grid line and keeps
    clear of the inner post it now passes closer.  (On our simulator's benchmark it
    shortened no return, so ``corner_radius_cells`` is 0.5, off, by default.)
    """
    c = 0.45
    h = c / 2
    wide = 0.75 * c
    assert CFG.known_route.corner_radius_cells == 0.5  # off unless a tuner sets it
    half_route, half = _known_corner(None)
    wide_route, wider = _known_corner(wide)
    assert half_route.arrived and wide_route.arrived
    arcs = [p for p in wide_route.pieces if not hasattr(p, "last")]
    assert [round(a.radius, 4) for a in arcs] == [round(wide, 4)]
    saved_s = (len(half) - len(wider)) * ROBOT.cycle_ms / 1000
    assert saved_s >= 0.06  # robot seconds, on one corner (the kinematic model: 0.08)
    post = (c, 3 * c)  # the inner post: the corner cell's south-east corner
    body = ROBOT.body_radius_m + 0.01 * math.sqrt(2)  # to a 2 cm post's corner
    clearance = min(math.dist((p.x, p.y), post) for p in wider) - body
    assert clearance > 0.05
    after = [p for p in wider if p.x > 1.5 * c]  # out of the corner, on the way east
    assert max(abs(p.y - (3 * c + h)) for p in after) < 0.03
    assert max(-math.degrees(wrap_angle(p.theta)) for p in after) < 8.0


def test_corners_a_cell_apart_keep_the_half_cell_arc():
    """An S-bend's straight between its corners holds no wider arc: half a cell each."""
    c = 0.45
    h = c / 2
    points = [(h, h), (h, 3 * c + h), (c + h, 3 * c + h), (c + h, 6 * c + h)]
    route = RouteDriver(points, h, wide_radius=0.75 * c)
    arcs = [p for p in route.pieces if not hasattr(p, "last")]
    assert [a.radius for a in arcs] == [h, h]
    # set off two cells along the first straight: too near the first corner to widen it
    late = RouteDriver(
        [(h, h), (h, 3 * c + h), (4 * c + h, 3 * c + h)],
        h,
        wide_radius=0.75 * c,
        start=Pose(h, 2 * c + h, math.pi / 2),
    )
    assert [p.radius for p in late.pieces if not hasattr(p, "last")] == [h]


def test_the_route_timer_prices_a_wider_corner_as_it_is_driven():
    """The return estimate follows the driver: the wide arc's time, not the half-cell's."""
    from pathfinder.agent.route_timing import RouteTimer
    from pathfinder.types import Heading

    agent = AgentConfig()
    c = 0.45
    cells = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3)]
    for radius_cells in (0.5, 0.75):
        known = CFG.known_route.model_copy(update={"corner_radius_cells": radius_cells})
        motion = CFG.model_copy(update={"known_route": known})
        timer = RouteTimer.for_robot(motion, agent.robot, agent.budget, c)
        estimate = timer.route_s(cells, Heading.N) / agent.budget.estimate_factor
        wide = radius_cells * c if radius_cells > 0.5 else None
        route, poses = _known_corner(wide)
        assert route.arrived
        driven = len(poses) * ROBOT.cycle_ms / 1000
        assert estimate == pytest.approx(driven, rel=0.03)
