"""The package layout's import rules, read from the source (every import, function-local too).

The agent (``pathfinder/agent``) is the robot's brain: it does no I/O and
must run unchanged wherever its perceptions come from, so it imports nothing
from the runtime, the simulators, the transports, the dashboard or the commands.
And no two parts of the package may need each other: the subpackage graph,
and below it the module graph, has no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent / "pathfinder"
AGENT_MAY_NOT_IMPORT = ("runtime", "sim", "link", "ciberrato", "web", "commands")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, int]]:
    """Every pathfinder module ``path`` imports, with the line: top-level or not."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = (
        _module_name(path) if path.name == "__init__.py" else _module_name(path).rpartition(".")[0]
    )
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            found.append((base, node.lineno))
            # ``from pathfinder.x import y`` may name a submodule y
            found += [(f"{base}.{alias.name}", node.lineno) for alias in node.names]
    return [(name, line) for name, line in found if name.split(".")[0] == "pathfinder"]


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}
IMPORTS = {
    name: [(m, line) for m, line in _imports(path) if m in MODULES]
    for name, path in MODULES.items()
}


def _part(module: str) -> str:
    """The subpackage a module belongs to; a top-level module is a part of its own."""
    return module.split(".")[1] if module.count(".") else module


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_scan_sees_the_package():
    assert "pathfinder.agent.step" in MODULES and "pathfinder.runtime.run_session" in MODULES
    assert any(m == "pathfinder.agent.step" for m, _ in IMPORTS["pathfinder.runtime.run_session"])
    # a function-local import is seen too (SimSource.connect imports the simulator lazily)
    assert any(m == "pathfinder.sim.connection" for m, _ in IMPORTS["pathfinder.runtime.source"])


def test_the_agent_imports_nothing_above_it():
    bad = [
        f"{MODULES[name].relative_to(ROOT.parent)}:{line} imports {imported}"
        for name, imports in IMPORTS.items()
        if name.startswith("pathfinder.agent")
        for imported, line in imports
        if _part(imported) in AGENT_MAY_NOT_IMPORT
    ]
    assert not bad, (
        "the agent must not depend on " + ", ".join(AGENT_MAY_NOT_IMPORT) + ":\n" + "\n".join(bad)
    )


# The table of docs/agent.md: which subpackages each may import (top-level modules are free).
MAY_IMPORT = {
    "agent": {"maze"},
    "maze": set(),
    "sim": {"maze"},
    "link": {"maze", "sim"},
    "ciberrato": {"maze"},
    "telemetry": set(),
    "recording": {"telemetry"},
    "runtime": {"agent", "maze", "sim", "link", "ciberrato", "telemetry"},
    "web": {"agent", "maze", "sim", "link", "ciberrato", "telemetry", "runtime", "recording"},
    "report": set(),
    "tuning": {"runtime"},
}


def test_each_subpackage_imports_only_what_the_layout_table_allows():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    # every subpackage has a row (``commands`` may import everything)
    assert set(MAY_IMPORT) == packages - {"commands"}, "add the new folder to the layout table"
    bad = [
        f"{MODULES[name].relative_to(ROOT.parent)}:{line} imports {imported}"
        for name, imports in IMPORTS.items()
        if _part(name) in MAY_IMPORT
        for imported, line in imports
        if _part(imported) in packages
        and _part(imported) != _part(name)
        and _part(imported) not in MAY_IMPORT[_part(name)]
    ]
    assert not bad, "imports the layout (docs/agent.md) does not allow:\n" + "\n".join(bad)


def test_no_import_cycle_between_subpackages():
    graph: dict[str, set[str]] = {}
    for name, imports in IMPORTS.items():
        for imported, _line in imports:
            if _part(imported) != _part(name):
                graph.setdefault(_part(name), set()).add(_part(imported))
    cycle = _cycle(graph)
    assert cycle is None, "subpackages import each other: " + " → ".join(cycle or [])


def test_no_import_cycle_between_modules():
    graph = {name: {m for m, _ in imports if m != name} for name, imports in IMPORTS.items()}
    cycle = _cycle(graph)
    assert cycle is None, "modules import each other: " + " → ".join(cycle or [])


@pytest.mark.parametrize(
    "graph, cycle", [({"a": {"b"}, "b": {"a"}}, ["a", "b", "a"]), ({"a": {"b"}}, None)]
)
def test_the_cycle_finder_finds_cycles(graph, cycle):
    assert _cycle(graph) == cycle


# -- path purposes are PathPurpose members, never strings ------------------------------------

_PURPOSE_NAMES = {"path_purpose", "purpose", "purposes"}


def _strings(node: ast.AST) -> bool:
    """A string literal, or a tuple/list/set of them (the right side of an ``in``)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str)
    return isinstance(node, ast.Tuple | ast.List | ast.Set) and any(map(_strings, node.elts))


def _named_purpose(node: ast.AST) -> bool:
    name = node.attr if isinstance(node, ast.Attribute) else getattr(node, "id", None)
    return name in _PURPOSE_NAMES


def _purpose_strings(source: str) -> list[int]:
    """Lines that compare a path purpose with a string, or hand ``set_path`` one."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(map(_named_purpose, sides)) and any(map(_strings, sides)):
                lines.append(node.lineno)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "set_path":
            purpose = node.args[1:2] + [k.value for k in node.keywords if k.arg == "purpose"]
            if any(map(_strings, purpose)):
                lines.append(node.lineno)
    return lines


def test_no_path_purpose_is_a_string():
    tests = Path(__file__).parent
    bad = [
        f"{path.relative_to(ROOT.parent)}:{line}"
        for path in sorted([*ROOT.rglob("*.py"), *tests.glob("*.py")])
        for line in _purpose_strings(path.read_text(encoding="utf-8"))
    ]
    assert not bad, "compares a path purpose with a string (use PathPurpose):\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "source, lines",
    [
        ('if ctx.path_purpose == "home":\n    pass', [1]),
        ('ok = purpose in ("home", "to target")', [1]),
        ('ctx.set_path([], "")', [1]),
        ("ctx.set_path([], PathPurpose.NONE)\nok = ctx.path_purpose is PathPurpose.HOME", []),
    ],
)
def test_the_purpose_check_finds_string_purposes(source, lines):
    assert _purpose_strings(source) == lines
