"""Finding and loading mazes: files on disk and the built-in mazes shipped in the package.

Built-ins are read through ``importlib.resources`` so they work from an
installed wheel as well as from a checkout.  A built-in's name is its file
stem (``8x8-loops-a``); the CiberRato XML copy of ``lab-8x8`` keeps its
extension (``lab-8x8.xml``) because the stem is taken by the text version.
"""

from __future__ import annotations

import re
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

from pathfinder.limits import MAX_MAZE_FILE_BYTES, TooLarge, read_capped
from pathfinder.maze.model import Maze, MazeError
from pathfinder.maze.text import parse_text

DEFAULT_MAZE = "8x8-loops-a"
"""The built-in maze used when a command is given none."""

GRID_SUFFIX = "-grid"
"""A lab ``NAME.xml`` has its start in the sibling ``NAME-grid.xml`` (our habit; the
challenge's own labs name theirs ``pathGrid…``: see ``grid_names``)."""


def _builtin_dir() -> Traversable:
    return resources.files("pathfinder") / "mazes"


def grid_name(lab_name: str) -> str:
    """The conventional grid file name for a lab file name: ``a.xml`` → ``a-grid.xml``."""
    stem = lab_name[: -len(".xml")] if lab_name.lower().endswith(".xml") else lab_name
    return f"{stem}{GRID_SUFFIX}.xml"


_OFFICIAL_LAB = re.compile(r"^pathFinder_?(?P<name>.*?)(?:_lab)?$")
_OFFICIAL_GRIDS = {"Default": ("pathGrid0.xml",)}  # the challenge's default lab: its grid


def grid_names(lab_name: str) -> list[str]:
    """The grid files a lab looks for beside it, in order: ours (``a-grid.xml``), then the
    challenge's own naming (``pathFinderEval1.xml`` → ``pathGridEval1.xml``,
    ``pathFinderDefault_lab.xml`` → ``pathGrid0.xml``)."""
    names = [grid_name(lab_name)]
    stem = lab_name[: -len(".xml")] if lab_name.lower().endswith(".xml") else lab_name
    official = _OFFICIAL_LAB.match(stem)
    if official and official.group("name"):
        name = official.group("name")
        for candidate in (f"pathGrid{name}.xml", *_OFFICIAL_GRIDS.get(name, ())):
            if candidate not in names:
                names.append(candidate)
    return names


def _sibling_grid(folder: Traversable, lab_name: str) -> tuple[Traversable | None, list[str]]:
    """The first grid file beside a lab that exists, and every name looked for."""
    names = grid_names(lab_name)
    for name in names:
        candidate = folder / name
        if candidate.is_file():
            return candidate, names
    return None, names


def _read(source: Traversable, label: str) -> str:
    try:
        if isinstance(source, Path):  # a user's file: capped, so /dev/zero is an error
            return read_capped(source, MAX_MAZE_FILE_BYTES).decode("utf-8")
        return source.read_text(encoding="utf-8")
    except TooLarge:
        raise MazeError(
            f"{label}: larger than the maximum maze file of {MAX_MAZE_FILE_BYTES} bytes"
        ) from None
    except UnicodeDecodeError as exc:
        raise MazeError(f"{label}: not a text file (byte {exc.start} is not UTF-8)") from None
    except FileNotFoundError:
        raise MazeError(f"{label}: no such file") from None
    except OSError as exc:
        raise MazeError(f"{label}: cannot read the file: {exc.strerror or exc}") from None


def _is_xml(file_name: str, text: str) -> bool:
    return file_name.lower().endswith(".xml") or text.lstrip("\ufeff \t\r\n").startswith("<")


def _load(
    source: Traversable,
    label: str,
    folder: Traversable,
    folder_label: str,
    grid: Path | None,
    require_target: bool,
) -> Maze:
    """Parse ``source`` in whichever format it is written in."""
    text = _read(source, label)
    name = Path(source.name).stem
    if not _is_xml(source.name, text):
        if grid is not None:
            raise MazeError(
                f"{label}: a grid file ({grid}) only goes with a CiberRato lab XML file, "
                f"and this is a text maze"
            )
        maze = parse_text(text, source=label, name=name, require_target=require_target)
        return _check_runnable(maze, label, require_target)
    if grid is not None:
        grid_text: str | None = _read(grid, str(grid))
        grid_label = str(grid)
    else:
        sibling, looked_for = _sibling_grid(folder, source.name)
        if sibling is not None:
            grid_label = f"{folder_label}{sibling.name}"
            grid_text = _read(sibling, grid_label)
        else:
            grid_text = None
            grid_label = " or ".join(f"{folder_label}{name}" for name in looked_for)
    # Imported here: the XML reader pulls in xml.sax, urllib, http and email (≈ 6 ms of
    # every ``pathfinder run``'s start-up), and most runs load a text maze.
    from pathfinder.maze.lab_xml import parse_lab

    maze = parse_lab(
        text,
        grid_text,
        source=label,
        grid_source=grid_label,
        name=name,
        require_target=require_target,
    )
    return _check_runnable(maze, label, require_target)


