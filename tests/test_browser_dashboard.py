"""The dashboard in real headless Chromium against a real server and the real-time simulator.

Screenshots of each stage land in ``test-artifacts/`` for a human to look at.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from browser_support import ARTIFACTS, BROWSER, TIMEOUT_MS, screenshot, uvicorn_thread

from pathfinder.clock import Clock
from pathfinder.config import IRSensorConfig, RobotConfig
from pathfinder.connection import CompetitionStatus, Indicators
from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.source import SimSource
from pathfinder.sim.connection import SimConnection
from pathfinder.sim.robot import SimRobot
from pathfinder.web.app import create_app

# Robot seconds per wall second of the served runs.  The tests stop a run part-way: it
# must outlast their steps on a slow, loaded machine: at 15x, 8x8-loops-a (128 s of robot
# time) was over before the first test could press Stop.
SPEED = 5.0

pytestmark = BROWSER


class Served:
    def __init__(self, controller: Controller, base: str) -> None:
        self.controller = controller
        self.base = base

    def fresh(self) -> None:
        """Every test starts from an idle, never-started run."""
        httpx.post(f"{self.base}/api/estop")
        assert httpx.post(f"{self.base}/api/run/reset").json()["state"] == "idle"


def sim_controller(maze: str = "8x8-loops-a") -> Controller:
    return Controller(SimSource(load_builtin(maze), seed=4, mode="realtime", speed=SPEED))


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    controller = sim_controller()
    app = create_app(controller, runs_dir=tmp_path_factory.mktemp("runs"))
    with uvicorn_thread(app) as base:
        yield Served(controller, base)


@pytest.fixture
def page(browser, served: Served):  # type: ignore[no-untyped-def]
    served.fresh()
    context = browser.new_context(viewport={"width": 1480, "height": 1100}, accept_downloads=True)
    pg = context.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(served.base + "/")
    pg.wait_for_selector("#conn-pill[data-state=live]")
    pg.wait_for_selector("#run-state[data-state=idle]")
    yield pg
    context.close()
    assert errors == [], f"JavaScript errors on the page: {errors}"


def shot(pg, name: str) -> None:  # type: ignore[no-untyped-def]
    screenshot(pg, f"dashboard-{name}")


def settle(pg) -> None:  # type: ignore[no-untyped-def]
    """Let the page draw what it has received (it draws once per animation frame)."""
    pg.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def robot_xy(pg) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    xy = pg.eval_on_selector("#robot", "e => [Number(e.dataset.x), Number(e.dataset.y)]")
    return float(xy[0]), float(xy[1])


def start_and_wait_for_motion(pg) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    pg.click("#btn-start")
    pg.wait_for_selector("#run-state[data-state=running]")
    pg.wait_for_selector("#robot[visibility=visible]")
    first = robot_xy(pg)
    pg.wait_for_function(
        "([x, y]) => { const r = document.getElementById('robot');"
        " return Math.hypot(r.dataset.x - x, r.dataset.y - y) > 0.5; }",
        arg=list(first),
    )
    return first


def test_run_map_behaviours_plots_stop_and_reset(page, served: Served) -> None:  # type: ignore[no-untyped-def]
    shot(page, "1-idle")
    assert page.text_content("#run-id") == str(served.controller.run_id)
    assert page.locator("#map-unknown line").count() > 0  # the blank map before any run
    assert page.text_content("#map-frame") == "arena"  # told the start: the arena's cells
    assert page.get_attribute("#map-svg", "viewBox") == "-0.35 -0.35 8.7 8.7"
    assert page.is_hidden("#legend-known")
    page.evaluate(
        "() => { window.__active = new Set();"
        " const el = document.getElementById('active-behaviour');"
        " new MutationObserver(() => window.__active.add(el.textContent))"
        ".observe(el, {childList: true, characterData: true, subtree: true}); }"
    )
    start_and_wait_for_motion(page)
    page.wait_for_function("() => window.__active.size >= 2")  # control changed hands
    assert page.locator("#behaviours li[data-active=true]").count() == 1
    for plot in ("ir-raw", "ir-cm", "wheels", "odometry", "ground"):
        page.wait_for_function(
            f"() => Number(document.getElementById('plot-{plot}').dataset.points) > 20"
        )
    page.wait_for_function("() => Number(document.getElementById('map-svg').dataset.walls) > 8")
    # the competition clock runs with the robot's time, and says how long home would take
    page.wait_for_function(
        "() => parseFloat(document.getElementById('clock-elapsed').textContent) > 1"
    )
    assert page.text_content("#clock-left") == "no limit"  # none was set for this run
    assert page.text_content("#clock-home").endswith(" s")
    page.check("#toggle-truth")
    assert page.locator("#map-truth line").count() > 20
    page.click("#btn-ascii")
    page.wait_for_function("() => /[SR]/.test(document.getElementById('ascii-map').textContent)")
    shot(page, "2-running")

    page.click("#btn-stop")
    page.wait_for_selector("#run-state[data-state=stopped]")
    assert served.controller.state is RunState.STOPPED
    settle(page)
    held = robot_xy(page)
    page.wait_for_timeout(500)  # 2.5 s of robot time at this speed: it would have moved
    assert robot_xy(page) == held
    shot(page, "3-stopped")

    run_id = served.controller.run_id
    page.click("#btn-reset")
    page.wait_for_selector("#run-state[data-state=idle]")
    assert page.text_content("#run-id") == str(run_id + 1)
    assert page.locator("#robot").get_attribute("visibility") == "hidden"
    assert page.get_attribute("#plot-wheels", "data-points") == "0"


def test_estop_stops_the_robot(page, served: Served) -> None:  # type: ignore[no-untyped-def]
    start_and_wait_for_motion(page)
    page.click("#btn-estop")
    page.wait_for_selector("#run-state[data-state=estopped]")
    assert served.controller.state is RunState.ESTOPPED
    robot = served.controller.session.connection.robot  # the simulated robot itself
    assert robot.estopped and not robot.armed and robot.motors == (0, 0)
    assert page.is_visible("#banner") and "EMERGENCY STOP" in page.text_content("#banner")
    assert page.is_disabled("#btn-start") and page.is_enabled("#btn-reset")
    settle(page)
    held, t_held = robot_xy(page), page.text_content("#robot-time")
    page.wait_for_timeout(500)
    assert robot_xy(page) == held and page.text_content("#robot-time") == t_held
    shot(page, "4-estopped")
    page.click("#btn-reset")
    page.wait_for_selector("#run-state[data-state=idle]")
    assert page.is_hidden("#banner")


def test_estop_key(page, served: Served) -> None:  # type: ignore[no-untyped-def]
    start_and_wait_for_motion(page)
    page.keyboard.press("Escape")
    page.wait_for_selector("#run-state[data-state=estopped]")
    assert served.controller.state is RunState.ESTOPPED


def test_sim_setup_and_recording_download(page, served: Served) -> None:  # type: ignore[no-untyped-def]
    page.fill("#sim-speed", "0")
    page.click("#sim-apply")
    page.wait_for_function("() => /speed/.test(document.getElementById('sim-error').textContent)")
    page.fill("#sim-speed", str(SPEED))
    page.fill("#sim-seed", "7")
    page.select_option("#sim-maze", "8x8-open")
    page.click("#sim-apply")
    page.wait_for_function("() => document.getElementById('sim-error').textContent === ''")
    sim = httpx.get(f"{served.base}/api/sim").json()
    assert (sim["maze"], sim["seed"]) == ("8x8-open", 7)
    start_and_wait_for_motion(page)
    assert page.is_disabled("#sim-apply")  # a run exists: the setup is locked
    page.click("#btn-stop")
    page.wait_for_selector("#run-state[data-state=stopped]")
    with page.expect_download() as jsonl:
        page.click("#btn-download-jsonl")
    path = ARTIFACTS / "download.jsonl"
    ARTIFACTS.mkdir(exist_ok=True)
    jsonl.value.save_as(path)
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert records[0]["msg"]["type"] == "recording"
    assert records[0]["msg"]["source"]["maze"] == "8x8-open"
    assert {"sensors", "arbiter", "motors", "map"} <= {r["msg"]["type"] for r in records}
    with page.expect_download() as mcap:
        page.click("#btn-download-mcap")
    assert Path(mcap.value.path()).read_bytes().startswith(b"\x89MCAP")
    shot(page, "5-setup-and-download")


def test_sim_form_chooses_the_frame_of_the_next_run(page, served: Served) -> None:  # type: ignore[no-untyped-def]
    assert page.input_value("#sim-frame") == "arena"
    assert page.text_content("#map-frame") == "arena"
    page.select_option("#sim-frame", "start")
    page.click("#sim-apply")
    page.wait_for_selector("#map-frame[data-frame=start]")
    assert page.text_content("#sim-error") == ""
    assert httpx.get(f"{served.base}/api/sim").json()["frame"] == "start"
    assert served.controller.source.arena.frame == "start"
    # The blank map is redrawn around the start: an 8 x 8 arena may lie anywhere around it.
    assert page.text_content("#map-frame") == "map relative to the start"
    assert page.get_attribute("#map-svg", "data-extent") == "-7,-7,7,7"
    assert page.is_visible("#legend-known")
    page.reload()  # the form shows the server's setup, as it does the noise
    page.wait_for_selector("#run-state[data-state=idle]")
    assert page.input_value("#sim-frame") == "start"
    start_and_wait_for_motion(page)
    assert page.is_disabled("#sim-frame")  # a run exists: the setup is locked
    assert served.controller.snapshot()["source"]["arena"]["start"] == [0, 0]
    shot(page, "6-frame-chosen")
    page.click("#btn-stop")
    page.wait_for_selector("#run-state[data-state=stopped]")
    page.click("#btn-reset")
    page.wait_for_selector("#run-state[data-state=idle]")
    page.select_option("#sim-frame", "arena")
    page.click("#sim-apply")
    page.wait_for_selector("#map-frame[data-frame=arena]")
    assert httpx.get(f"{served.base}/api/sim").json()["frame"] == "arena"


def test_token_protected_server_in_the_browser(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    token = "browser-test-token-0123456789"
    controller = sim_controller("5x5-small")
    app = create_app(controller, runs_dir=tmp_path, token=token, protect_reads=True)
    with uvicorn_thread(app) as base:
        context = browser.new_context()
        pg = context.new_page()
        pg.set_default_timeout(TIMEOUT_MS)
        pg.goto(base + "/")
        pg.wait_for_selector("#token-dialog[open]")  # no token yet: the page asks for it
        assert pg.get_attribute("#conn-pill", "data-state") != "live"
        pg.fill("#token-input", token)
        pg.click("#token-form button")
        pg.wait_for_selector("#conn-pill[data-state=live]")  # token as a WebSocket subprotocol
        pg.wait_for_selector("#run-state[data-state=idle]")
        pg.click("#btn-start")
        pg.wait_for_selector("#run-state[data-state=running]")
        assert controller.state is RunState.RUNNING
        pg.click("#btn-estop")
        pg.wait_for_selector("#run-state[data-state=estopped]")
        shot(pg, "6-token")
        context.close()
        assert controller.state is RunState.ESTOPPED
        fresh = browser.new_context()  # a link with #token=... hands the token over too
        pg = fresh.new_page()
        pg.goto(f"{base}/#token={token}")
        pg.wait_for_selector("#conn-pill[data-state=live]", timeout=TIMEOUT_MS)
        assert "token" not in pg.url  # removed from the address bar at once
        fresh.close()


SIM_CYCLES = 5000  # a CiberRato-like cycle budget
VISITED_AT_MS = 2000  # robot time the scripted simulator lights VisitingLed


class ScoredSimConnection(SimConnection):
    """Our simulator, scored as a CiberRato simulator would report it (by robot time)."""

    def competition(self) -> CompetitionStatus:
        world = self.robot.world
        visited = world.t_ms >= VISITED_AT_MS
        return CompetitionStatus(
            time=world.t_ms // self.robot.cycle_ms,
            sim_time=SIM_CYCLES,
            score=100.0 if visited else 0.0,
            collisions=world.collisions,
            arrival_time=VISITED_AT_MS // self.robot.cycle_ms if visited else None,
            returning_time=None,
            indicators=Indicators(visiting=visited),
            state="Running",
        )


class ScoredSimSource(SimSource):
    def connect(self, clock: Clock) -> SimConnection:
        robot = SimRobot(self.maze, self.config(), self.seed)
        return ScoredSimConnection(robot, clock, mode=self.mode, speed=self.speed)


def open_page(browser, base: str):  # type: ignore[no-untyped-def]
    context = browser.new_context(viewport={"width": 1480, "height": 1100})
    pg = context.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(base + "/")
    pg.wait_for_selector("#conn-pill[data-state=live]")
    return context, pg, errors


def legend(pg, plot: str) -> list[str]:  # type: ignore[no-untyped-def]
    return pg.eval_on_selector_all(
        f"#{plot} .u-legend .u-series:not(:first-child) th", "els => els.map(e => e.textContent)"
    )


def test_competition_panel_and_the_profiles_sensors(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    source = ScoredSimSource(load_builtin("8x8-loops-a"), seed=4, mode="realtime", speed=SPEED)
    app = create_app(Controller(source), runs_dir=tmp_path / "scored")
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        assert pg.is_hidden("#competition")  # nothing scored before the run
        assert pg.text_content("#robot-name") == "mr32"
        pg.click("#btn-start")
        pg.wait_for_selector("#competition", state="visible")
        pg.wait_for_selector("#led-visiting[data-on=true]")
        pg.wait_for_function(
            "() => Number(document.getElementById('comp-cycles').textContent) > 60"
        )
        assert pg.text_content("#comp-score") == "100"
        assert pg.get_attribute("#led-returning", "data-on") == "false"
        assert pg.get_attribute("#led-end", "data-on") == "false"
        assert pg.text_content("#comp-state") == "Running"
        cycles, left = (int(pg.text_content(f"#comp-{k}")) for k in ("cycles", "left"))
        assert 0 < left < SIM_CYCLES and cycles + left <= SIM_CYCLES  # left trails the cycles
        # the mr32 profile: three range sensors, plotted and tabled by name, with data
        pg.wait_for_function(
            "() => Number(document.getElementById('plot-ir-cm').dataset.points) > 20"
        )
        assert pg.get_attribute("#plot-ir-cm", "data-series") == "left,front,right"
        assert legend(pg, "plot-ir-cm") == ["left", "front", "right"]
        assert "(cm)" in pg.text_content("#plot-ir-cm .u-title")
        assert pg.get_attribute("#sensor-table", "data-sensors") == "left,front,right"
        assert pg.text_content("#ir-cm-front") not in ("", "—")
        shot(pg, "7-competition")
        pg.click("#btn-estop")
        pg.wait_for_selector("#run-state[data-state=estopped]")
        context.close()
        assert errors == [], f"JavaScript errors on the page: {errors}"

    four = RobotConfig(
        name="four-eyed",
        ir_sensors=(
            IRSensorConfig(name="left", angle_deg=45.0),
            IRSensorConfig(name="front", angle_deg=0.0),
            IRSensorConfig(name="right", angle_deg=-45.0),
            IRSensorConfig(name="back", angle_deg=180.0),
        ),
    )
    plain = SimSource(load_builtin("5x5-small"), seed=1, mode="realtime", speed=SPEED)
    app = create_app(Controller(plain, RunConfig(robot=four)), runs_dir=tmp_path / "four")
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        pg.wait_for_selector("#plot-ir-cm[data-series='left,front,right,back']")
        assert legend(pg, "plot-ir-cm") == ["left", "front", "right", "back"]
        assert legend(pg, "plot-ir-raw") == ["left", "front", "right", "back"]
        assert pg.get_attribute("#sensor-table", "data-sensors") == "left,front,right,back"
        assert pg.locator("#ir-cm-back").count() == 1
        assert pg.text_content("#robot-name") == "four-eyed"
        assert pg.is_hidden("#competition")  # our own simulator scores nothing
        shot(pg, "8-four-sensors")
        context.close()
        assert errors == [], f"JavaScript errors on the page: {errors}"


START_FRAME_MAZE = "8x8-tree-b"  # starts in its north-east corner (7, 7)


def cell_boxes(pg) -> dict[str, dict[str, float]]:  # type: ignore[no-untyped-def]
    """Every drawn cell's rectangle on the screen, by its frame coordinates "x,y"."""
    return pg.eval_on_selector_all(
        "#map-cells rect",
        "els => Object.fromEntries(els.map(e => { const b = e.getBoundingClientRect();"
        " return [e.dataset.cell, {x: b.x, y: b.y, w: b.width, h: b.height}]; }))",
    )


