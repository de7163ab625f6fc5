"""Recorded runs: the list, and each one as JSON Lines or MCAP.

The file being written is served up to its last complete line, so a download
during a run is always a valid recording (just a shorter one).  A gzip'd
recording downloads as plain JSON Lines, like one written uncompressed.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Query
from fastapi.responses import JSONResponse, Response

from pathfinder.recording.reader import RecordingError, find_run, list_runs, recording_stem
from pathfinder.web.context import WebContext, context
from pathfinder.web.mcap_download import jsonl_response, mcap_response
from pathfinder.web.routes_replay import Store, run_facts_for
from pathfinder.web.schemas import Problem, RunView

router = APIRouter(prefix="/api")
Ctx = Annotated[WebContext, Depends(context)]


@router.get("/runs", response_model=list[RunView])
async def get_runs(ctx: Ctx, store: Store) -> list[dict[str, Any]]:
    infos = await asyncio.to_thread(list_runs, ctx.runs_dir)
    active = ctx.recorder.active_id
    facts = await asyncio.to_thread(run_facts_for, store, [info.path for info in infos])
    return [
        {**info.to_json(), "active": info.id == active, **fact}
        for info, fact in zip(infos, facts, strict=True)
    ]


@router.get(
    "/runs/{run}",
    responses={
        200: {"content": {"application/x-ndjson": {}, "application/octet-stream": {}}},
        404: {"model": Problem},
        422: {"model": Problem},
    },
)
async def get_run(
    run: str,
    ctx: Ctx,
    format: Annotated[Literal["jsonl", "mcap"], Query()] = "jsonl",
) -> Response:
    """Download a recording by id (or by run number: the newest run with it)."""
    try:
        path = find_run(ctx.runs_dir, run)
    except RecordingError as exc:
        return JSONResponse({"detail": str(exc)}, 404)
    if format == "jsonl":
        try:
            return await asyncio.to_thread(jsonl_response, path)
        except OSError as exc:
            return JSONResponse({"detail": f"{run}: cannot read: {exc.strerror or exc}"}, 404)
        except RecordingError as exc:  # damaged or over-long: said before any byte is sent
            return JSONResponse({"detail": str(exc)}, 422)
    try:
        return await mcap_response(path, f"{recording_stem(path)}.mcap")
    except RecordingError as exc:
        return JSONResponse({"detail": str(exc)}, 422)
