"""The bench and tune HTML reports in real headless Chromium: plots drawn, nothing fetched.

The browser may load the report file and nothing else; every request it tries
is recorded and aborted.  Screenshots land in ``test-artifacts/``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from browser_support import ARTIFACTS, BROWSER

QUICK = ["--seeds", "1", "--max-sim-time", "120", "--jobs", "1"]

pytestmark = BROWSER


def _open(browser, report: Path, name: str):  # type: ignore[no-untyped-def]
    """The report in a fresh page; what else it asked for, and its JavaScript errors."""
    context = browser.new_context(viewport={"width": 1200, "height": 900})
    page = context.new_page()
    asked: list[str] = []
    errors: list[str] = []
    url = report.resolve().as_uri()

    def route(r) -> None:  # type: ignore[no-untyped-def]
        if r.request.url == url:
            r.continue_()
        else:
            asked.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(url)
    page.wait_for_load_state("load")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"report-{name}.png"), full_page=True)
    return context, page, asked, errors


def main(args: list[str]) -> int:
    """The command in a process of its own (Playwright's loop runs in this thread)."""
    return subprocess.run([sys.executable, "-m", "pathfinder", *args], timeout=300).returncode


def _drawn(page, selector: str) -> int:  # type: ignore[no-untyped-def]
    """How many of ``selector`` the browser laid out with a visible area (a line: a length)."""
    return page.eval_on_selector_all(
        selector,
        "els => els.filter(e => { const b = e.getBoundingClientRect();"
        " return b.width > 0 && (b.height > 0 || e.tagName === 'path'); }).length",
    )


def _no_url(html: str) -> None:
    assert not re.search(r"https?:|//[a-z0-9]|(src|href)\s*=", html, re.IGNORECASE)


def test_bench_report_draws_its_plots_offline(browser, tmp_path: Path) -> None:
    blind = tmp_path / "blind.toml"  # never sees a front wall: collides, marked as failed
    # front walls never seen, and no obstacle watch to stop it short: it collides
    blind.write_text(
        "[survey]\nfront_wall_cm = 1\nfront_free_cm = 2\n[obstacles]\nenabled = false\n"
    )
    base = tmp_path / "base.toml"
    base.write_text("")
    report = tmp_path / "bench.html"
    main(
        [
            "bench",
            "tiny-3x2",
            "5x5-small",
            *QUICK,
            "--config",
            str(base),
            "--config",
            str(blind),
            "--report",
            str(report),
        ]
    )
    html = report.read_text()
    _no_url(html)
    context, page, asked, errors = _open(browser, report, "bench")
    try:
        assert asked == [] and errors == []
        assert _drawn(page, "svg.chart") == 3  # per maze, per phase, per cell
        # per maze: 3 categories (2 mazes and ALL) × 2 configs, side by side
        assert _drawn(page, "svg.chart >> nth=0 >> rect.bar") == 6
        assert _drawn(page, "svg.chart >> nth=1 >> rect.bar") >= 12  # phases stacked
        assert _drawn(page, "text.fail") >= 1  # the blind config's failed runs
        assert page.locator("tr.failed").count() >= 1
        assert "collisions" in page.inner_text("body")
    finally:
        context.close()


def test_tune_report_draws_history_importances_and_best_against_base(
    browser, tmp_path: Path
) -> None:
    report = tmp_path / "tune.html"
    code = main(
        [
            "tune",
            "tiny-3x2",
            "5x5-small",
            "--trials",
            "5",
            *QUICK,
            "--params",
            "motion.cruise=60..100,motion.corner_speed=40..90",
            "--storage",
            str(tmp_path / "s.journal"),
            "--sampler",
            "random",
            "--sampler-seed",
            "2",
            "--validate",
            "8x8-open",
            "--report",
            str(report),
        ]
    )
    assert code == 0
    html = report.read_text()
    _no_url(html)
    context, page, asked, errors = _open(browser, report, "tune")
    try:
        assert asked == [] and errors == []
        assert _drawn(page, "circle.point") + _drawn(page, "path.point") == 5  # every trial
        assert _drawn(page, "path.line") == 1  # best so far
        assert _drawn(page, "svg.chart >> nth=1 >> rect.bar") == 2  # two importances
        headings = page.locator("h2").all_inner_texts()
        assert "Robot time per maze, best against base — search mazes" in headings
        assert "Robot time per maze, best against base — validation mazes" in headings
        assert "Best trial against the base" in headings
    finally:
        context.close()
