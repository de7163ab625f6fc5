"""What a new user tripped over on the dashboard (issue 25), in real headless Chromium.

Each test serves its own controller, so it can pick the robot source a papercut
needs (a machine too slow for the speed, a robot whose data comes late, a
serial-like source without a simulation form).
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from browser_support import BROWSER, TIMEOUT_MS, uvicorn_thread
from test_browser_dashboard import open_page, shot
from test_served_lockstep import SlowMachineClock

from pathfinder.clock import Clock, ManualClock
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.sim.connection import SimConnection
from pathfinder.sim.robot import SimRobot
from pathfinder.web.app import create_app

pytestmark = BROWSER


@contextlib.contextmanager
def served(controller: Controller, tmp_path: Path) -> Iterator[str]:
    app = create_app(controller, runs_dir=tmp_path / "runs")
    with uvicorn_thread(app) as base:
        yield base


# -- 1. a simulated run played slower than asked; a real robot's late data -------------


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


# -- 2. the dashboard's papercuts, on a simulated robot ---------------------------------------

SPEED = 5.0  # as the other browser tests: a run outlasts a test's steps on a loaded machine


@pytest.fixture(scope="module")
def sim(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Controller, str]]:
    source = SimSource(load_builtin("8x8-loops-a"), seed=4, mode="realtime", speed=SPEED)
    controller = Controller(source)
    app = create_app(controller, runs_dir=tmp_path_factory.mktemp("runs"))
    with uvicorn_thread(app) as base:
        yield controller, base


@pytest.fixture
def page(browser: Any, sim: tuple[Controller, str]) -> Iterator[Any]:
    _controller, base = sim
    httpx.post(f"{base}/api/estop")
    assert httpx.post(f"{base}/api/run/reset").json()["state"] == "idle"
    setup = httpx.get(f"{base}/api/sim").json()
    if (setup["maze"], setup["seed"]) != ("8x8-loops-a", 4):
        body = {"maze": "8x8-loops-a", "seed": 4, "noise": "default", "speed": SPEED}
        assert httpx.put(f"{base}/api/sim", json=body).status_code == 200
    context, pg, errors = open_page(browser, base)
    pg.wait_for_selector("#run-state[data-state=idle]")
    pg.wait_for_selector("#sim-seed:not([disabled])")
    yield pg
    context.close()
    assert errors == [], f"JavaScript errors on the page: {errors}"


def state_of(pg: Any) -> dict[str, Any]:
    """The server's state, asked from the page after everything it sent before."""
    return pg.evaluate("() => fetch('/api/state').then(r => r.json())")


def start_and_wait_for_motion(pg: Any) -> None:
    pg.click("#btn-start")
    pg.wait_for_selector("#run-state[data-state=running]")
    pg.wait_for_function("() => document.getElementById('robot-time').textContent !== '—'")
    pg.wait_for_function("() => Number(document.getElementById('robot-time').textContent) > 1")


def test_after_reset_the_last_runs_readouts_are_gone(page: Any) -> None:
    start_and_wait_for_motion(page)
    page.click("#btn-stop")
    page.wait_for_selector("#run-state[data-state=stopped]")
    for node in ("#phase", "#robot-time", "#cell", "#pose", "#clock-elapsed"):
        assert page.text_content(node) != "—", node
    page.click("#btn-reset")
    page.wait_for_selector("#run-state[data-state=idle]")
    for node in ("#phase", "#robot-time", "#cell", "#pose", "#behaviour-state", "#clock-elapsed",
                 "#clock-left", "#clock-home", "#clock-fits"):  # fmt: skip
        assert page.text_content(node) == "—", node


def test_drag_to_zoom_holds_while_the_run_goes_on(page: Any) -> None:
    start_and_wait_for_motion(page)
    page.wait_for_function(
        "() => Number(document.getElementById('plot-wheels').dataset.points) > 60"
    )
    box = page.locator("#plot-wheels .u-over").bounding_box()
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + box["width"] * 0.3, y)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.6, y, steps=5)
    page.mouse.up()
    zoom = "() => ['min', 'max'].map(k => document.getElementById('plot-wheels').uplot.scales.x[k])"
    zoomed = page.evaluate(zoom)
    points = int(page.get_attribute("#plot-wheels", "data-points") or 0)
    page.wait_for_function(  # the run goes on: more points drawn
        f"() => Number(document.getElementById('plot-wheels').dataset.points) > {points + 40}"
    )
    assert page.evaluate(zoom) == zoomed
    page.click("#btn-follow")  # back to the live window
    page.wait_for_function(
        f"() => document.getElementById('plot-wheels').uplot.scales.x.max > {zoomed[1]}"
    )
    page.click("#btn-estop")


