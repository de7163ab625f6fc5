"""A request-body cap per route, answered with 413 before the body is read into memory.

The event loop that parses a request body also runs the control loop, so a
100 MB ``PUT /api/sim`` stalled the robot for a second and a 300 MB one for
eleven.  Every route gets a cap sized for what it legitimately receives: a few
hundred bytes for control and setup, enough for the largest maze file for an
upload.  The declared ``Content-Length`` is checked first; a chunked body is
counted as it arrives and the request is cut off at the cap.  ``/api/estop``
is exempt because it never reads its body: an e-stop must never be refused.
"""

from __future__ import annotations

import json

from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from pathfinder.web.schemas import MAX_UPLOAD_CHARS

NEVER_READ = frozenset({"/api/estop"})
"""Routes that ignore their body, so no cap can keep them from answering."""


class BodyLimitConfig(BaseModel):
    """Largest request body per route, in bytes."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    default_bytes: int = Field(
        16 * 1024,
        ge=1,
        description="every route not listed below (PUT /api/sim is under 200 bytes)",
    )
    maze_upload_bytes: int = Field(
        4 * MAX_UPLOAD_CHARS + 4096,
        ge=1,
        description="POST /api/mazes: a maze file and its grid, each up to the maze file "
        "maximum, with room for JSON escaping",
    )

    def limit_for(self, method: str, path: str) -> int | None:
        if path in NEVER_READ:
            return None
        if method == "POST" and path == "/api/mazes":
            return self.maze_upload_bytes
        return self.default_bytes


class _TooLarge(HTTPException):
    """Raised from ``receive``: an HTTPException, so FastAPI's body parsing passes it on as 413."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, _detail(limit), headers={"Connection": "close"})


def _detail(limit: int) -> str:
    return f"request body too large: this endpoint accepts at most {limit} bytes"


class BodyLimitMiddleware:
    def __init__(self, app: ASGIApp, config: BodyLimitConfig) -> None:
        self.app = app
        self.config = config

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.config.limit_for(scope.get("method", "GET"), scope["path"])
        if limit is None:
            await self.app(scope, receive, send)
            return
        declared = _content_length(scope)
        if declared is not None and declared > limit:
            await _refuse(send, limit)
            return
        received = 0
        started = False

        async def counted_receive() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise _TooLarge(limit)
            return message

        async def tracked_send(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, counted_receive, tracked_send)
        except _TooLarge:
            if not started:
                await _refuse(send, limit)


def _content_length(scope: Scope) -> int | None:
    for name, value in scope.get("headers", []):
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


async def _refuse(send: Send, limit: int) -> None:
    body = json.dumps({"detail": _detail(limit)}).encode()
    headers = [
        (b"content-type", b"application/json"),
        (b"content-length", str(len(body)).encode()),
        (b"connection", b"close"),
    ]
    await send({"type": "http.response.start", "status": 413, "headers": headers})
    await send({"type": "http.response.body", "body": body})
