"""The robot-side rules of link protocol v1: arming, e-stop latch, watchdog, odometry reset."""

from __future__ import annotations

from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.connection import Command, CommandResult, RobotStatus
from pathfinder.maze.model import Maze
from pathfinder.robots.mr32 import SensorFrame
from pathfinder.sim.robot import SimRobot

CONFIG = SimConfig(noise=NoiseConfig.preset("none"))
CORRIDOR = Maze.from_walls(1, 6, [])


def robot(seed: int = 1) -> SimRobot:
    return SimRobot(CORRIDOR, CONFIG, seed)


def run(r: SimRobot, cycles: int, motors: tuple[int, int] | None = None) -> SensorFrame:
    frame = r.frame()
    for _ in range(cycles):
        if motors is not None:
            r.set_motors(*motors, 200)
        frame = r.step()
    return frame


def test_boots_disarmed_and_ignores_motors() -> None:
    r = robot()
    frame = run(r, 25, (80, 80))
    assert frame.status == 0
    assert frame.ticks_left == frame.ticks_right == 0
    assert r.world.distance_travelled_m == 0.0
    assert frame.t_ms == 25 * CONFIG.robot.cycle_ms
    assert frame.battery_dv == CONFIG.battery_dv and frame.boot_id == r.boot_id


def test_arm_then_motors_move_it_and_values_are_clamped() -> None:
    r = robot()
    assert r.command(Command.ARM) is CommandResult.DONE
    frame = run(r, 50, (500, 500))  # clamped to 100: 0.63 m/s for 2 s, minus the spin-up
    assert frame.status & RobotStatus.ARMED
    assert r.motors == (100, 100)
    assert 1.1 < r.world.distance_travelled_m < 1.27
    assert frame.x_mm > 1100


def test_watchdog_stops_the_motors_after_ttl_and_the_next_motors_clears_it() -> None:
    r = robot()
    r.command(Command.ARM)
    r.set_motors(50, 50, 100)
    frames = [r.step() for _ in range(10)]
    assert not frames[1].status & RobotStatus.WATCHDOG  # t = 80 ms < 100 ms
    assert frames[2].status & RobotStatus.WATCHDOG  # t = 120 ms: tripped at 100 ms
    assert r.motors == (0, 0) and r.watchdog_trips == 1
    ticks = frames[-1].ticks_left
    assert run(r, 10).ticks_left - ticks < 5  # stopped (the lag lets it coast a hair)
    r.set_motors(50, 50, 200)
    frame = r.step()
    assert not frame.status & RobotStatus.WATCHDOG and frame.status & RobotStatus.ARMED
    assert run(r, 5, (50, 50)).ticks_left - frame.ticks_left > 100


def test_watchdog_cuts_the_motors_within_the_cycle_at_the_deadline() -> None:
    # 50 ms of motion at most, not the 80 ms two whole cycles would give.
    cut, full = robot(), robot()
    for r, ttl in ((cut, 50), (full, 1000)):
        r.command(Command.ARM)
        r.set_motors(100, 100, ttl)
        r.step()
        r.step()
    assert cut.world.distance_travelled_m < 0.8 * full.world.distance_travelled_m


def test_estop_latches_and_arm_is_refused_until_clear() -> None:
    r = robot()
    r.command(Command.ARM)
    run(r, 5, (60, 60))
    assert r.command(Command.ESTOP) is CommandResult.DONE
    assert r.motors == (0, 0)
    frame = r.step()
    assert frame.status & RobotStatus.ESTOP and not frame.status & RobotStatus.ARMED
    assert r.command(Command.ARM) is CommandResult.REFUSED
    r.set_motors(60, 60, 200)
    assert r.motors == (0, 0)
    assert r.command(Command.CLEAR_ESTOP) is CommandResult.DONE
    r.set_motors(60, 60, 200)
    assert r.motors == (0, 0)  # clearing the latch does not re-arm: motion never resumes by itself
    assert r.command(Command.ARM) is CommandResult.DONE
    r.set_motors(60, 60, 200)
    assert r.motors == (60, 60)
    assert r.step().status == RobotStatus.ARMED


def test_disarm_and_unknown_commands() -> None:
    r = robot()
    r.command(Command.ARM)
    r.set_motors(60, 60, 200)
    assert r.command(Command.DISARM) is CommandResult.DONE
    assert r.motors == (0, 0) and not r.armed
    assert r.command(99) is CommandResult.UNKNOWN


def test_reset_odometry_zeroes_pose_but_not_ticks() -> None:
    r = robot()
    r.command(Command.ARM)
    before = run(r, 20, (40, 60))
    assert before.x_mm > 0 and before.theta_mrad != 0
    assert r.command(Command.RESET_ODOMETRY) is CommandResult.DONE
    after = r.frame()
    assert (after.x_mm, after.y_mm, after.theta_mrad) == (0, 0, 0)
    assert (after.ticks_left, after.ticks_right) == (before.ticks_left, before.ticks_right)


def test_boot_id_comes_from_the_seed() -> None:
    assert robot(3).boot_id == robot(3).boot_id
    assert robot(3).boot_id != robot(4).boot_id
    assert 0 < robot(3).boot_id < 2**32