def test_plots_say_their_units_and_lanes(page: Any) -> None:
    wheels = page.evaluate("() => document.getElementById('plot-wheels').uplot.axes[1].label")
    assert wheels == "% of full speed"
    start_and_wait_for_motion(page)
    lanes = page.evaluate("() => document.getElementById('plot-ground').uplot.axes[1]._values")
    assert lanes == ["g0", "g1", "g2", "g3", "g4"]  # one lane per sensor, not a 0–6 axis
    page.click("#btn-estop")


def test_a_refused_action_shows_by_the_controls_and_the_estop_banner_stays_in_view(
    page: Any, sim: tuple[Controller, str]
) -> None:
    _controller, base = sim
    start_and_wait_for_motion(page)
    page.click("#btn-estop")
    page.wait_for_selector("#run-state[data-state=estopped]")
    page.evaluate("() => window.scrollTo(0, document.body.scrollHeight)")
    top = page.evaluate("() => document.getElementById('banner').getBoundingClientRect().top")
    assert 0 <= top < 300  # still on screen, under the top bar
    width = page.evaluate("() => document.documentElement.clientWidth")
    assert page.evaluate("() => document.documentElement.scrollWidth") <= width
    httpx.post(f"{base}/api/run/reset")  # another client resets: this page's Start is stale
    page.evaluate("() => { document.getElementById('btn-reset').disabled = false; }")
    page.wait_for_selector("#run-state[data-state=idle]")
    page.evaluate("() => { document.getElementById('btn-stop').disabled = false; }")
    page.click("#btn-stop")  # refused by the server: cannot stop while idle
    page.wait_for_selector("#action-error:not([hidden])")
    assert "cannot stop while idle" in (page.text_content("#action-error") or "")
    box = page.locator("#action-error").bounding_box()
    controls = page.locator("#btn-estop").bounding_box()
    assert box["y"] < controls["y"] + 200  # by the controls, not in the Log card below


def test_esc_always_stops_a_moving_run_and_never_latches_from_a_field_while_idle(
    page: Any,
) -> None:
    page.focus("#sim-seed")
    page.keyboard.press("Escape")
    assert state_of(page)["state"] == "idle"  # typed in a field while idle: nothing latched
    page.select_option("#plot-window", "10")
    start_and_wait_for_motion(page)
    page.focus("#plot-window")  # a field: while the robot moves, Esc stops it all the same
    page.keyboard.press("Escape")
    page.wait_for_selector("#run-state[data-state=estopped]")


def test_apply_confirms_start_applies_edits_and_a_fractional_seed_is_refused(
    page: Any, sim: tuple[Controller, str]
) -> None:
    _controller, base = sim
    page.fill("#sim-seed", "1.5")
    page.click("#sim-apply")
    page.wait_for_function("() => document.getElementById('sim-error').textContent !== ''")
    assert "whole number" in (page.text_content("#sim-error") or "")
    assert httpx.get(f"{base}/api/sim").json()["seed"] == 4  # not 1: refused, not rounded
    page.fill("#sim-seed", "5")
    page.click("#sim-apply")
    page.wait_for_function(
        "() => document.getElementById('sim-status').textContent.startsWith('applied')"
    )
    assert "seed 5" in (page.text_content("#sim-status") or "")
    page.fill("#sim-seed", "6")  # edited, not applied: Start applies it
    page.click("#btn-start")
    page.wait_for_selector("#run-state[data-state=running]")
    assert state_of(page)["source"]["seed"] == 6
    page.click("#btn-estop")


