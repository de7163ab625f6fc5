"""The dashboard marks an obstacle that is not a wall: where, and since when (headless Chromium)."""

from __future__ import annotations

import json

from browser_support import BROWSER, uvicorn_thread
from test_browser_dashboard import open_page, sim_controller

from pathfinder.agent.gridmap import GridMap
from pathfinder.types import EdgeState, Heading
from pathfinder.web.app import create_app

pytestmark = BROWSER


def draw(browser, tmp_path, gmap: GridMap, testid: str) -> dict:  # type: ignore[no-untyped-def]
    """``gmap`` drawn by the dashboard's MapView: the ``testid`` marks, their title, the walls."""
    message = {"type": "map", "run_id": 1, "version": gmap.version, "map": gmap.to_json()}
    app = create_app(sim_controller(), runs_dir=tmp_path / "runs")
    with uvicorn_thread(app) as base:
        context, pg, errors = open_page(browser, base)
        drawn = pg.evaluate(
            """async ([message, testid]) => {
                const { MapView } = await import('/static/js/mapview.js');
                const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
                document.body.appendChild(svg);
                new MapView(svg).setMap(message);
                const o = [...svg.querySelectorAll(`[data-testid=${testid}]`)];
                return {
                    cells: o.map(e => e.dataset.cell),
                    lines: o.map(e => [e.getAttribute('x1'), e.getAttribute('y1'),
                                       e.getAttribute('x2'), e.getAttribute('y2')]),
                    title: o.length ? o[0].textContent : '',
                    walls: svg.querySelector('#map-walls').childElementCount,
                };
            }""",
            [json.loads(json.dumps(message)), testid],
        )
        context.close()
    assert errors == [], f"JavaScript errors on the page: {errors}"
    return drawn


def test_a_blocked_cell_is_drawn_as_an_obstacle_not_a_wall(browser, tmp_path) -> None:  # type: ignore[no-untyped-def]
    gmap = GridMap(4, 1, (0, 0))
    for x in range(3):
        gmap.set_connection((x, 0), Heading.E, EdgeState.FREE, 3)
    gmap.block((2, 0), until=14.5, since=2.5)
    drawn = draw(browser, tmp_path, gmap, "map-obstacle")
    assert drawn["cells"] == ["2,0"]
    assert "seen at 2.5 s" in drawn["title"] and "until 14.5 s" in drawn["title"]
    assert drawn["walls"] == 2 * 4 + 2  # the outer walls only: the obstacle added none


def test_a_wall_read_with_company_near_is_drawn_as_doubted(browser, tmp_path) -> None:  # type: ignore[no-untyped-def]
    gmap = GridMap(3, 1, (0, 0))
    gmap.set_connection((0, 0), Heading.E, EdgeState.FREE, 3)
    gmap.set_connection((1, 0), Heading.E, EdgeState.OCCUPIED, 3)
    gmap.doubt((1, 0), Heading.E, since=4.0)  # maybe the robot standing in (2, 0)
    drawn = draw(browser, tmp_path, gmap, "map-doubted-wall")
    assert drawn["lines"] == [["2", "0", "2", "1"]]  # the line between (1, 0) and (2, 0), once
    assert "another robot near" in drawn["title"]
    # still a wall for driving, but not a wall in the map: drawn as doubted, not as a wall
    assert drawn["walls"] == 2 * 3 + 2
