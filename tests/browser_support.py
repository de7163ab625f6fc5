"""What every browser test shares: where Chromium is, how it is started, a served app.

The dashboard, look-back, papercut and report tests all drive Debian's Chromium through
Playwright; one copy of the launch flags keeps them from drifting apart (without the
background-networking flags Chromium keeps dialling hosts this machine cannot reach).
"""

from __future__ import annotations

import contextlib
import importlib.util
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"
TIMEOUT_MS = 15_000

# pytestmark for a module of browser tests: marked, and skipped with a reason without Chromium
BROWSER = [
    pytest.mark.browser,
    pytest.mark.skipif(
        not CHROMIUM.exists(), reason="needs /usr/bin/chromium (apt-get install chromium)"
    ),
]


@contextlib.contextmanager
def launch_chromium() -> Iterator[Any]:
    """Headless Chromium for one module's tests (starting it costs about a second)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            yield browser
        finally:
            browser.close()


@contextlib.contextmanager
def uvicorn_thread(app: object) -> Iterator[str]:
    """A real uvicorn server on a free loopback port, in a background thread."""
    import uvicorn

    if not any(importlib.util.find_spec(m) for m in ("websockets", "wsproto")):
        pytest.fail("uvicorn needs the 'websockets' package for the live stream")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 15
        while not server.started:
            assert thread.is_alive() and time.monotonic() < deadline, "uvicorn did not start"
            time.sleep(0.02)
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)


def screenshot(pg: Any, name: str) -> None:
    """A full-page picture in test-artifacts/ for a person to look at."""
    ARTIFACTS.mkdir(exist_ok=True)
    pg.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)
