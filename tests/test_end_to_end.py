"""The whole robot — every actor — against the simulator, on every example maze.

Each run must come home, map nothing wrong, and (default strategy) return by a
route exactly as short as the true shortest path.
"""

import itertools
import math
from pathlib import Path

import pytest

from pathfinder.agent.config import Strategy
from pathfinder.maze.files import builtin_names, load_builtin, load_maze
from pathfinder.maze.generate import generate_maze
from pathfinder.runtime.headless import headless_run
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.sim.world import World
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.types import Heading

MAZES = [n for n in builtin_names() if not n.endswith(".xml")] + ["lab-8x8.xml"]
SEEDS = (1, 2, 3)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", MAZES)
async def test_comes_home_by_the_true_shortest_path(name, seed):
    maze = load_builtin(name)
    summary = await headless_run(SimSource(maze, seed=seed), RunConfig())
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["found_target"] and summary["returned_home"]
    assert summary["map_errors"] == []
    assert summary["collisions"] == 0
    path = [tuple(c) for c in summary["return_path"]]
    assert path[0] in maze.targets and path[-1] == maze.start
    for a, b in itertools.pairwise(path):
        assert not maze.has_wall(a, Heading.between(a, b)), f"return crossed a wall {a}→{b}"
    assert summary["return_cells"] == len(path) - 1 == maze.shortest_return_length()


@pytest.mark.slow
async def test_same_seed_same_run_and_telemetry_changes_nothing():
    maze = load_builtin("8x8-loops-a")
    plain = await headless_run(SimSource(maze, seed=5), RunConfig())
    hub = TelemetryHub()
    frozen = hub.subscribe(maxsize=8)  # a listener that never reads
    watched = await headless_run(SimSource(maze, seed=5), RunConfig(), hub=hub)
    for key in (
        "outcome",
        "explore_cells",
        "prove_cells",
        "return_path",
        "sim_time_s",
        "cycles",
        "map",
    ):
        assert plain[key] == watched[key], key
    assert frozen.dropped > 0 and frozen.pending() <= 8
    other = await headless_run(SimSource(maze, seed=6), RunConfig())
    assert other["sim_time_s"] != plain["sim_time_s"]


@pytest.mark.slow
async def test_the_paper_strategy_still_comes_home():
    maze = load_builtin("16x16-loops")
    summary = await headless_run(SimSource(maze, seed=1), RunConfig(strategy=Strategy.paper))
    assert summary["outcome"] == "home" and summary["prove_cells"] == 0
    assert summary["return_cells"] >= maze.shortest_return_length()


@pytest.mark.slow
async def test_high_noise_still_maps_correctly():
    maze = load_builtin("8x8-loops-b")
    summary = await headless_run(SimSource(maze, seed=2, noise="high"), RunConfig())
    assert summary["outcome"] == "home" and summary["map_errors"] == []


async def test_timeout_outcome():
    maze = load_builtin("16x16-loops")
    config = RunConfig()
    config = config.model_copy(
        update={"runtime": config.runtime.model_copy(update={"max_sim_time_s": 20.0})}
    )
    summary = await headless_run(SimSource(maze, seed=1), config)
    assert summary["outcome"] == "timeout" and not summary["returned_home"]
    assert 20.0 <= summary["sim_time_s"] < 20.5


DATA = Path(__file__).parent / "data"


@pytest.mark.slow
async def test_the_stall_regression_maze_comes_home_by_its_13_cells():
    """Issue 10's maze: on main 8db30d8 the robot found the target and then sat until 1800 s."""
    maze = load_maze(DATA / "stall-8x8.txt")
    summary = await headless_run(SimSource(maze, seed=1, noise="default"), RunConfig())
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["return_cells"] == maze.shortest_return_length() == 13
    assert summary["proof"] in ("complete", "not needed")
    assert summary["sim_time_s"] < 300  # not sitting anywhere


