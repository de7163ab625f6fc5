"""Who may drive the robot: bind address, bearer token, Host and Origin checks.

The threat is a web page in the same browser (or a stranger on the arena's
Wi-Fi) starting the motors.  Hence, as one ASGI middleware so no route can
forget it:

* on a loopback bind, requests must name a loopback ``Host`` (defeats DNS
  rebinding, where evil.example resolves to 127.0.0.1);
* state-changing requests (POST/PUT/PATCH/DELETE) and the stream must carry an
  ``Origin`` of the same host when they carry one at all (defeats cross-site
  form posts and WebSocket hijacking; scripts send no Origin);
* with a token, those requests also need ``Authorization: Bearer <token>``,
  compared in constant time; the browser's WebSocket cannot set headers, so the
  stream also accepts the subprotocol ``bearer.<token>`` (never a query
  parameter, which would end up in access logs);
* with ``protect_reads`` (non-loopback binds), GETs under ``/api`` need it too.
"""

from __future__ import annotations

import hmac
import ipaddress
import json
import re
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from starlette.types import ASGIApp, Receive, Scope, Send

from pathfinder.limits import TooLarge, read_capped

SUBPROTOCOL = "pathfinder.v1"
TOKEN_PREFIX = "bearer."
TOKEN_CHARS = re.compile(r"^[A-Za-z0-9._~-]+$")
MIN_TOKEN_LENGTH = 16
MAX_TOKEN_FILE_BYTES = 4096
"""A token is one short line; reading stops here (``--token-file /dev/zero`` once grew to
4.3 GB in 7 s)."""
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
HOW_TO_MAKE_A_TOKEN = (
    "make one with\n"
    '  python -c "import secrets; print(secrets.token_urlsafe(32))" > token.txt\n'
    "and pass --token-file token.txt"
)
_UNSAFE = frozenset({"POST", "PUT", "PATCH", "DELETE"})
AUTH_PROBE = "/api/auth"
"""Always token-checked, so a page can learn whether its token is good without side effects."""


class TokenError(ValueError):
    """The token file is unusable; the message says why and how to fix it."""


def load_token(path: Path) -> str:
    try:
        token = read_capped(path, MAX_TOKEN_FILE_BYTES).decode("utf-8").strip()
    except (OSError, UnicodeDecodeError, TooLarge) as exc:
        raise TokenError(f"{path}: cannot read the token file: {exc}") from None
    if len(token) < MIN_TOKEN_LENGTH or not TOKEN_CHARS.match(token):
        raise TokenError(
            f"{path}: a token must be one line of at least {MIN_TOKEN_LENGTH} characters "
            f"from A-Z a-z 0-9 . _ ~ - (browsers send it as a WebSocket subprotocol); "
            + HOW_TO_MAKE_A_TOKEN
        )
    return token


def is_loopback(host: str) -> bool:
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class Policy:
    token: str | None = None
    protect_reads: bool = False
    allowed_hosts: Collection[str] | None = None  # None: any Host header

    def token_ok(self, presented: str | None) -> bool:
        if self.token is None:
            return True
        return presented is not None and hmac.compare_digest(
            presented.encode(), self.token.encode()
        )


def _headers(scope: Scope) -> dict[str, str]:
    return {k.decode("latin-1"): v.decode("latin-1") for k, v in scope.get("headers", [])}


def _host_name(host: str) -> str:
    try:
        return urlsplit(f"//{host}").hostname or ""
    except ValueError:  # "Host: [" is no host name at all
        return ""


def _netloc(origin: str) -> str | None:
    try:
        return urlsplit(origin).netloc.lower()
    except ValueError:  # "Origin: http://[" names no host, so it matches none
        return None


def _bearer(headers: dict[str, str]) -> str | None:
    scheme, _, value = headers.get("authorization", "").partition(" ")
    return value.strip() if scheme.lower() == "bearer" else None


def _subprotocol_token(headers: dict[str, str]) -> str | None:
    for item in headers.get("sec-websocket-protocol", "").split(","):
        item = item.strip()
        if item.startswith(TOKEN_PREFIX):
            return item[len(TOKEN_PREFIX) :]
    return None


def _shown(header: str, limit: int = 80) -> str:
    """A header as an error shows it: never echoed at length."""
    return repr(header) if len(header) <= limit else f"{header[:limit]!r}… ({len(header)} chars)"


class SecurityMiddleware:
    def __init__(self, app: ASGIApp, policy: Policy) -> None:
        self.app = app
        self.policy = policy

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        problem = self._check(scope)
        if problem is None:
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": problem[1]})
        else:
            await _deny(send, *problem)

    def _check(self, scope: Scope) -> tuple[int, str] | None:
        headers = _headers(scope)
        host = headers.get("host", "")
        allowed = self.policy.allowed_hosts
        if allowed is not None and _host_name(host) not in allowed:
            return 403, f"Host {_shown(host)} is not allowed on a loopback-only server"
        is_ws = scope["type"] == "websocket"
        unsafe = is_ws or scope.get("method", "GET") in _UNSAFE
        origin = headers.get("origin")
        if unsafe and origin is not None and _netloc(origin) != host.lower():
            return 403, f"Origin {_shown(origin)} does not match the server's host {_shown(host)}"
        path = scope["path"]
        if unsafe or path == AUTH_PROBE or (self.policy.protect_reads and path.startswith("/api")):
            presented = _bearer(headers)
            if presented is None and is_ws:
                presented = _subprotocol_token(headers)
            if not self.policy.token_ok(presented):
                return 401, "missing or wrong token: send 'Authorization: Bearer <token>'"
        return None


async def _deny(send: Send, status: int, detail: str) -> None:
    body = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    if status == 401:
        headers.append((b"www-authenticate", b"Bearer"))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
