"""The simulation setup: maze, seed, noise, speed and frame of the next run, and maze uploads.

A new setup is a new ``SimSource`` handed to ``Controller.configure``, which
refuses while a run exists; the body is fully validated first, so a refused
or malformed request leaves the current source untouched.
"""

from __future__ import annotations

import asyncio
import dataclasses
from typing import Annotated, Any

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from pathfinder.config import NoisePreset
from pathfinder.maze.model import MazeError
from pathfinder.runtime.controller import IllegalTransition
from pathfinder.runtime.source import SimSource
from pathfinder.web.context import WebContext, context
from pathfinder.web.mazes import LibraryFull, UnknownMaze
from pathfinder.web.schemas import MazeInfo, MazeUpload, Problem, SimSetup, SimView, field_error

router = APIRouter(prefix="/api")
Ctx = Annotated[WebContext, Depends(context)]
_NOT_SIM = "the robot source is not the simulator, so there is no simulation setup"
_ERRORS: dict[int | str, dict[str, Any]] = {409: {"model": Problem}}


def _unprocessable(loc: list[str | int], msg: str, kind: str = "value_error") -> JSONResponse:
    return JSONResponse({"detail": [field_error(loc, msg, kind)]}, 422)


def _view(ctx: WebContext, sim: SimSource) -> SimView:
    return SimView(
        maze=ctx.library.name_of(sim.maze),
        seed=sim.seed,
        noise=sim.noise.value,
        speed=sim.speed,
        frame=sim.frame,
        editable=ctx.editable,
        mazes=ctx.library.info(),
    )


@router.get("/sim", response_model=SimView, responses=_ERRORS)
async def get_sim(ctx: Ctx) -> SimView | JSONResponse:
    sim = ctx.sim
    if sim is None:
        return JSONResponse({"detail": _NOT_SIM}, 409)
    return _view(ctx, sim)


@router.put("/sim", response_model=SimView, responses=_ERRORS)
async def put_sim(setup: SimSetup, ctx: Ctx) -> SimView | JSONResponse:
    """Set up the next run; only while no run exists (reset first)."""
    sim = ctx.sim
    if sim is None:
        return JSONResponse({"detail": _NOT_SIM}, 409)
    try:
        maze = ctx.library.get(setup.maze)
    except UnknownMaze as exc:
        return _unprocessable(["body", "maze"], str(exc))
    except MazeError as exc:
        return _unprocessable(["body", "maze"], str(exc), "maze_error")
    new = dataclasses.replace(
        sim,
        maze=maze,
        seed=setup.seed,
        noise=NoisePreset(setup.noise),
        speed=setup.speed,
        frame=setup.frame or sim.frame,  # an older client that never heard of frames keeps it
    )
    try:
        ctx.controller.configure(new)
    except IllegalTransition as exc:
        return JSONResponse({"detail": str(exc)}, 409)
    return _view(ctx, new)


@router.get("/sim/truth", responses=_ERRORS)
async def get_truth(ctx: Ctx) -> JSONResponse:
    """The true maze of the simulation (the dashboard's 'show truth' underlay)."""
    sim = ctx.sim
    if sim is None:
        return JSONResponse({"detail": _NOT_SIM}, 409)
    return JSONResponse(sim.truth.to_json())


@router.post("/mazes", response_model=MazeInfo, status_code=201, responses=_ERRORS)
async def upload_maze(upload: MazeUpload, ctx: Ctx) -> MazeInfo | JSONResponse:
    """Add a maze file to the list; a parse error names the line (422).

    The parse runs in a worker thread: the event loop also runs the control
    loop and the e-stop, and even a bounded maze file takes milliseconds; one
    upload is parsed at a time (``MazeLibrary.parsing``).
    """
    try:
        async with ctx.library.parsing:
            maze = await asyncio.to_thread(ctx.library.parse, upload)
        ctx.library.store(upload.name, maze)
    except LibraryFull as exc:
        return JSONResponse({"detail": str(exc)}, 409)
    except MazeError as exc:
        where = "grid" if "grid" in str(exc).split(":", 1)[0] else "text"
        return _unprocessable(["body", where], str(exc), "maze_error")
    except ValueError as exc:
        return _unprocessable(["body", "name"], str(exc))
    return MazeInfo(name=upload.name, width=maze.width, height=maze.height, builtin=False)
