"""The simulated world: motion, walls, sensors and odometry, as the runtime would see them."""

from __future__ import annotations

import math
import random
import statistics

import pytest

from pathfinder.config import IRModelConfig, NoiseConfig, SimConfig
from pathfinder.maze.files import load_builtin
from pathfinder.maze.model import Maze
from pathfinder.sim.raycast import distance_to_rect
from pathfinder.sim.world import World
from pathfinder.types import Heading, Pose, wrap_angle

NONE = SimConfig(noise=NoiseConfig.preset("none"))
DEFAULT = SimConfig()
C = DEFAULT.arena.cell_m
FACE = DEFAULT.arena.wall_thickness_m / 2  # wall centre-line to its face


def drive(world: World, left: float, right: float, seconds: float) -> None:
    for _ in range(round(seconds * 1000 / world.config.robot.cycle_ms)):
        world.step(left, right)


def test_robot_starts_at_the_centre_of_the_start_cell_facing_the_start_heading() -> None:
    maze = Maze.from_walls(3, 3, [], start=(2, 1), heading=Heading.W)
    world = World(maze, NONE, seed=0)
    assert world.true_pose == Pose(2.5 * C, 1.5 * C, math.pi)
    assert world.true_cell == (2, 1)
    r = world.read_sensors()
    assert (r.x_mm, r.y_mm, r.theta_mrad, r.ticks_left, r.ticks_right, r.t_ms) == (0,) * 6


def test_same_seed_same_frames_and_another_seed_differs() -> None:
    maze = load_builtin("8x8-loops-a")

    def frames(seed: int) -> list[object]:
        world = World(maze, DEFAULT, seed)
        out = []
        for i in range(150):
            world.step(60, 60 if i % 40 < 30 else -60)
            out.append(world.read_sensors())
        return out

    assert frames(5) == frames(5)
    assert frames(5) != frames(6)


def test_commands_map_to_wheel_speed_and_odometry_follows_without_noise() -> None:
    world = World(Maze.from_walls(1, 8, []), NONE, seed=0)
    drive(world, 50, 50, 1.0)  # spin-up: the motor lag settles in well under a second
    y0 = world.true_pose.y
    drive(world, 50, 50, 2.0)
    assert world.true_pose.y - y0 == pytest.approx(0.5 * 0.63 * 2.0, rel=1e-6)
    r = world.read_sensors()
    assert r.x_mm == pytest.approx((world.true_pose.y - 0.5 * C) * 1000, abs=1)
    assert r.ticks_left == r.ticks_right
    assert r.ticks_left == pytest.approx(r.x_mm / (math.pi * 80.6) * 1000, abs=2)
    assert r.t_ms == 3000


def test_turning_in_place_is_tracked_by_the_odometry_without_noise() -> None:
    world = World(Maze.from_walls(1, 1, []), NONE, seed=0)
    drive(world, -30, 30, 0.8)
    assert world.true_pose.x == pytest.approx(0.5 * C) and world.true_pose.y == pytest.approx(
        0.5 * C
    )
    turned = wrap_angle(world.true_pose.theta - math.pi / 2)
    assert 1.4 < turned < 2.0  # counter-clockwise: 0.19 m/s per wheel on a 0.165 m base
    r = world.read_sensors()
    assert r.theta_mrad / 1000 == pytest.approx(turned, abs=0.005)


def test_driving_into_the_end_wall_never_overlaps_and_counts_the_collision() -> None:
    maze = Maze.from_walls(1, 5, [])
    world = World(maze, DEFAULT, seed=3)
    rects = world.grid.rectangles()
    radius = DEFAULT.robot.body_radius_m
    for _ in range(1000):  # 10 s of physics steps, checked after each one
        world.advance(60, 60, 1)
        p = world.true_pose
        assert min(distance_to_rect(p.x, p.y, r) for r in rects) >= radius - 1e-9
    assert world.collisions >= 1
    assert world.true_cell == (0, 4)
    assert world.true_pose.y > 5 * C - FACE - radius - 0.01  # pressed against the end wall
    # The wheels kept turning against the wall: the odometry overshoots the body by metres.
    odometry_forward = world.read_sensors().x_mm / 1000
    assert odometry_forward - (world.true_pose.y - 0.5 * C) > 1.5


def ir_distance_cm(adc: int, ir: IRModelConfig) -> float:
    """The paper's conversion, as the agent applies it."""
    return ir.gain / (adc - ir.offset)


def face_the_east_wall(world: World, d_cm: float) -> None:
    """Put the front sensor d_cm from the inner face of the east outer wall."""
    face = world.maze.width * C - FACE
    sensor = next(s for s in world.config.robot.ir_sensors if s.name == "front")
    world.teleport(Pose(face - sensor.radius_m - d_cm / 100, 1.5 * C, 0.0))


