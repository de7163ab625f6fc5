"""What every route needs, held once on ``app.state`` (no module-level globals)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from starlette.requests import HTTPConnection

from pathfinder.recording.writer import Recorder
from pathfinder.runtime.controller import Controller, RunState
from pathfinder.runtime.source import SimSource
from pathfinder.web.mazes import MazeLibrary
from pathfinder.web.settings import WebConfig
from pathfinder.web.stream import PROTOCOL_VERSION, StreamServer


@dataclass
class WebContext:
    controller: Controller
    library: MazeLibrary
    recorder: Recorder
    stream: StreamServer
    runs_dir: Path
    config: WebConfig
    token_required: bool = False

    @property
    def sim(self) -> SimSource | None:
        source = self.controller.source
        return source if isinstance(source, SimSource) else None

    @property
    def editable(self) -> bool:
        """The source may be swapped: nothing is running and no run is held."""
        c = self.controller
        return c.session is None and c.state not in (RunState.RUNNING, RunState.PAUSED)

    def recording_header(self) -> dict[str, Any]:
        return self.controller.source.recording_header()

    def hello(self) -> dict[str, Any]:
        return {
            "type": "hello",
            "protocol": PROTOCOL_VERSION,
            "snapshot": self.controller.snapshot(),
            "cell_m": self.controller.source.arena.geometry.cell_m,
            "truth_available": self.sim is not None,
            "recording": self.recorder.current_id,
            "recording_error": self.recorder.error,
        }


def context(conn: HTTPConnection) -> WebContext:
    ctx: WebContext = conn.app.state.ctx
    return ctx
