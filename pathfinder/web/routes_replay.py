"""Looking back at recorded runs: the run list's facts, replay at any robot time, traces.

``GET /api/runs/{id}/state?t=SECONDS`` answers the run as it stood at robot
time ``t`` in ``GET /api/state``'s shape (with a ``replay`` part holding what
the page draws: the map then, the pose trail, the latest sensors and motors,
the log so far); ``/timeline`` gives a slider its span and the times the
decision changed; ``/traces`` the sensors and motors of a window.  The active
run's recording may be replayed too: each request first reads what was
appended since the last one (``pathfinder.recording.index``).

Indexing and answering run in a worker thread (a first look at a long run
reads its whole file), one request at a time per server: the cache of
indexes is shared, and the event loop that drives the robot never waits.
"""

from __future__ import annotations

import asyncio
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query
from fastapi.responses import JSONResponse, PlainTextResponse
from starlette.requests import HTTPConnection

from pathfinder.recording.facts import FactsCache
from pathfinder.recording.index import IndexCache, RunIndex
from pathfinder.recording.reader import RecordingError, find_run
from pathfinder.render import map_doc_ascii
from pathfinder.web.context import WebContext, context
from pathfinder.web.schemas import Problem

router = APIRouter(prefix="/api")
Ctx = Annotated[WebContext, Depends(context)]
TRACE_WINDOW_MAX_S = 600.0
"""The widest traces window one request may ask for (robot seconds)."""


@dataclass
class ReplayStore:
    """The server's caches of recordings looked at: facts for the list, indexes for replay."""

    facts: FactsCache = field(default_factory=FactsCache)
    indexes: IndexCache = field(default_factory=IndexCache)
    lock: threading.Lock = field(default_factory=threading.Lock)


def replay_store(conn: HTTPConnection) -> ReplayStore:
    store: ReplayStore = conn.app.state.replay
    return store


Store = Annotated[ReplayStore, Depends(replay_store)]
Seconds = Annotated[float | None, Query(allow_inf_nan=False, description="robot time, s")]


def run_facts_for(store: ReplayStore, paths: list[Path]) -> list[dict[str, Any]]:
    """The list's facts of each path (cached; scanned in the caller's worker thread)."""
    with store.lock:
        out = [store.facts.get(p) for p in paths]
        store.facts.forget_missing(set(paths))
    return out


async def _answer(ctx: WebContext, store: ReplayStore, run: str, ask: Any) -> Any:
    """``ask(index)`` on the recording ``run``, in a worker thread; 404/422 as JSON."""
    try:
        path = find_run(ctx.runs_dir, run)
    except RecordingError as exc:
        return JSONResponse({"detail": str(exc)}, 404)

    def work() -> Any:
        with store.lock:
            index = store.indexes.get(path)
            return ask(index)

    try:
        return await asyncio.to_thread(work)
    except RecordingError as exc:
        return JSONResponse({"detail": str(exc)}, 422)


def _at(index: RunIndex, t: float | None) -> float:
    start, end = index.span
    return end if t is None else min(max(t, start), end)


@router.get(
    "/runs/{run}/state",
    responses={404: {"model": Problem}, 422: {"model": Problem}},
    summary="The recorded run at robot time t, in /api/state's shape",
)
async def get_run_state(
    ctx: Ctx,
    store: Store,
    run: str,
    t: Seconds = None,
    map_version: Annotated[
        int | None, Query(description="the map version held: not sent again if unchanged")
    ] = None,
) -> Any:
    """``t`` in the messages' robot time (clamped to the recording); omitted: its end."""
    return await _answer(ctx, store, run, lambda index: index.snapshot(_at(index, t), map_version))


@router.get(
    "/runs/{run}/map",
    responses={
        200: {"content": {"text/plain": {}}},
        404: {"model": Problem},
        422: {"model": Problem},
    },
    response_class=PlainTextResponse,
    summary="The recorded map at robot time t as the paper's ASCII map",
)
async def get_run_map(ctx: Ctx, store: Store, run: str, t: Seconds = None) -> Any:
    """As ``GET /api/map?format=ascii`` draws the live map, with the robot where it was then;
    before the recording's first map, empty."""

    def ask(index: RunIndex) -> PlainTextResponse:
        at = _at(index, t)
        doc = (index.map_at(at) or {}).get("map")
        arbiter = index.streams["arbiter"].last(at) or {}
        return PlainTextResponse(map_doc_ascii(doc, arbiter.get("cell")) if doc else "")

    return await _answer(ctx, store, run, ask)


@router.get(
    "/runs/{run}/timeline",
    responses={404: {"model": Problem}, 422: {"model": Problem}},
    summary="A recording's robot-time span, decision times, robot, summary and true maze",
)
async def get_run_timeline(ctx: Ctx, store: Store, run: str) -> Any:
    return await _answer(ctx, store, run, lambda index: index.timeline())


@router.get(
    "/runs/{run}/traces",
    responses={404: {"model": Problem}, 422: {"model": Problem}},
    summary="The recorded sensors and motors messages between two robot times",
)
async def get_run_traces(
    ctx: Ctx, store: Store, run: str, t0: Seconds = None, t1: Seconds = None
) -> Any:
    if t0 is not None and t1 is not None and t1 < t0:
        return JSONResponse(
            {"detail": [{"loc": ["query", "t1"], "msg": "t1 is before t0", "type": "value_error"}]},
            422,
        )

    def ask(index: RunIndex) -> dict[str, Any]:
        end = _at(index, t1)
        start = _at(index, t0) if t0 is not None else max(index.span[0], end - 30.0)
        start = max(start, end - TRACE_WINDOW_MAX_S)
        return {"t0": start, "t1": end, **index.traces(start, end)}

    return await _answer(ctx, store, run, ask)