@pytest.mark.parametrize("d_cm", [12.0, 20.0, 30.0, 50.0])
def test_ir_reading_inverts_with_the_papers_law_without_noise(d_cm: float) -> None:
    world = World(Maze.from_walls(3, 3, []), NONE, seed=0)
    face_the_east_wall(world, d_cm)
    measured = ir_distance_cm(world.read_sensors().ir_front, NONE.ir)
    # Only the ADC rounding (half a count) remains: d^2 / gain * 0.5, with margin.
    assert measured == pytest.approx(d_cm, abs=0.6 * d_cm**2 / NONE.ir.gain)


@pytest.mark.parametrize("d_cm", [12.0, 20.0, 30.0, 50.0])
def test_ir_reading_with_default_noise_stays_within_four_sigma(d_cm: float) -> None:
    """sigma_d = sqrt((rel·d)^2 + (sigma_adc·d^2/gain)^2): 0.15 cm at 12 cm, 1.7 cm at 50 cm."""
    world = World(Maze.from_walls(3, 3, []), DEFAULT, seed=11)
    face_the_east_wall(world, d_cm)
    ir, nz = DEFAULT.ir, DEFAULT.noise
    sigma = math.hypot(nz.ir_sigma_rel * d_cm, nz.ir_sigma_adc * d_cm**2 / ir.gain)
    rounding = 0.6 * d_cm**2 / ir.gain
    readings = [ir_distance_cm(world.read_sensors().ir_front, ir) for _ in range(50)]
    assert all(abs(m - d_cm) <= 4 * sigma + rounding for m in readings), readings
    assert statistics.fmean(readings) == pytest.approx(
        d_cm, abs=4 * sigma / math.sqrt(50) + rounding
    )
    assert statistics.stdev(readings) > 0.3 * sigma  # the noise is really there


def test_ir_beyond_max_range_reports_the_far_limit() -> None:
    world = World(Maze.from_walls(1, 5, []), NONE, seed=0)  # 2 m of open corridor ahead
    far = round(NONE.ir.gain / NONE.ir.max_range_cm + NONE.ir.offset)
    near = round(NONE.ir.gain / NONE.ir.min_range_cm + NONE.ir.offset)
    r = world.read_sensors()
    assert r.ir_front == far
    world.teleport(Pose(0.5 * C, 5 * C - FACE - 0.1 - 0.02, math.pi / 2))  # 2 cm from the wall
    assert world.read_sensors().ir_front == near  # closer than min range reads as min range


@pytest.mark.parametrize("beam_deg", [4.0, 12.0])
def test_side_sensors_see_the_side_walls_at_45_degrees(beam_deg: float) -> None:
    # The world casts its rays across the beam the profile gives each sensor: the one
    # width the agent assumes too, so tuning it changes what both see.
    sensors = tuple(
        s.model_copy(update={"beam_half_angle_deg": beam_deg}) for s in NONE.robot.ir_sensors
    )
    config = NONE.model_copy(
        update={"robot": NONE.robot.model_copy(update={"ir_sensors": sensors})}
    )
    world = World(Maze.from_walls(1, 3, []), config, seed=0)
    world.teleport(Pose(0.5 * C, 1.5 * C, math.pi / 2))
    r = world.read_sensors()
    # Sensor 0.1 m out at 45°, the side face C/2 - FACE from the centre line; the cone's
    # ray nearest to the wall normal (45° - half-angle off it) gives the shortest hit.
    gap = C / 2 - FACE - 0.1 * math.sin(math.pi / 4)
    expected = gap / math.cos(math.radians(45 - beam_deg)) * 100
    assert ir_distance_cm(r.ir_left, NONE.ir) == pytest.approx(expected, rel=0.01)
    assert ir_distance_cm(r.ir_right, NONE.ir) == pytest.approx(expected, rel=0.01)


def test_ground_is_black_over_start_and_target_squares_only() -> None:
    maze = Maze.from_walls(3, 1, [], start=(0, 0), heading=Heading.N, targets=[(2, 0)])
    world = World(maze, NONE, seed=0)
    assert world.read_sensors().ground == 0b11111  # centred on the start square
    world.teleport(Pose(1.5 * C, 0.5 * C, math.pi / 2))
    assert world.read_sensors().ground == 0
    world.teleport(Pose(2.5 * C, 0.5 * C, 0.0))
    assert world.read_sensors().ground == 0b11111
    # Facing north astride the start square's east edge: the left three sensors see it.
    edge = 0.5 * C + DEFAULT.arena.area_size_m / 2 - DEFAULT.robot.ground_sensor_spacing_m / 2
    world.teleport(Pose(edge, 0.5 * C, math.pi / 2))
    assert world.read_sensors().ground == 0b00111
    world.teleport(Pose(edge, 0.5 * C, -math.pi / 2))  # facing south: mirrored
    assert world.read_sensors().ground == 0b11100