@pytest.mark.slow
@pytest.mark.parametrize("limit", [170.0, 130.0])
async def test_a_time_limit_is_met_and_the_summary_says_how_the_route_was_chosen(limit):
    maze = load_builtin("8x8-loops-a")
    config = RunConfig()
    config = config.model_copy(
        update={"budget": config.budget.model_copy(update={"time_limit_s": limit})}
    )
    summary = await headless_run(SimSource(maze, seed=1), config)
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["sim_time_s"] < limit
    assert summary["time_limit_s"] == limit
    times = summary["phase_times"]
    assert sum(times.values()) == pytest.approx(summary["sim_time_s"], abs=0.2)
    if summary["proof"] == "cut short":
        assert summary["return_cells"] >= maze.shortest_return_length()
    else:
        assert summary["return_cells"] == maze.shortest_return_length()
    assert summary["return_estimate_s"] >= times["return_s"] * 0.8  # an honest estimate


@pytest.mark.slow
async def test_wheels_of_unequal_size_are_learnt_and_the_map_stays_right():
    """High noise, seed 3: wheels 1.4 % apart turn the odometry's heading ≈ 5° a metre.

    Before the localiser learnt that drift, this run misread three walls and hit
    two; the robot now comes home with its map right, and the summary reports
    the drift it learnt, within a fifth of what the simulator's wheels give.
    """
    maze = generate_maze(8, 8, seed=23, loop_fraction=0.2)
    source = SimSource(maze, seed=3, noise="high")
    summary = await headless_run(source, RunConfig())
    assert summary["outcome"] == "home", summary.get("error")
    assert summary["map_errors"] == [] and summary["collisions"] == 0
    assert summary["return_cells"] == maze.shortest_return_length()
    world = World(maze, source.config(), 3)
    left, right = world.true_wheel_diameters
    nominal = source.config().robot.wheel_diameter_m
    truth = math.degrees((right - left) / nominal / world.true_wheel_base_m)
    assert abs(truth) > 4.0
    assert summary["heading_drift_deg_per_m"] == pytest.approx(truth, rel=0.2)


@pytest.mark.parametrize("noise", ["default", pytest.param("high", marks=pytest.mark.slow)])
async def test_a_staircase_home_is_driven_on_the_diagonal_and_comes_home_sooner(noise):
    """This maze's way home runs through a staircase of seven corners a cell apart.

    On the diagonal through them (a known route: every side mapped) the return is
    a fifth faster than on seven half-cell arcs, by the same true shortest cells,
    with no collision and no map error.  Summed over three seeds: one run's return
    on arcs varies from 15.7 to 19.4 s with where the robot stood at the target,
    and one seed alone measured that as much as the diagonal.  (Diagonals are off by
    default: their posts' margin is too thin at high noise, see the next test.)
    """
    maze = generate_maze(8, 8, seed=11, loop_fraction=0.2)
    diagonal = RunConfig.model_validate({"motion": {"known_route": {"diagonals": True}}})
    returns = {"arcs": 0.0, "diagonal": 0.0}
    for seed in (1, 2, 3):
        for name, config in (("arcs", RunConfig()), ("diagonal", diagonal)):
            summary = await headless_run(SimSource(maze, seed=seed, noise=noise), config)
            assert summary["outcome"] == "home", summary.get("error")
            assert summary["map_errors"] == [] and summary["collisions"] == 0
            assert summary["return_cells"] == maze.shortest_return_length()
            returns[name] += summary["phase_times"]["return_s"]
    assert returns["diagonal"] < 0.85 * returns["arcs"]