def test_a_grid_chosen_after_its_lab_is_used(
    page: Any, sim: tuple[Controller, str], tmp_path: Path
) -> None:
    _controller, base = sim
    mazes = Path(__file__).resolve().parent.parent / "pathfinder" / "mazes"
    lab, grid = tmp_path / "my-lab.xml", tmp_path / "my-lab-grid.xml"
    lab.write_text((mazes / "lab-8x8.xml").read_text())
    grid.write_text((mazes / "lab-8x8-grid.xml").read_text())
    page.set_input_files("#sim-upload", str(lab))  # the lab first: it needs its grid
    page.wait_for_function(
        "() => document.getElementById('sim-error').textContent.includes('grid')"
    )
    page.set_input_files("#sim-grid", str(grid))  # chosen after: the lab goes again, with it
    page.wait_for_function(
        "() => document.getElementById('sim-status').textContent.includes('with its grid')"
    )
    assert page.text_content("#sim-error") == ""
    assert "my-lab" in [m["name"] for m in httpx.get(f"{base}/api/sim").json()["mazes"]]
    assert page.input_value("#sim-maze") == "my-lab"


def test_every_log_line_has_the_same_two_stamps(page: Any) -> None:
    start_and_wait_for_motion(page)
    page.click("#btn-stop")
    page.wait_for_selector("#run-state[data-state=stopped]")
    lines = page.eval_on_selector_all(
        "#log > div",
        "els => els.map(e => [e.className, e.querySelector('.wall')?.textContent,"
        " e.querySelector('.t')?.textContent])",
    )
    assert any(kind == "state" for kind, _w, _t in lines)
    for _kind, wall, robot in lines:
        assert wall and len(wall.split(":")) == 3, lines  # wall clock, HH:MM:SS
        assert robot and robot.startswith("t "), lines  # robot time, in its own column
    stopped = [t for kind, _w, t in lines if kind == "state"][-1]
    assert float(stopped.split()[1]) > 1  # the robot time it stopped at


# -- the layout at a laptop's and a phone's width -------------------------------------------


@pytest.mark.parametrize("width", [1366, 400])
def test_nothing_sticks_out_and_estop_stays_on_one_line(
    browser: Any, sim: tuple[Controller, str], width: int
) -> None:
    _controller, base = sim
    context = browser.new_context(viewport={"width": width, "height": 800})
    pg = context.new_page()
    pg.goto(base + "/")
    pg.wait_for_selector("#sim-seed")
    pg.wait_for_function("() => document.getElementById('sim-maze').options.length > 0")
    assert pg.evaluate("() => document.documentElement.scrollWidth") <= width
    outside = pg.evaluate(
        """() => {
        const card = document.getElementById('sim-form').closest('.card').getBoundingClientRect();
        return [...document.querySelectorAll('#sim-form input, #sim-form select')]
          .filter(e => e.getBoundingClientRect().right > card.right + 0.5).map(e => e.id);
    }"""
    )
    assert outside == []
    lines = pg.evaluate(
        """() => { const r = document.createRange();
        r.selectNodeContents(document.getElementById('btn-estop'));
        return r.getClientRects().length; }"""
    )
    assert lines == 1  # "E-STOP", not "E-" over "STOP"
    pg.click("#btn-estop")  # the banner and the action line fit too
    pg.wait_for_selector("#banner:not([hidden])")
    assert pg.evaluate("() => document.documentElement.scrollWidth") <= width
    shot(pg, f"layout-{width}")
    context.close()
    httpx.post(f"{base}/api/run/reset")


# -- sources without our simulator --------------------------------------------------------------


def test_a_serial_robot_gets_no_simulation_form(browser: Any, tmp_path: Path) -> None:
    from pathfinder.arena import Arena
    from pathfinder.runtime.source import SerialSource
    from pathfinder.types import Heading

    source = SerialSource("/dev/pathfinder-no-such-port", Arena(8, 8, (0, 0), Heading.N))
    with served(Controller(source), tmp_path) as base:
        context, pg, errors = open_page(browser, base)
        pg.wait_for_selector("#sim-lock:not([hidden])")
        assert not pg.is_visible("#sim-form")
        assert pg.text_content("#sim-lock") == "real robot: nothing to simulate"
        context.close()
        assert errors == []


