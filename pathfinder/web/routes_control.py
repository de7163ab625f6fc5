"""State, run control, e-stop, the map, and the live stream.

Control endpoints take no body: each is one transition of the controller's
state machine, which refuses illegal ones with a reason (409).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Query, Request, WebSocket
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, PlainTextResponse, Response

from pathfinder.web.context import WebContext, context
from pathfinder.web.schemas import Problem, StateView, Transition


async def no_body(request: Request) -> None:
    """A body on a control request means the client expected something we would ignore."""
    if (await request.body()).strip():
        raise RequestValidationError(
            [{"loc": ("body",), "msg": "this endpoint takes no body", "type": "extra_forbidden"}]
        )


router = APIRouter(prefix="/api")
Ctx = Annotated[WebContext, Depends(context)]
NoBody = Depends(no_body)
_CONFLICT: dict[int | str, dict[str, Any]] = {409: {"model": Problem}}


@router.get("/state", response_model=StateView, summary="Phase, pose, behaviour, link, counters")
async def get_state(ctx: Ctx) -> dict[str, Any]:
    return {
        **ctx.controller.snapshot(),
        "recording": ctx.recorder.current_id,
        "recording_error": ctx.recorder.error,
        "stream_clients": ctx.stream.clients,
    }


@router.get("/auth", summary="Check the token (always requires it when the server has one)")
async def get_auth(ctx: Ctx) -> dict[str, bool]:
    return {"token_required": ctx.token_required}


def _transition(ctx: WebContext) -> Transition:
    return Transition(state=ctx.controller.state.value, run_id=ctx.controller.run_id)


@router.post("/run/start", response_model=Transition, responses=_CONFLICT, dependencies=[NoBody])
async def start(ctx: Ctx) -> Transition:
    """Start a new run, or resume a stopped or paused one."""
    await ctx.controller.start()
    return _transition(ctx)


@router.post("/run/stop", response_model=Transition, responses=_CONFLICT, dependencies=[NoBody])
async def stop(ctx: Ctx) -> Transition:
    """Stop the motors; start resumes the same run, reset begins a new one."""
    await ctx.controller.stop()
    return _transition(ctx)


@router.post("/run/reset", response_model=Transition, responses=_CONFLICT, dependencies=[NoBody])
async def reset(ctx: Ctx) -> Transition:
    """Forget the run (and clear a latched e-stop); the next start is a new run."""
    await ctx.controller.reset()
    return _transition(ctx)


@router.post("/estop", response_model=Transition)
async def estop(ctx: Ctx) -> Transition:
    """Emergency stop: always allowed, motors stop at once and stay stopped until reset."""
    await ctx.controller.estop()
    return _transition(ctx)


@router.get(
    "/map",
    responses={
        200: {"content": {"text/plain": {}, "image/svg+xml": {}, "application/json": {}}},
        **_CONFLICT,
    },
)
async def get_map(
    ctx: Ctx,
    format: Annotated[Literal["ascii", "svg", "json"], Query()] = "json",
    truth: Annotated[bool, Query(description="draw the true maze underneath (simulation)")] = False,
) -> Response:
    """The agent's map: the paper's ASCII map, an SVG picture, or the JSON document."""
    if truth and ctx.sim is None:
        return JSONResponse({"detail": "no true maze: the robot is not simulated"}, 409)
    rendered = ctx.controller.render_map(format, truth=truth)
    if format == "ascii":
        return PlainTextResponse(rendered)
    if format == "svg":
        return Response(rendered, media_type="image/svg+xml")
    return JSONResponse(rendered)


@router.websocket("/stream")
async def stream(websocket: WebSocket) -> None:
    """Every telemetry message as JSON text frames (see docs/dashboard.md)."""
    ctx = context(websocket)
    await ctx.stream.serve(websocket, ctx.hello())