@pytest.mark.slow
async def test_a_return_at_high_noise_passes_every_post_well_clear():
    """The way home of this maze runs through staircases that used to be driven on the
    diagonal, 4.5 cm from the posts.

    At high noise the pose as the robot turned onto a diagonal was 1–3° off in heading,
    and seed 10 ran into the post at (1.35 m, 4.05 m): 248 collisions and a timeout
    (seed 5 did the same before posts were used as fixes; seed 3 passed 0.4 cm clear).
    Staircases are taken on their arcs now (``motion.known_route.diagonals`` off): every
    seed comes home by the true shortest route, with the body at least 1.5 cm clear of
    every post all the way home.
    """
    maze = generate_maze(16, 16, seed=3, loop_fraction=0.2)
    cell = 0.45
    body = 0.1 + 0.01 * math.sqrt(2)  # the body's radius, to a 2 cm post's corner
    for seed in (3, 5, 10):
        hub = TelemetryHub()
        poses = hub.subscribe(maxsize=1_000_000, types={"arbiter"})
        summary = await headless_run(SimSource(maze, seed=seed, noise="high"), RunConfig(), hub=hub)
        assert summary["outcome"] == "home", (seed, summary.get("error"))
        assert summary["collisions"] == 0 and summary["map_errors"] == [], seed
        assert summary["return_cells"] == maze.shortest_return_length() == 35
        nearest = math.inf  # the true pose's distance to the nearest grid corner on the way home
        while (message := poses.get_nowait()) is not None:
            if message["phase"] == "returning":
                x, y = message["true_pose"]["x"], message["true_pose"]["y"]
                corner = (round(x / cell) * cell, round(y / cell) * cell)
                nearest = min(nearest, math.dist((x, y), corner))
        assert nearest < 1.0, seed  # the way home was watched (the hub was passed)
        assert nearest - body >= 0.015, (seed, nearest - body)


@pytest.mark.slow
async def test_sides_decided_on_two_sure_votes_reach_the_target_sooner():
    """A wall read twice well inside its tolerance, or an opening read twice far beyond
    it, is decided without waiting for a third vote (``survey.sure_samples``).

    On 12 generated 8×8 mazes (seed 1) the robot reaches its targets 2.9 % sooner in
    all than when three votes decide every side, every run home by the true shortest
    route with no map error and no collision.
    """
    three = RunConfig.model_validate({"survey": {"sure_samples": 3}})
    to_target = {}
    for name, config in (("three votes", three), ("sure votes", RunConfig())):
        total = 0.0
        for s in range(1, 13):
            maze = generate_maze(8, 8, seed=s, loop_fraction=(0.0, 0.1, 0.2, 0.3)[(s - 1) % 4])
            summary = await headless_run(SimSource(maze, seed=1), config)
            assert summary["outcome"] == "home", (maze.name, summary.get("error"))
            assert summary["map_errors"] == [] and summary["collisions"] == 0, maze.name
            assert summary["return_cells"] == maze.shortest_return_length(), maze.name
            total += summary["found_target_s"]
        to_target[name] = total
    assert to_target["sure votes"] < 0.98 * to_target["three votes"]


async def test_centring_near_a_centre_ends_and_no_watchdog_recovery_is_needed():
    # CorrectPosition turned back and forth 3 cm from the target cell's centre until the
    # 20 s watchdog stopped it: proving took 22.7 s where 2.4 s is enough.
    maze = generate_maze(8, 8, seed=32, loop_fraction=0.3)
    summary = await headless_run(SimSource(maze, seed=3), RunConfig())
    assert summary["outcome"] == "home" and summary["recoveries"] == 0
    assert summary["phase_times"]["proving_s"] < 5.0
    assert summary["collisions"] == 0


async def test_a_robot_alone_that_reads_something_at_home_finishes_there():
    # High noise gave this run its only two obstacle readings at home; holding on to the
    # room it had begun to make (for a robot shut in behind it), it drove on and back.
    summary = await headless_run(
        SimSource(load_builtin("8x8-loops-b"), seed=5, noise="high"), RunConfig()
    )
    assert summary["outcome"] == "home"
    assert summary["return_cells"] == summary["shortest_return_cells"] == 5
    assert summary["collisions"] == 0 and not summary["map_errors"]