def test_a_start_frame_run_is_drawn_relative_to_the_start(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    maze = load_builtin(START_FRAME_MAZE)
    source = SimSource(maze, seed=4, mode="realtime", speed=SPEED, frame="start")
    app = create_app(Controller(source), runs_dir=tmp_path)
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        pg.wait_for_selector("#run-state[data-state=idle]")
        assert pg.text_content("#map-frame") == "map relative to the start"
        assert pg.is_visible("#legend-known")
        # Before any visit the 8 x 8 arena may lie anywhere around the start: 15 x 15 cells.
        assert pg.get_attribute("#map-svg", "data-extent") == "-7,-7,7,7"
        assert pg.text_content("#map-labels text") == "S"
        assert list(cell_boxes(pg)) == ["0,0"]  # only the start is marked so far
        # Where the robot is first drawn, and the start cell's rectangle at that moment.
        pg.evaluate(
            "() => { const robot = document.getElementById('robot');"
            " new MutationObserver((_, obs) => {"
            "  if (robot.getAttribute('visibility') !== 'visible') return;"
            "  const b = robot.querySelector('circle').getBoundingClientRect();"
            "  const s = document.querySelector('#map-cells rect[data-cell=\"0,0\"]')"
            ".getBoundingClientRect();"
            "  window.__first = {x: b.x + b.width / 2, y: b.y + b.height / 2,"
            "   cx: Number(robot.dataset.x), cy: Number(robot.dataset.y),"
            "   start: {x: s.x, y: s.y, w: s.width, h: s.height}};"
            "  obs.disconnect(); }).observe(robot, {attributes: true}); }"
        )
        shot(pg, "9-start-frame-idle")
        pg.click("#btn-start")
        pg.wait_for_function("() => window.__first !== undefined")
        first = pg.evaluate("() => window.__first")
        assert 0 <= first["cx"] < 1 and 0 <= first["cy"] < 1  # the start cell, in cells
        box = first["start"]
        assert box["x"] < first["x"] < box["x"] + box["w"]  # and drawn inside its rectangle
        assert box["y"] < first["y"] < box["y"] + box["h"]

        # West and south of the start the cells are negative; once the robot has been two
        # cells each way, the arena can no longer reach as far east or north.
        pg.wait_for_function(
            "() => [...document.querySelectorAll('#map-cells rect')].some(e => {"
            " const [x, y] = e.dataset.cell.split(',').map(Number); return x <= -2; })"
            " && [...document.querySelectorAll('#map-cells rect')].some(e =>"
            " Number(e.dataset.cell.split(',')[1]) <= -2)",
            timeout=60_000,
        )
        settle(pg)
        boxes = cell_boxes(pg)
        start = boxes["0,0"]
        negative = [k for k in boxes if any(int(v) < 0 for v in k.split(","))]
        assert len(negative) >= 3
        for key, b in boxes.items():  # each cell one cell east per x and one cell up per y
            x, y = (int(v) for v in key.split(","))
            assert abs(b["x"] - (start["x"] + x * start["w"])) < 1.0, key
            assert abs(b["y"] - (start["y"] - y * start["h"])) < 1.0, key
        x0, y0, x1, y1 = (int(v) for v in pg.get_attribute("#map-svg", "data-extent").split(","))
        assert (x0, y0) == (-7, -7) and x1 <= 5 and y1 <= 5  # narrowed by the visits
        drawn = [tuple(int(v) for v in k.split(",")) for k in boxes]
        assert all(x0 <= x <= x1 and y0 <= y <= y1 for x, y in drawn)  # nothing outside it
        known = pg.get_attribute("#map-known-extent", "data-cells")
        kx0, ky0, kx1, ky1 = (int(v) for v in known.split(","))
        assert kx0 <= -2 and ky0 <= -2 and (kx1, ky1) == (0, 0)

        # The true maze lies where its start is the map's: (7, 7) true is (0, 0) here, so its
        # walls span x -7 … 1 and, in SVG rows counted down from the top row 8, 7 … 15.
        pg.check("#toggle-truth")
        lines = pg.eval_on_selector_all(
            "#map-truth line",
            "els => els.map(e => ['x1', 'y1', 'x2', 'y2'].map(a => Number(e.getAttribute(a))))",
        )
        xs = [v for line in lines for v in (line[0], line[2])]
        ys = [v for line in lines for v in (line[1], line[3])]
        assert (min(xs), max(xs), min(ys), max(ys)) == (-7, 1, 7, 15)
        shot(pg, "10-start-frame-running")
        pg.click("#btn-estop")
        pg.wait_for_selector("#run-state[data-state=estopped]")
        context.close()
        assert errors == [], f"JavaScript errors on the page: {errors}"
