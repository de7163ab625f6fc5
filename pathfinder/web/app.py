"""The dashboard server: REST control, the live stream, recordings, and the static page.

``create_app`` takes a ready ``Controller`` (the caller picks simulator or
serial robot) and returns a FastAPI app whose lifespan starts the recorder and
the stream's retainer and, on shutdown, stops the robot and closes the files.
"""

from __future__ import annotations

import time
from collections.abc import AsyncIterator, Collection
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

import pathfinder
from pathfinder.connection import RobotConnectionError
from pathfinder.recording.config import RUNS_DIR
from pathfinder.recording.writer import Recorder
from pathfinder.results import SourceKind
from pathfinder.runtime.controller import Controller, IllegalTransition
from pathfinder.telemetry.encoding import encode
from pathfinder.web import routes_control, routes_replay, routes_runs, routes_sim
from pathfinder.web.auth import Policy, SecurityMiddleware
from pathfinder.web.body_limit import BodyLimitMiddleware
from pathfinder.web.context import WebContext
from pathfinder.web.errors import validation_errors
from pathfinder.web.mazes import MazeLibrary
from pathfinder.web.settings import WebConfig
from pathfinder.web.stream import StreamServer


class StrictJSONResponse(JSONResponse):
    """JSON with NaN/Infinity as null, so no runtime value can make a body unparsable."""

    def render(self, content: Any) -> bytes:
        return encode(content).encode()


def static_dir() -> Path:
    """``pathfinder/static`` in a wheel, ``static/`` beside the package in a checkout."""
    package = Path(pathfinder.__file__).resolve().parent
    for candidate in (package / "static", package.parent / "static"):
        if (candidate / "index.html").is_file():
            return candidate
    raise FileNotFoundError("the dashboard's static files are missing (static/index.html)")


def create_app(
    controller: Controller,
    *,
    runs_dir: Path = RUNS_DIR,
    config: WebConfig | None = None,
    library: MazeLibrary | None = None,
    token: str | None = None,
    protect_reads: bool = False,
    allowed_hosts: Collection[str] | None = None,
    stamp: str | None = None,
) -> FastAPI:
    config = config or WebConfig()
    library = library or MazeLibrary()
    stamp = stamp or time.strftime("%Y%m%dT%H%M%S", time.gmtime())

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        recorder = Recorder(controller.hub, runs_dir, stamp=stamp, config=config.recording)
        stream = StreamServer(controller.hub, config.stream)
        ctx = WebContext(controller, library, recorder, stream, runs_dir, config, token is not None)
        recorder.header = ctx.recording_header
        app.state.ctx = ctx
        recorder.start()
        stream.retainer.start()
        if controller.source.kind is SourceKind.SERIAL:
            await controller.prepare()  # the robot's link shows on the page before start
        try:
            yield
        finally:
            await controller.aclose()
            await stream.retainer.aclose()
            await recorder.aclose()

    app = FastAPI(
        title="Pathfinder dashboard",
        version=pathfinder.__version__,
        lifespan=lifespan,
        default_response_class=StrictJSONResponse,
        docs_url=None,  # Swagger UI would load its scripts from a CDN; the schema stays
        redoc_url=None,
    )

    @app.exception_handler(IllegalTransition)
    async def _conflict(_request: Request, exc: IllegalTransition) -> JSONResponse:
        return StrictJSONResponse({"detail": str(exc)}, 409)

    @app.exception_handler(RobotConnectionError)
    async def _unavailable(_request: Request, exc: RobotConnectionError) -> JSONResponse:
        # The robot cannot be reached or refused (link down, e-stop latched): say so, 503.
        return StrictJSONResponse({"detail": f"robot unavailable: {exc}"}, 503)

    @app.exception_handler(RequestValidationError)
    async def _invalid(_request: Request, exc: RequestValidationError) -> JSONResponse:
        # FastAPI's own handler echoes the input, and json.dumps refuses an echoed NaN.
        return StrictJSONResponse({"detail": validation_errors(exc.errors())}, 422)

    app.state.replay = routes_replay.ReplayStore()  # recordings looked at: list facts, replay
    for module in (routes_control, routes_sim, routes_runs, routes_replay):
        app.include_router(module.router)

    static = static_dir()
    app.mount("/static", StaticFiles(directory=static), name="static")

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(static / "index.html", headers={"Cache-Control": "no-cache"})

    app.add_middleware(BodyLimitMiddleware, config=config.body)
    app.add_middleware(
        SecurityMiddleware,
        policy=Policy(token=token, protect_reads=protect_reads, allowed_hosts=allowed_hosts),
    )
    return app