def test_a_ciberrato_robot_gets_no_simulation_form(browser: Any, tmp_path: Path) -> None:
    from pathfinder.ciberrato.config import ClientConfig
    from pathfinder.runtime.source import CiberRatoSource

    source = CiberRatoSource(ClientConfig(host="127.0.0.1", port=9))
    with served(Controller(source), tmp_path) as base:
        context, pg, errors = open_page(browser, base)
        pg.wait_for_selector("#sim-lock:not([hidden])")
        assert not pg.is_visible("#sim-form")
        assert "CiberRato" in (pg.text_content("#sim-lock") or "")
        assert "real robot" not in (pg.text_content("#sim-lock") or "")
        context.close()
        assert errors == []


# -- the stream down; a wrong token ------------------------------------------------------------


def test_the_robot_pill_is_not_green_once_the_stream_is_down(browser: Any, tmp_path: Path) -> None:
    controller = Controller(SimSource(load_builtin("5x5-small"), mode="realtime", speed=SPEED))
    with served(controller, tmp_path) as base:
        context, pg, _errors = open_page(browser, base)
        pg.click("#btn-start")
        pg.wait_for_selector("#link-pill[data-state=live]")
    # the server is gone
    pg.wait_for_selector("#conn-pill:not([data-state=live])")
    assert pg.get_attribute("#link-pill", "data-state") != "live"
    assert "no stream" in (pg.text_content("#link-pill") or "")
    pg.click("#btn-estop")  # the server cannot be reached: the page says so by the controls
    pg.wait_for_selector("#action-error:not([hidden])")
    assert "cannot be reached" in (pg.text_content("#action-error") or "")
    context.close()


def contrast(fg: str, bg: str) -> float:
    def luminance(rgb: str) -> float:
        values = [int(v) / 255 for v in rgb[rgb.index("(") + 1 : rgb.index(")")].split(",")[:3]]
        lin = [v / 12.92 if v <= 0.03928 else ((v + 0.055) / 1.055) ** 2.4 for v in values]
        return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]

    a, b = sorted((luminance(fg), luminance(bg)), reverse=True)
    return (a + 0.05) / (b + 0.05)


def test_a_wrong_token_is_called_wrong_and_the_button_is_readable(
    browser: Any, tmp_path: Path
) -> None:
    controller = Controller(SimSource(load_builtin("5x5-small"), mode="realtime", speed=SPEED))
    app = create_app(
        controller, runs_dir=tmp_path, token="right-token-0123456789", protect_reads=True
    )
    with uvicorn_thread(app) as base:
        context = browser.new_context()
        pg = context.new_page()
        pg.set_default_timeout(TIMEOUT_MS)
        pg.goto(base + "/")
        pg.wait_for_selector("#token-dialog[open]")
        assert pg.is_hidden("#token-refused")  # nothing was refused yet
        button = pg.locator("#token-form button")
        colours = "b => [getComputedStyle(b).color, getComputedStyle(b).backgroundColor]"
        for how in ("at rest", "under the pointer"):
            if how == "under the pointer":
                button.hover()
            fg, bg = button.evaluate(colours)
            assert contrast(fg, bg) >= 4.5, (how, fg, bg)  # WCAG AA for its label
        pg.fill("#token-input", "wrong-token")
        button.click()
        pg.wait_for_selector("#token-dialog[open] #token-refused:not([hidden])")
        assert "refused" in (pg.text_content("#token-refused") or "")
        context.close()


def test_the_heading_trace_breaks_where_it_wraps_instead_of_crossing_the_plot(
    browser: Any, tmp_path: Path
) -> None:
    import dataclasses

    from pathfinder.types import Heading

    # Facing west, the heading sits at ±π: every wobble of the noise wraps it.
    maze = dataclasses.replace(load_builtin("8x8-loops-a"), heading=Heading.W)
    controller = Controller(SimSource(maze, seed=2, mode="realtime", speed=SPEED))
    with served(controller, tmp_path) as base:
        context, pg, errors = open_page(browser, base)
        pg.click("#btn-start")
        theta = "document.getElementById('plot-odometry').uplot.data[3]"
        pg.wait_for_function(f"() => {theta}.filter(v => v === null).length >= 2")
        values = pg.evaluate(f"() => {theta}")
        pg.click("#btn-estop")
        context.close()
        assert errors == []
    jumps = [abs(b - a) for a, b in itertools.pairwise(values) if None not in (a, b)]
    assert max(jumps) < 3.0  # no line drawn across the plot from +π to −π