def test_ground_bits_anywhere_are_the_black_squares_under_each_sensor() -> None:
    # Every pose, near a black square or far from all of them, reads what each sensor's
    # point has beneath it (read skips the points of a robot far from every square).
    maze = Maze.from_walls(3, 3, [], start=(0, 0), heading=Heading.N, targets=[(2, 2), (1, 2)])
    world = World(maze, NONE, seed=0)
    rc, ground = NONE.robot, world.ground
    rng = random.Random(5)
    black_reads = 0
    for _ in range(4000):
        x, y = rng.uniform(0.05, 3 * C - 0.05), rng.uniform(0.05, 3 * C - 0.05)
        th = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(th), math.sin(th)
        expected = 0
        for i in range(5):
            fx, ly = rc.ground_sensor_forward_m, (2 - i) * rc.ground_sensor_spacing_m
            if ground.is_black(x + c * fx - s * ly, y + s * fx + c * ly):
                expected |= 1 << i
        assert ground.read(x, y, c, s) == expected, (x, y, th)
        black_reads += expected != 0
    assert black_reads > 100  # the poses did reach the squares


def test_ground_flip_probability_one_inverts_every_bit() -> None:
    config = SimConfig(
        noise=NoiseConfig.preset("none").model_copy(update={"ground_flip_prob": 1.0})
    )
    world = World(Maze.from_walls(2, 1, []), config, seed=0)
    assert world.read_sensors().ground == 0


def test_reset_odometry_restarts_the_pose_but_not_the_ticks() -> None:
    world = World(Maze.from_walls(1, 4, []), DEFAULT, seed=1)
    drive(world, 40, 40, 1.0)
    before = world.read_sensors()
    world.reset_odometry()
    after = world.read_sensors()
    assert before.x_mm > 100 and (after.x_mm, after.y_mm, after.theta_mrad) == (0, 0, 0)
    assert (after.ticks_left, after.ticks_right) == (before.ticks_left, before.ticks_right)


def test_a_robot_that_does_not_fit_the_start_cell_is_refused() -> None:
    config = SimConfig(robot=SimConfig().robot.model_copy(update={"body_radius_m": 0.3}))
    with pytest.raises(ValueError, match="does not fit in start cell"):
        World(Maze.from_walls(2, 2, []), config, seed=0)


def drive_straight_10_m(seed: int, noise: NoiseConfig) -> tuple[float, float]:
    """Odometry position error after 10 m (true path) straight north in an open 24 x 24 arena.

    Returns the error and what the wheel-diameter mismatch alone predicts: the
    odometry believes it drives straight while the body turns (kR - kL)/B per
    metre, so the gap grows as L^2/2 · (kR - kL)/B.
    """
    maze = Maze.from_walls(24, 24, [], start=(12, 0), heading=Heading.N)
    world = World(maze, SimConfig(noise=noise), seed)
    start = world.true_pose
    while world.distance_travelled_m < 10.0:
        world.step(60, 60)
    assert world.collisions == 0
    believed = start.compose(world.odometry_pose)  # boot frame -> arena frame
    true = world.true_pose
    error = math.hypot(believed.x - true.x, believed.y - true.y)
    d_left, d_right = world.true_wheel_diameters
    mismatch = abs(d_right - d_left) / DEFAULT.robot.wheel_diameter_m / world.true_wheel_base_m
    return error, mismatch * 10.0**2 / 2


def test_odometry_drift_over_10_m_with_default_noise_is_real_and_bounded() -> None:
    """Seeds 0-4: errors 0.11, 0.18, 0.30, 1.26, 0.18 m, mean 0.40 m (4.0 % of 10 m).

    Over 20 seeds the mean is 0.37 m and the worst 1.3 m (docs/robot-model.md).
    Each error must match the diameter-mismatch prediction within 0.3 m, three
    standard deviations of the heading random walk that per-step slip adds
    (sigma_theta = sqrt(2)·slip·step/B·sqrt(steps) ≈ 0.017 rad, i.e. ≈ 0.1 m
    sideways at 10 m); the mean must stay under 5 % of the distance.
    """
    results = [drive_straight_10_m(seed, DEFAULT.noise) for seed in range(5)]
    for error, predicted in results:
        assert error > 0.001
        assert abs(error - predicted) < 0.3, (error, predicted)
    assert statistics.fmean(e for e, _ in results) < 0.05 * 10.0


def test_odometry_is_exact_up_to_tick_rounding_without_noise() -> None:
    error, predicted = drive_straight_10_m(0, NoiseConfig.preset("none"))
    assert predicted == 0.0
    assert error < 0.002
