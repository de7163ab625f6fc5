"""The package layout's import rules, read from the source (every import, function-local too).

The agent (``pathfinder/agent``) is the robot's brain: it does no I/O and
must run unchanged wherever its perceptions come from, so it imports nothing
from the runtime, the simulators, the transports, the dashboard or the commands.
And no two parts of the package may need each other: the subpackage graph,
and below it the module graph, has no cycle.  The rules are README's layout
table (checked against it here).  Each robot's facts live in its module of
``pathfinder/robots``, and a run's outcome and source kind are compared as enum
members, never as spelt-out strings.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from enum import StrEnum
from pathlib import Path

import pytest

from pathfinder.results import Outcome, SourceKind

ROOT = Path(__file__).parent.parent / "pathfinder"
AGENT_MAY_NOT_IMPORT = (
    "runtime",
    "sim",
    "link",
    "ciberrato",
    "robots",
    "web",
    "commands",
    "testing",
)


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


# README's layout table: which subpackages each may import (top-level modules are free).
MAY_IMPORT = {
    "robots": set(),
    "agent": {"maze"},
    "maze": {"robots"},
    "sim": {"maze", "robots"},
    "link": {"maze", "sim", "robots"},
    "ciberrato": {"maze", "robots"},
    "telemetry": set(),
    "recording": {"telemetry"},
    "runtime": {"agent", "maze", "sim", "link", "ciberrato", "robots", "telemetry"},
    "web": {
        *("agent", "maze", "sim", "link", "ciberrato", "robots"),
        *("telemetry", "runtime", "recording"),
    },
    "report": set(),
    "tuning": {"runtime"},
}
MAY_IMPORT_ANYTHING = {"commands", "testing"}  # the CLI verbs; the test doubles and harnesses


def test_each_subpackage_imports_only_what_the_layout_table_allows():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    # every subpackage has a row (``commands`` and ``testing`` may import everything)
    assert set(MAY_IMPORT) == packages - MAY_IMPORT_ANYTHING, "add the new folder to the table"
    bad = [
        f"{MODULES[name].relative_to(ROOT.parent)}:{line} imports {imported}"
        for name, imports in IMPORTS.items()
        if _part(name) in MAY_IMPORT
        for imported, line in imports
        if _part(imported) in packages
        and _part(imported) != _part(name)
        and _part(imported) not in MAY_IMPORT[_part(name)]
    ]
    assert not bad, "imports the layout (README.md) does not allow:\n" + "\n".join(bad)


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


# -- one owner per robot fact -----------------------------------------------------------

ROBOT_MODULES = {name for name in MODULES if name.startswith("pathfinder.robots.")}
ROBOT_PREFIXES = ("CIBERRATO_", "MR32_")  # how a robot's facts were once spelt elsewhere


def _constants(tree: ast.Module) -> dict[str, int]:
    """Module- and class-level constant names (UPPER_CASE, no call in the value) → line."""
    found: dict[str, int] = {}
    bodies = [tree.body] + [n.body for n in tree.body if isinstance(n, ast.ClassDef)]
    for body in bodies:
        for node in body:
            if isinstance(node, ast.Assign):
                targets, value = node.targets, node.value
            elif isinstance(node, ast.AnnAssign) and node.value is not None:
                targets, value = [node.target], node.value
            else:
                continue
            if any(isinstance(n, ast.Call) for n in ast.walk(value)):
                continue  # a derived object (ROBOT = Robot(...)), not a fact
            for target in targets:
                if isinstance(target, ast.Name) and target.id.lstrip("_").isupper():
                    found[target.id] = node.lineno
    return found


def _parse(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), str(path))


def _problems(check: Callable[[ast.Module, str], list[str]], *, outside: set[str]) -> list[str]:
    """What ``check`` finds in every module of the package but those ``outside``."""
    return [
        problem
        for name, path in MODULES.items()
        if name not in outside
        for problem in check(_parse(path), str(path.relative_to(ROOT.parent)))
    ]


ROBOT_FACTS = {
    name: module for module in sorted(ROBOT_MODULES) for name in _constants(_parse(MODULES[module]))
}


def _misplaced_facts(tree: ast.Module, where: str) -> list[str]:
    return [
        f"{where}:{line} defines {name}"
        + (f", a fact of {ROBOT_FACTS[name]}" if name in ROBOT_FACTS else ", a robot's fact")
        for name, line in _constants(tree).items()
        if name in ROBOT_FACTS or name.startswith(ROBOT_PREFIXES)
    ]


def test_the_robot_modules_hold_the_robots_facts():
    assert {"UNITS_PER_CELL", "MOTOR_LIMIT", "CYCLE_MS", "IR_CONE_DEG"} <= set(ROBOT_FACTS)
    assert "ADC_VALUES" in ROBOT_FACTS  # the MR32's


def test_a_robot_fact_is_defined_only_in_its_robots_module():
    bad = _problems(_misplaced_facts, outside=ROBOT_MODULES)
    assert not bad, "robot facts belong in pathfinder/robots/<robot>.py:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "source, flagged",
    [
        ("UNITS_PER_CELL = 2.0", True),
        ("class Lab:\n    MOTOR_LIMIT = 0.15", True),
        ("CIBERRATO_CYCLE_MS: int = 50", True),
        ("from pathfinder.robots.ciberrato import UNITS_PER_CELL", False),
        ("IR_APERTURE = math.radians(IR_CONE_DEG)", False),
    ],
)
def test_the_fact_check_finds_a_copied_fact(source, flagged):
    assert bool(_misplaced_facts(ast.parse(source), "x.py")) is flagged


# -- typed results: compared as enum members, never as spelt-out strings ------------------

# One line per enum whose words must not be compared as strings; the path purpose of the
# planner joins with one more line (``"path purpose": Purpose``).
TYPED_WORDS: dict[str, type[StrEnum]] = {
    "outcome": Outcome,
    "source kind": SourceKind,
}
WORDS = {member.value: what for what, enum in TYPED_WORDS.items() for member in enum}
_COMPARISONS = (ast.Eq, ast.NotEq, ast.In, ast.NotIn, ast.Is, ast.IsNot)


def _string_comparisons(tree: ast.Module, where: str) -> list[str]:
    bad = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare) or not any(
            isinstance(op, _COMPARISONS) for op in node.ops
        ):
            continue
        for side in [node.left, *node.comparators]:
            strings = [side] if isinstance(side, ast.Constant) else []
            if isinstance(side, ast.Tuple | ast.List | ast.Set):
                strings = [e for e in side.elts if isinstance(e, ast.Constant)]
            for s in strings:
                if isinstance(s.value, str) and s.value in WORDS:
                    bad.append(f"{where}:{node.lineno} compares the {WORDS[s.value]} {s.value!r}")
    return bad


def test_outcome_and_source_kind_are_never_compared_as_strings():
    bad = _problems(_string_comparisons, outside={"pathfinder.results"})
    assert not bad, "compare enum members (pathfinder/results.py):\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "source, flagged",
    [
        ('summary["outcome"] == "home"', True),
        ('kind in ("sim", "serial")', True),
        ('"ciberrato" != source.kind', True),
        ("summary['outcome'] == Outcome.HOME", False),
        ('level == "warning"', False),
    ],
)
def test_the_comparison_check_finds_a_spelt_out_word(source, flagged):
    assert bool(_string_comparisons(ast.parse(source), "x.py")) is flagged


# -- one plan of the house: README's layout table ----------------------------------------

README = ROOT.parent / "README.md"


def _layout_rows() -> list[tuple[str, str, str]]:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Layout\n", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`"):
            rows.append((cells[0], cells[1], cells[2]))
    return rows


def test_the_readme_layout_names_every_folder_and_top_level_module():
    rows = _layout_rows()
    wheres = " ".join(where for where, _, _ in rows)
    folders = {p.name for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith("__")}
    missing = [f"pathfinder/{f}/" for f in sorted(folders) if f"`pathfinder/{f}/`" not in wheres]
    top = next(what for where, what, _ in rows if where.startswith("`pathfinder/` (top-level"))
    modules = {p.stem for p in ROOT.glob("*.py") if p.stem != "__init__"}
    missing += [f"{m}.py" for m in sorted(modules) if f"`{m}`" not in top]
    assert not missing, "README.md's layout table does not name: " + ", ".join(missing)


def test_the_readme_layout_table_is_the_import_rules_checked_here():
    table: dict[str, set[str]] = {}
    packages = set(MAY_IMPORT) | MAY_IMPORT_ANYTHING
    for where, _what, may in _layout_rows():
        first = where.split("`")[1]
        if not first.startswith("pathfinder/") or first.count("/") != 2:
            continue  # top-level modules, a sub-subpackage, a folder outside the package
        part = first.split("/")[1]
        if part not in packages:
            continue  # data (pathfinder/mazes/)
        if may == "everything":
            continue
        table[part] = {n.rstrip("/") for n in may.split("`")[1::2] if n.endswith("/")}
    assert table == MAY_IMPORT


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
