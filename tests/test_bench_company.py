"""benchmarks/bench_company.py: what it counts as meeting issue 22's figures, and its inputs."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import bench_company


def _robot(**change: object) -> dict[str, object]:
    robot: dict[str, object] = {
        "outcome": "home",
        "sim_time_s": 80.0,
        "time_limit_s": 250.0,
        "score": 2,
        "collisions": 1,
        "phantom_walls": [],
        "lockstep_timeouts": 0,
    }
    return {**robot, **change}


def test_a_robot_meets_every_figure_only_home_with_few_collisions_and_no_wall_wrong() -> None:
    assert bench_company.meets(_robot())
    assert not bench_company.meets(_robot(outcome="timeout"))
    assert not bench_company.meets(_robot(collisions=3, score=6))
    assert not bench_company.meets(_robot(score=8))  # more than 2 x 1 + 5
    assert not bench_company.meets(_robot(phantom_walls=["(2, 3) N: a wall where there is none"]))


def test_totals_count_a_robot_not_home_at_the_time_limit() -> None:
    sums = bench_company.totals(
        [{"robots": [_robot(), _robot(outcome="timeout", sim_time_s=250.0, collisions=4)]}]
    )
    assert (sums["robots"], sums["home"], sums["meeting every figure"]) == (2, 1, 1)
    assert sums["collisions"] == 5 and sums["robots with > 2 collisions"] == 1
    assert sums["robot time mean s"] == pytest.approx(165.0)


def test_a_grid_gives_every_start_in_lab_units_and_a_lab_needs_its_grid(tmp_path: Path) -> None:
    grid = tmp_path / "grid.xml"
    grid.write_text(
        '<Grid>\n<Position X="5" Y="7" Dir="0"/>\n<Position X="9" Y="3" Dir="90"/>\n</Grid>\n'
    )
    poses = bench_company.grid_poses(grid)
    assert poses[0] == (5.0, 7.0, 0.0) and poses[1][:2] == (9.0, 3.0)
    assert poses[1][2] == pytest.approx(1.5707963)
    with pytest.raises(SystemExit):
        bench_company.parse_args(["--lab", str(grid)])
    with pytest.raises(SystemExit):
        bench_company.parse_args(["--cases", "own3", "--seeds", "0"])


def test_the_cases_are_our_own_labs_over_the_seeds_asked_for() -> None:
    args = bench_company.parse_args(["--seeds", "2", "--first-seed", "11"])
    cases = bench_company.cases(args)
    assert {c.seed for c in cases} == {11, 12}
    assert sorted({len(c.poses) for c in cases}) == [2, 3, 5]
    with pytest.raises(SystemExit, match="unknown case"):
        bench_company.cases(bench_company.parse_args(["--cases", "own4"]))