def _check_runnable(maze: Maze, label: str, require_target: bool) -> Maze:
    """A run needs a target the robot can find: one cell at least that is not the start."""
    if require_target and set(maze.targets) <= {maze.start}:
        raise MazeError(
            f"{label}: the target area is only the start cell {maze.start}; a run needs "
            f"a target elsewhere (mark it G)"
        )
    return maze


def load_maze(
    path: str | Path, grid: str | Path | None = None, *, require_target: bool = True
) -> Maze:
    """Load a maze file; a lab XML takes ``grid``, or else a grid file beside it
    (``grid_names``: ``NAME-grid.xml``, or the challenge's ``pathGrid…`` naming)."""
    path = Path(path)
    folder = path.parent
    shown = "" if str(folder) == "." and not str(path).startswith(".") else f"{folder}/"
    return _load(path, str(path), folder, shown, _path_or_none(grid), require_target)


def builtin_names() -> list[str]:
    """Names ``load_builtin`` accepts, sorted; see the module docstring for the naming."""
    names = []
    for entry in _builtin_dir().iterdir():
        stem = Path(entry.name).stem
        if entry.name.endswith(".txt"):
            names.append(stem)
        elif entry.name.endswith(".xml") and not stem.endswith(GRID_SUFFIX):
            names.append(entry.name)
    return sorted(names)


def load_builtin(name: str, grid: str | Path | None = None, *, require_target: bool = True) -> Maze:
    """Load a built-in maze by name (``8x8-loops-a``, ``8x8-loops-a.txt``, ``lab-8x8.xml``)."""
    file_name = _builtin_file(name)
    if file_name is None:
        raise MazeError(
            f"{name!r} is not a built-in maze; the built-in mazes are: {', '.join(builtin_names())}"
        )
    folder = _builtin_dir()
    return _load(
        folder / file_name,
        f"built-in maze {file_name}",
        folder,
        "built-in ",
        _path_or_none(grid),
        require_target,
    )


def _builtin_file(name: str) -> str | None:
    names = builtin_names()
    if name in names:
        return name if name.endswith(".xml") else f"{name}.txt"
    if name.endswith(".txt") and name[: -len(".txt")] in names:
        return name
    return None


def resolve_maze(
    spec: str | Path | None, grid: str | Path | None = None, *, require_target: bool = True
) -> Maze:
    """A maze from a command-line argument: an existing path wins over a built-in name."""
    if spec is None:
        return load_builtin(DEFAULT_MAZE, grid, require_target=require_target)
    if not str(spec).strip():
        raise MazeError("the maze name is empty; give a maze file or a built-in maze name")
    if grid is not None and not str(grid).strip():
        raise MazeError("the grid file name is empty; give a grid file or leave --grid out")
    if Path(spec).exists():
        return load_maze(spec, grid, require_target=require_target)
    if _builtin_file(str(spec)) is not None:
        return load_builtin(str(spec), grid, require_target=require_target)
    raise MazeError(
        f"{spec}: no such file, and not a built-in maze name; the built-in mazes are: "
        f"{', '.join(builtin_names())}"
    )


def resolve_grid(spec: str | Path | None, grid: str | Path | None = None) -> Traversable | None:
    """The grid file ``resolve_maze(spec, grid)`` takes the start from, or None if it takes none.

    A CiberRato server needs every start position of the grid, not only the
    first one the maze keeps, so it reads the same file again.
    """
    if grid is not None:
        return Path(grid)
    if spec is None:
        spec = DEFAULT_MAZE
    if Path(spec).exists():
        return _sibling_grid(Path(spec).parent, Path(spec).name)[0]
    if (file_name := _builtin_file(str(spec))) is not None:
        return _sibling_grid(_builtin_dir(), file_name)[0]
    return None


def _path_or_none(path: str | Path | None) -> Path | None:
    return None if path is None else Path(path)
