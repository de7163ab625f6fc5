"""Looking back at runs in real headless Chromium: the result, the Runs panel, replay,
comparing two runs, and a reload mid-run (against a real server and simulator)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from browser_support import BROWSER, TIMEOUT_MS, uvicorn_thread
from test_browser_dashboard import ScoredSimSource, open_page, settle, shot

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app

SPEED = 10.0  # tiny-3x2 takes 16 robot seconds: under two wall seconds
LONG_SPEED = 3.0  # 8x8-loops-a takes over 120 robot seconds: 40 s, far past a reload

pytestmark = BROWSER


class Server:
    def __init__(self, controller: Controller, base: str) -> None:
        self.controller = controller
        self.base = base

    def get(self, path: str, **params: Any) -> Any:
        response = httpx.get(self.base + path, params=params, timeout=30)
        response.raise_for_status()
        return response.json()

    def setup(self, maze: str, seed: int, speed: float = SPEED) -> None:
        httpx.post(f"{self.base}/api/estop")
        assert httpx.post(f"{self.base}/api/run/reset").json()["state"] == "idle"
        body = {"maze": maze, "seed": seed, "noise": "default", "speed": speed}
        assert httpx.put(f"{self.base}/api/sim", json=body).status_code == 200


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    source = SimSource(load_builtin("tiny-3x2"), seed=4, mode="realtime", speed=SPEED)
    controller = Controller(source)
    app = create_app(controller, runs_dir=tmp_path_factory.mktemp("runs"))
    with uvicorn_thread(app) as base:
        yield Server(controller, base)


@pytest.fixture
def page(browser, server: Server):  # type: ignore[no-untyped-def]
    server.setup("tiny-3x2", 4)
    context = browser.new_context(viewport={"width": 1480, "height": 1100})
    pg = context.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    errors: list[str] = []
    pg.on("pageerror", lambda exc: errors.append(str(exc)))
    pg.goto(server.base + "/")
    pg.wait_for_selector("#conn-pill[data-state=live]")
    pg.wait_for_selector("#run-state[data-state=idle]")
    yield pg
    context.close()
    assert errors == [], f"JavaScript errors on the page: {errors}"


def finish_a_run(pg, server: Server) -> str:  # type: ignore[no-untyped-def]
    """Start, wait for the end; the recording's id."""
    pg.click("#btn-start")
    pg.wait_for_selector("#run-state[data-state=finished]", timeout=60_000)
    return str(server.get("/api/state")["recording"])


def test_the_result_shows_at_the_end_and_the_run_is_listed(page, server: Server) -> None:  # type: ignore[no-untyped-def]
    recording = finish_a_run(page, server)
    page.wait_for_selector("#result:not([hidden])")
    summary = server.get(f"/api/runs/{recording}/timeline")["summary"]
    shortest = load_builtin("tiny-3x2").shortest_return_length()
    assert page.get_attribute("#result-outcome", "data-outcome") == "home"
    assert page.text_content("#result-outcome") == "home"
    figure = lambda key: page.text_content(f"[data-testid=result-{key}]")  # noqa: E731
    assert figure("return_cells") == str(summary["return_cells"])
    assert figure("shortest_return_cells") == str(shortest)
    assert figure("explore_cells") == str(summary["explore_cells"])
    assert figure("sim_time_s") == f"{summary['sim_time_s']:.1f} s"
    assert figure("return_s") == f"{summary['phase_times']['return_s']:.1f} s"
    assert figure("proof") == summary["proof"]
    assert figure("collisions") == str(summary["collisions"])
    # the route driven, cell by cell, on the map
    route = page.locator("[data-testid=map-route-driven]")
    assert route.get_attribute("data-cells") == str(len(summary["route"]))
    # ... and the Runs panel lists the run with what it did
    row = page.locator(f"[data-testid=run-row-{recording}]")
    row.wait_for()
    page.wait_for_function(
        f"() => document.querySelector('[data-testid=run-row-{recording}] .outcome')"
        ".textContent === 'home'"
    )
    text = row.inner_text()
    assert "tiny-3x2" in text and "simulator · mr32" in text
    assert f"{summary['return_cells']} / {shortest}" in text
    shot(page, "lookback-1-result")


