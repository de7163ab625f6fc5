"""The mazes the dashboard can choose from: the built-ins plus uploads.

Uploads live in memory only (they are small and a user uploads them again
after a restart); a name cannot shadow a built-in, so a recording that names
its maze always means one thing within a server's life.
"""

from __future__ import annotations

import asyncio

from pathfinder.maze.files import _check_runnable, builtin_names, load_builtin
from pathfinder.maze.lab_xml import parse_lab
from pathfinder.maze.model import Maze, MazeError
from pathfinder.maze.text import parse_text
from pathfinder.web.schemas import MazeInfo, MazeUpload

MAX_UPLOADS = 32
"""Uploaded mazes kept at once; each is at most a 64 x 64 maze, so this bounds their memory."""


class UnknownMaze(LookupError):
    pass


class LibraryFull(RuntimeError):
    """No room for another upload (HTTP 409); re-uploading an existing name replaces it."""


class MazeLibrary:
    def __init__(self) -> None:
        self._builtin = builtin_names()
        self._cache: dict[str, Maze] = {}
        self._uploads: dict[str, Maze] = {}
        # One upload is parsed at a time: a parse holds the interpreter lock for part of
        # its time, so many at once would add up on the control loop; queued uploads
        # wait on the loop at no cost.
        self.parsing = asyncio.Semaphore(1)

    def names(self) -> list[str]:
        return [*self._builtin, *sorted(self._uploads)]

    def get(self, name: str) -> Maze:
        if name in self._uploads:
            return self._uploads[name]
        if name not in self._builtin:
            raise UnknownMaze(f"unknown maze {name!r}; choose one of: {', '.join(self.names())}")
        if name not in self._cache:
            self._cache[name] = load_builtin(name)
        return self._cache[name]

    def info(self) -> list[MazeInfo]:
        out = []
        for name in self.names():
            maze = self.get(name)
            out.append(
                MazeInfo(
                    name=name,
                    width=maze.width,
                    height=maze.height,
                    builtin=name not in self._uploads,
                )
            )
        return out

    def add(self, upload: MazeUpload) -> Maze:
        """Parse an upload; raises MazeError naming the line, or ValueError for the name."""
        maze = self.parse(upload)
        self.store(upload.name, maze)
        return maze

    def check_name(self, name: str) -> None:
        """Refuse a name before the (costlier) parse: a built-in's, or one past the count."""
        if name in self._builtin:
            raise ValueError(f"{name!r} is a built-in maze; choose another name")
        if name not in self._uploads and len(self._uploads) >= MAX_UPLOADS:
            raise LibraryFull(
                f"{len(self._uploads)} mazes are uploaded, the most this server keeps; "
                f"re-upload under an existing name to replace one, or restart the server"
            )

    def store(self, name: str, maze: Maze) -> None:
        self.check_name(name)
        self._uploads[name] = maze

    def parse(self, upload: MazeUpload) -> Maze:
        """Parse an upload without touching the library, so it can run in a worker thread."""
        self.check_name(upload.name)
        label = f"uploaded maze {upload.name!r}"
        if upload.format == "text":
            if upload.grid is not None:
                raise MazeError(f"{label}: a grid file only goes with format 'xml'")
            maze = parse_text(upload.text, source=label, name=upload.name)
        else:
            maze = parse_lab(
                upload.text,
                upload.grid,
                source=label,
                grid_source=f"uploaded grid of {upload.name!r}",
                name=upload.name,
            )
        return _check_runnable(maze, label, require_target=True)

    def adopt(self, maze: Maze) -> str:
        """List a maze loaded elsewhere (``serve --maze FILE``) and return its name."""
        for name in (maze.name, f"{maze.name}.xml"):
            if name in self._builtin and self.get(name) == maze:
                self._cache[name] = maze
                return name
        name = maze.name if maze.name not in self._builtin else f"{maze.name}-file"
        self._uploads[name] = maze
        return name

    def name_of(self, maze: Maze) -> str:
        """The library name of a maze object (the current source's), or its own name."""
        for name, candidate in (*self._uploads.items(), *self._cache.items()):
            if candidate is maze:
                return name
        return maze.name
