"""What a new user tripped over on the dashboard (issue 25), in real headless Chromium.

Each test serves its own controller, so it can pick the robot source a papercut
needs (a machine too slow for the speed, a robot whose data comes late, a
serial-like source without a simulation form).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from test_browser_dashboard import ARGS, CHROMIUM, TIMEOUT_MS, open_page, shot, uvicorn_thread

from pathfinder.clock import Clock, ManualClock, MonotonicClock
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.sim.connection import SimConnection
from pathfinder.sim.robot import SimRobot
from pathfinder.web.app import create_app

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        not CHROMIUM.exists(), reason="needs /usr/bin/chromium (apt-get install chromium)"
    ),
]


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@contextlib.contextmanager
def served(controller: Controller, tmp_path: Path) -> Iterator[str]:
    app = create_app(controller, runs_dir=tmp_path / "runs")
    with uvicorn_thread(app) as base:
        yield base


# -- 1. a simulated run played slower than asked; a real robot's late data -------------


class SlowMachineClock(MonotonicClock):
    """Wall time on a machine far too slow for the speed: each look at the clock costs 5 ms."""

    def __init__(self) -> None:
        self.lag = 0.0

    def now(self) -> float:
        self.lag += 0.005
        return time.monotonic() + self.lag


def test_the_page_shows_the_speed_reached_when_the_machine_cannot_keep_it(
    browser: Any, tmp_path: Path
) -> None:
    source = SimSource(load_builtin("16x16-loops"), seed=1, mode="realtime", speed=100.0)
    controller = Controller(source, clock=SlowMachineClock())
    with served(controller, tmp_path) as base:
        context, pg, errors = open_page(browser, base)
        assert pg.is_hidden("#pace")
        pg.click("#btn-start")
        pg.wait_for_selector("#pace:not([hidden])")
        text = pg.text_content("#pace") or ""
        assert text.startswith("speed ×") and text.endswith("of ×100"), text
        assert float(text.split("×")[1].split()[0]) < 50
        shot(pg, "pace")
        pg.click("#btn-estop")
        context.close()
        assert errors == []


class LateClock:
    """Robot time as the arbiter sees it, a second after the frames were stamped."""

    def __init__(self, robot_time: ManualClock) -> None:
        self.robot_time = robot_time

    def now(self) -> float:
        return self.robot_time.now() + 1.0

    async def sleep(self, seconds: float) -> None:
        await self.robot_time.sleep(seconds)


class LateConnection(SimConnection):
    """Every frame arrives too late to act on, as from a real robot the agent cannot keep up
    with: the arbiter counts the cycles stale and holds the robot still."""

    def robot_clock(self) -> Clock:
        return LateClock(super().robot_clock())


class LateSource(SimSource):
    def connect(self, clock: Clock) -> SimConnection:
        robot = SimRobot(self.maze, self.config(), self.seed)
        return LateConnection(robot, clock, mode=self.mode, speed=self.speed)


def test_the_page_says_so_while_cycles_are_missed(browser: Any, tmp_path: Path) -> None:
    controller = Controller(LateSource(load_builtin("8x8-loops-a"), mode="realtime", speed=1.0))
    with served(controller, tmp_path) as base:
        context, pg, errors = open_page(browser, base)
        assert pg.is_hidden("#late")
        pg.click("#btn-start")
        pg.wait_for_selector("#late:not([hidden])")
        assert "cycles missed" in (pg.text_content("#late") or "")
        shot(pg, "late")
        pg.click("#btn-stop")  # nothing is missed while stopped: the warning goes
        pg.wait_for_selector("#late", state="hidden", timeout=TIMEOUT_MS)
        context.close()
        assert errors == []