def test_replay_seeks_to_a_time(page, server: Server) -> None:  # type: ignore[no-untyped-def]
    recording = finish_a_run(page, server)
    timeline = server.get(f"/api/runs/{recording}/timeline")
    decisions = timeline["decisions"]
    t = decisions[len(decisions) // 2]
    then = server.get(f"/api/runs/{recording}/state", t=t)
    page.click(f"[data-testid=run-open-{recording}]")
    page.wait_for_selector("#replay-bar:not([hidden])")
    page.eval_on_selector(
        "#replay-slider",
        "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }",
        t,
    )
    page.wait_for_function(f"() => Number(document.body.dataset.replayT) === {t}")
    settle(page)
    # the behaviour panel, the map and the robot as they were at t, not at the end
    assert page.text_content("#active-behaviour") == (then["active_behaviour"] or "none")
    assert page.text_content("#phase") == then["phase"]
    assert page.get_attribute("#map-svg", "data-version") == str(then["replay"]["map"]["version"])
    x, y = page.eval_on_selector("#robot", "e => [Number(e.dataset.x), Number(e.dataset.y)]")
    cell_m = timeline["cell_m"]
    assert x == pytest.approx(then["pose"]["x"] / cell_m, abs=1e-3)
    assert y == pytest.approx(then["pose"]["y"] / cell_m, abs=1e-3)
    trail = int(page.get_attribute("[data-testid=map-trail]", "data-points") or 0)
    assert trail == len(then["replay"]["trail"]) > 1
    assert page.is_hidden("#result")  # the run had not ended at t
    # the traces: a window centred on t, with the recorded samples around it
    page.wait_for_function("() => Number(document.getElementById('plot-ir-cm').dataset.points) > 5")
    lo, hi = (float(v) for v in page.get_attribute("#plot-ir-cm", "data-range").split(","))
    assert (lo + hi) / 2 == pytest.approx(t, abs=0.01)
    # the ASCII map is the recording's then, not the live (finished) run's: at the first
    # decision where the two differ, and again after seeking on with the map shown
    live = httpx.get(f"{server.base}/api/map", params={"format": "ascii"}).text

    def ascii_at(at: float) -> str:
        url = f"{server.base}/api/runs/{recording}/map"
        return httpx.get(url, params={"t": at}).text

    early = next(d for d in decisions if ascii_at(d) != live)
    page.eval_on_selector(
        "#replay-slider",
        "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }",
        early,
    )
    page.wait_for_function(f"() => Number(document.body.dataset.replayT) === {early}")
    page.click("#btn-ascii")
    shown = "(want) => document.getElementById('ascii-map').textContent === want"
    page.wait_for_function(shown, arg=ascii_at(early))
    page.eval_on_selector(
        "#replay-slider",
        "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }",
        t,
    )
    page.wait_for_function(shown, arg=ascii_at(t))
    page.click("#btn-ascii")
    shot(page, "lookback-2-replay")
    # step to the next decision, then play to the end at x50: the result comes back
    page.click("#replay-next")
    nxt = decisions[len(decisions) // 2 + 1]
    page.wait_for_function(f"() => Number(document.body.dataset.replayT) === {nxt}")
    page.select_option("#replay-speed", "50")
    page.click("#replay-play")
    page.wait_for_selector("#result:not([hidden])")
    assert page.get_attribute("#result-outcome", "data-outcome") == "home"
    page.click("#replay-exit")
    page.wait_for_selector("#replay-bar", state="hidden")


def test_compare_two_runs(page, server: Server) -> None:  # type: ignore[no-untyped-def]
    first = finish_a_run(page, server)
    server.setup("tiny-3x2", 9)
    page.wait_for_selector("#run-state[data-state=idle]")
    second = finish_a_run(page, server)
    page.locator(f"[data-testid=run-pick-{first}]").check()
    page.locator(f"[data-testid=run-pick-{second}]").check()
    page.click("#runs-compare")
    page.wait_for_selector("#compare:not([hidden])")
    page.wait_for_selector("[data-testid=cmp-map-route-b]")
    a = server.get(f"/api/runs/{first}/timeline")["summary"]
    b = server.get(f"/api/runs/{second}/timeline")["summary"]
    for name, summary in (("a", a), ("b", b)):
        route = page.locator(f"[data-testid=cmp-map-route-{name}]")
        assert route.get_attribute("data-cells") == str(len(summary["route"]))
    cell = lambda key, col: page.text_content(f"[data-testid=compare-{key}-{col}]")  # noqa: E731
    assert cell("sim_time_s", "a") == f"{a['sim_time_s']:.1f} s"
    assert cell("sim_time_s", "b") == f"{b['sim_time_s']:.1f} s"
    delta = b["sim_time_s"] - a["sim_time_s"]
    sign = "+" if delta > 0 else "−"
    shown = f"{sign}{abs(delta):.1f} s"
    assert cell("sim_time_s", "delta") == ("0" if shown[1:] == "0.0 s" else shown)
    d_cells = b["explore_cells"] - a["explore_cells"]
    assert cell("explore_cells", "delta") == (
        "0" if d_cells == 0 else f"{'+' if d_cells > 0 else '−'}{abs(d_cells)}"
    )
    assert cell("proof", "a") == a["proof"]
    shot(page, "lookback-3-compare")


def test_a_reload_mid_run_keeps_the_traces_and_the_log(page, server: Server) -> None:  # type: ignore[no-untyped-def]
    server.setup("8x8-loops-a", 4, LONG_SPEED)
    page.wait_for_selector("#run-state[data-state=idle]")
    page.click("#btn-start")
    page.wait_for_selector("#run-state[data-state=running]")
    page.wait_for_function(
        "() => parseFloat(document.getElementById('robot-time').textContent) > 12"
    )
    page.reload()
    page.wait_for_selector("#conn-pill[data-state=live]")
    page.wait_for_selector("#run-state[data-state=running]")
    # the traces hold what happened before the reload (from the recording), not only after
    page.wait_for_function(
        "() => { const p = document.getElementById('plot-ir-cm');"
        " return Number(p.dataset.points) > 50 && p.dataset.first !== ''"
        " && Number(p.dataset.first) < 2; }"
    )
    # the log too: the run's recorded lines (its start among them) are back, stamped in robot time
    recorded = server.get(f"/api/runs/{server.get('/api/state')['recording']}/state")
    # a line recorded just now may still be on its way over the stream: wait for each
    messages = [line["message"] for line in recorded["replay"]["log"]]
    page.wait_for_function(
        "ms => { const shown = [...document.querySelectorAll('#log div')].map(e => e.textContent);"
        " return ms.every(m => shown.some(s => s.includes(m))); }",
        arg=messages,
    )
    stamped = page.eval_on_selector_all(
        "#log div", "els => els.map(e => [e.textContent, e.dataset.t])"
    )
    # the start's state line came back from the recording with its robot-time stamp (near 0)
    assert any("running" in text and t != "" and float(t) < 1 for text, t in stamped)
    shot(page, "lookback-4-reloaded")
    # the active run opens in replay too, up to now; back to live, the page follows it again
    active = server.get("/api/state")["recording"]
    page.click(f"[data-testid=run-open-{active}]")
    page.wait_for_selector("#replay-bar:not([hidden])")
    assert float(page.get_attribute("#replay-slider", "max") or 0) > 12
    page.click("#replay-exit")
    page.wait_for_selector("#replay-bar", state="hidden")
    # back to live, the page reconnects and redraws the run from its next message, and
    # follows it: a second past the first time shown after the exit.  (That first time may
    # still be the replay's, about to be cleared to "—" by the new connection's hello: it is
    # judged inside the page, so no reading can fall between the clearing and the check.)
    page.wait_for_function(
        "() => { const t = parseFloat(document.getElementById('robot-time').textContent);"
        " if (isNaN(t)) return false;"
        " if (window.firstAfterExit === undefined) window.firstAfterExit = t;"
        " return t > window.firstAfterExit + 1; }"
    )
    page.wait_for_function("() => Number(document.getElementById('plot-ir-cm').dataset.first) < 2")
    httpx.post(f"{server.base}/api/run/stop")


def test_a_stopped_scored_run_shows_its_score_and_leds(browser, tmp_path_factory) -> None:  # type: ignore[no-untyped-def]
    source = ScoredSimSource(load_builtin("8x8-loops-a"), seed=4, mode="realtime", speed=SPEED)
    app = create_app(Controller(source), runs_dir=tmp_path_factory.mktemp("scored"))
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        pg.click("#btn-start")
        pg.wait_for_selector("#led-visiting[data-on=true]")  # the simulator credited the target
        pg.click("#btn-stop")
        pg.wait_for_selector("#result:not([hidden])")
        assert pg.get_attribute("#result-outcome", "data-outcome") == "stopped"
        assert pg.text_content("[data-testid=result-score]") == "100"
        assert pg.text_content("[data-testid=result-leds]") == "visiting"
        shot(pg, "lookback-5-scored")
        pg.click("#btn-start")  # resumed: the stop was not the end
        pg.wait_for_selector("#result", state="hidden")
        pg.click("#btn-estop")
        pg.wait_for_selector("#run-state[data-state=estopped]")
        context.close()
        assert errors == [], f"JavaScript errors on the page: {errors}"


def test_a_state_answer_older_than_a_stop_keeps_its_result(browser, tmp_path_factory) -> None:  # type: ignore[no-untyped-def]
    """The page asks ``/api/state`` 300 ms after a run starts; a stop that lands before
    that answer is read must win: the answer says "running" only because it is older."""
    source = ScoredSimSource(load_builtin("8x8-loops-a"), seed=4, mode="realtime", speed=SPEED)
    app = create_app(Controller(source), runs_dir=tmp_path_factory.mktemp("late-state"))
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        held: list[Any] = []
        holding = [True]

        def hold_while_running(route: Any) -> None:
            if not holding[0]:
                route.continue_()
                return
            held.append(route)  # answered by the server below, read by the page later

        pg.route("**/api/state", hold_while_running)
        with pg.expect_request("**/api/state"):
            pg.click("#btn-start")
        pg.wait_for_selector("#led-visiting[data-on=true]")
        # The route handler runs when Playwright next dispatches events, which can be
        # after the LED is seen (CI saw it so, under load): let it dispatch until it has.
        deadline = time.monotonic() + 10.0
        while not held and time.monotonic() < deadline:
            pg.wait_for_timeout(20)
        assert held, "the page's /api/state request never reached the route"
        answers = [(route, route.fetch()) for route in held]  # the server says "running" now
        assert answers[0][1].json()["state"] == "running"
        pg.click("#btn-stop")
        pg.wait_for_selector("#result:not([hidden])")
        holding[0] = False
        answers += [(route, route.fetch()) for route in held[len(answers) :]]
        for route, response in answers:
            with pg.expect_response("**/api/state"):
                route.fulfill(response=response)
        pg.evaluate("() => new Promise((done) => setTimeout(done, 50))")  # the answer is read
        assert pg.get_attribute("#run-state", "data-state") == "stopped"
        assert pg.is_visible("#result")
        assert pg.get_attribute("#result-outcome", "data-outcome") == "stopped"
        context.close()
        assert errors == [], f"JavaScript errors on the page: {errors}"
