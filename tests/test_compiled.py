"""The mypyc-compiled hot path gives the same runs as the pure-Python source, bit for bit.

A standard wheel (``pip install .``) carries compiled copies of the modules
listed in pyproject.toml (hatch_build.py); this suite builds one such wheel,
unpacks it, and runs ``pathfinder bench`` on it and on the source tree side by
side.  Where no C compiler is at hand the wheel comes out pure and the
comparison is skipped: there is nothing compiled to compare.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
# Fields that depend on the machine's speed, not on the run.
_TIMING = ("wall", "speed", "latency", "cpu")

pytestmark = pytest.mark.slow


def _modules() -> list[str]:
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    return config["tool"]["hatch"]["build"]["targets"]["wheel"]["hooks"]["custom"][
        "compiled-modules"
    ]


@pytest.fixture(scope="module")
def compiled_tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The standard wheel of this tree, unpacked: an import path with the compiled modules."""
    out = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k != "PATHFINDER_PURE"}
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(REPO)],
        check=True,
        env=env,
        capture_output=True,
    )
    (wheel,) = out.glob("pathfinder-*.whl")
    if wheel.name.endswith("-none-any.whl"):
        pytest.skip("the wheel came out pure Python (no C compiler or Python headers here)")
    tree = out / "tree"
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(tree)
    return tree


def _python(tree: Path, *args: str) -> str:
    """Run Python with ``tree`` first on the import path (outside the repo, so it wins)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, *args],
        check=True,
        capture_output=True,
        text=True,
        env=env,
        cwd=tree.parent,
    ).stdout


def test_every_listed_module_is_imported_compiled(compiled_tree: Path) -> None:
    names = [m.removesuffix(".py").replace("/", ".") for m in _modules()]
    code = (
        "import importlib, json, sys; "
        f"print(json.dumps({{n: importlib.import_module(n).__file__ for n in {names!r}}}))"
    )
    files = json.loads(_python(compiled_tree, "-c", code))
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    assert {n: f.endswith(suffix) for n, f in files.items()} == dict.fromkeys(names, True)
    pure = json.loads(_python(REPO, "-c", code))
    assert all(f.endswith(".py") for f in pure.values()), pure


def _strip(value: object) -> object:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if not any(w in k for w in _TIMING)}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


@pytest.mark.parametrize("noise", ["default", "high"])
def test_bench_runs_are_identical_compiled_and_pure(
    compiled_tree: Path, tmp_path: Path, noise: str
) -> None:
    reports = {}
    for label, tree in (("compiled", compiled_tree), ("pure", REPO)):
        out = tmp_path / f"{label}.json"
        _python(
            tree,
            "-m",
            "pathfinder",
            "bench",
            "--seeds",
            "2",
            "--jobs",
            "2",
            "--noise",
            noise,
            "--strategy",
            "proven,paper",
            "--out",
            str(out),
        )
        reports[label] = {
            (r["maze"], r["seed"], r["strategy"]): _strip(r) for r in json.loads(out.read_text())
        }
    assert reports["compiled"].keys() == reports["pure"].keys()
    differing = [k for k in reports["pure"] if reports["compiled"][k] != reports["pure"][k]]
    assert not differing, differing
    assert len(reports["pure"]) >= 20  # every built-in maze, both seeds, both strategies
