"""The compiled wheel gives the same runs as the pure-Python source, bit for bit.

A standard wheel (``pip install .``) carries compiled copies of the modules
listed in pyproject.toml (hatch_build.py), and the C module
``pathfinder.sim._normals`` that draws numpy's ``Generator(PCG64(seed))`` stream
without numpy.  This suite builds one such wheel, unpacks it, checks that C
stream against numpy itself, and runs ``pathfinder bench`` and ``pathfinder run``
on the wheel and on the source tree (which draws from numpy) side by side.
Where no C compiler is at hand the wheel comes out pure and the comparison is
skipped: there is nothing compiled to compare.  With one at hand a pure wheel fails:
mypyc refused a module, and hatch_build.py fell back to pure Python.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from collections import Counter
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from pathfinder.limits import SEED_MAX
from pathfinder.sim.world import pcg64_state

REPO = Path(__file__).resolve().parent.parent
# Fields that depend on the machine's speed, not on the run.
_TIMING = ("wall", "speed", "latency", "cpu")

pytestmark = pytest.mark.slow


def _hook_list(key: str) -> list[str]:
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    return config["tool"]["hatch"]["build"]["targets"]["wheel"]["hooks"]["custom"][key]


def _modules() -> list[str]:
    return _hook_list("compiled-modules")


def _module_name(path: str) -> str:
    return path.removesuffix(".py").removesuffix(".c").replace("/", ".")


@pytest.fixture(scope="module")
def compiled_tree(compiled_wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The standard wheel of this tree, unpacked: an import path with the compiled modules.

    conftest.py starts building it (tests/wheel_build.py) as soon as this module is
    collected and runs this module last, so the build overlaps the rest of the suite.
    """
    if compiled_wheel.name.endswith("-none-any.whl"):
        if _can_compile():
            # hatch_build.py falls back to a pure wheel when mypyc refuses a module (a type
            # error mypy finds): a compiler is here, so that fallback is a defect, not a
            # machine without one (a None-typed attribute once slipped through as a skip)
            pytest.fail(
                "the wheel came out pure Python with a C compiler and Python headers here: "
                "`pip wheel -v --no-deps .` shows why mypyc refused to compile"
            )
        pytest.skip("the wheel came out pure Python (no C compiler or Python headers here)")
    tree = tmp_path_factory.mktemp("wheel") / "tree"
    with zipfile.ZipFile(compiled_wheel) as zf:
        zf.extractall(tree)
    return tree


def _can_compile() -> bool:
    """A C compiler and Python's headers: what hatch_build.py needs to compile (its checks)."""
    headers = Path(sysconfig.get_paths()["include"], "Python.h").is_file()
    compiler = (os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc").split()[0]
    return headers and shutil.which(compiler) is not None


def _process(tree: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Run Python with ``tree`` first on the import path (outside the repo, so it wins)."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, *args],
        check=check,
        capture_output=True,
        text=True,
        env=env,
        cwd=tree.parent,
    )


def _python(tree: Path, *args: str) -> str:
    return _process(tree, *args).stdout


def test_every_listed_module_is_imported_compiled(compiled_tree: Path) -> None:
    names = [_module_name(m) for m in _modules()]
    c_names = [_module_name(c) for c in _hook_list("c-extensions")]
    assert "pathfinder.sim._normals" in c_names
    code = (
        "import importlib, json, sys; "
        f"print(json.dumps({{n: importlib.import_module(n).__file__ for n in {names!r}}}))"
    )
    c_code = (
        "import importlib.util, json; "
        f"print(json.dumps({{n: bool(importlib.util.find_spec(n)) for n in {c_names!r}}}))"
    )
    files = json.loads(_python(compiled_tree, "-c", code))
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    assert {n: f.endswith(suffix) for n, f in files.items()} == dict.fromkeys(names, True)
    assert json.loads(_python(compiled_tree, "-c", c_code)) == dict.fromkeys(c_names, True)
    pure = json.loads(_python(REPO, "-c", code))
    assert all(f.endswith(".py") for f in pure.values()), pure
    assert json.loads(_python(REPO, "-c", c_code)) == dict.fromkeys(c_names, False)


# -- the C normal stream against numpy ---------------------------------------------------

_BLOCK = 4096  # what the world draws at a time (world.py); the stream must not depend on it
_M64 = 2**64 - 1
_PCG_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341
_ZIGGURAT_R = 3.6541528853610087963519472518  # numpy's edge of the base strip: the tail
# Seeds 0 and SEED_MAX (the CLI's range), one past 32 bits, and one of several words.
_STREAM_SEEDS = [0, 1, SEED_MAX, 2**32, 2**130 + 12345]


@pytest.fixture(scope="module")
def c_normals(compiled_tree: Path) -> ModuleType:
    """The wheel's ``pathfinder.sim._normals``, loaded into this process from its file."""
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    path = compiled_tree / "pathfinder" / "sim" / f"_normals{suffix}"
    loader = importlib.machinery.ExtensionFileLoader("pathfinder.sim._normals", str(path))
    spec = importlib.util.spec_from_loader(loader.name, loader)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _c_generator(c_normals: ModuleType, seed: int) -> object:
    state, inc = pcg64_state(seed)
    return c_normals.PCG64Generator(state >> 64, state & _M64, inc >> 64, inc & _M64)


@pytest.mark.parametrize("seed", _STREAM_SEEDS)
def test_c_normals_are_numpys_for_a_million_draws(c_normals: ModuleType, seed: int) -> None:
    ours = _c_generator(c_normals, seed)
    rng = np.random.Generator(np.random.PCG64(seed))
    for block in range(10**6 // _BLOCK + 1):
        expected = rng.standard_normal(_BLOCK).tolist()
        got = ours.standard_normal_block(_BLOCK)
        assert got == expected, f"seed {seed}: block {block} differs"


def _numpy_draws(seed: int, n: int) -> tuple[list[float], list[int]]:
    """n of numpy's normals, each with the count of 64-bit PCG64 outputs it consumed.

    The count comes from the bit generator's state before and after each draw
    (LCG steps between them), so it shows which way numpy's ziggurat went
    without relying on anything of ours.
    """
    bits = np.random.PCG64(seed)
    rng = np.random.Generator(bits)
    state = bits.state["state"]
    inc, before = state["inc"], state["state"]
    values, used = [], []
    for _ in range(n):
        values.append(rng.standard_normal())
        after = bits.state["state"]["state"]
        steps, s = 0, before
        while s != after:
            s = (s * _PCG_MULTIPLIER + inc) % 2**128
            steps += 1
        used.append(steps)
        before = after
    return values, used


def _ziggurat_paths(seed: int, values: list[float], used: list[int]) -> Counter[str]:
    """Which of the ziggurat's paths numpy's draws took, read off its raw 64-bit outputs.

    An attempt whose output's low byte (the strip index) is 0 and that is not
    accepted at once goes to the tail, which takes two uniforms a try and then
    returns; any other strip's miss takes one uniform for its wedge, and a
    rejected wedge starts again with a fresh output.
    """
    raw = np.random.PCG64(seed).random_raw(sum(used)).tolist()
    paths: Counter[str] = Counter()
    start = 0
    for value, count in zip(values, used, strict=True):
        at, left = start, count
        while left > 1 and raw[at] & 0xFF:
            if left == 2:
                paths["wedge accepted"] += 1
                left = 0
            else:
                paths["wedge rejected"] += 1
                at, left = at + 2, left - 2
        if left == 1:
            paths["rectangle"] += 1
        elif left > 1:
            assert left % 2 == 1 and abs(value) > _ZIGGURAT_R, (value, left)
            paths["tail, first try" if left == 3 else "tail, retried"] += 1
        else:
            assert abs(value) <= _ZIGGURAT_R, value
        start += count
    return paths


def test_c_normals_follow_numpy_down_the_ziggurats_rare_paths(c_normals: ModuleType) -> None:
    seed, n = 1, 400_000
    values, used = _numpy_draws(seed, n)
    paths = _ziggurat_paths(seed, values, used)
    assert paths.keys() == {
        "rectangle",
        "wedge accepted",
        "wedge rejected",
        "tail, first try",
        "tail, retried",
    }, paths
    assert sum(v for k, v in paths.items() if k != "wedge rejected") == n
    ours = _c_generator(c_normals, seed)
    got = [x for _ in range(n // _BLOCK + 1) for x in ours.standard_normal_block(_BLOCK)]
    assert got[:n] == values


@pytest.mark.parametrize("seed", _STREAM_SEEDS)
def test_c_integers_are_numpys_and_leave_the_stream_where_numpy_does(
    c_normals: ModuleType, seed: int
) -> None:
    """The boot id's draw, and the bounded draws around it, interleaved with normals.

    ``integers`` takes 32-bit halves of a 64-bit output, keeping the second half
    for the next 32-bit draw (normals never use it); a range just over 2**31
    rejects about half its draws; 2**32 takes a half as it is; a range of one
    draws nothing.
    """
    ours = _c_generator(c_normals, seed)
    rng = np.random.Generator(np.random.PCG64(seed))
    ranges = [(1, 2**32)] + [(0, 2**31 + 1)] * 50 + [(0, 2**32), (5, 6), (-3, 10), (1, 2**32)]
    for low, high in ranges:
        assert ours.standard_normal_block(7) == rng.standard_normal(7).tolist()
        drawn = ours.integers(low, high)
        assert type(drawn) is int
        assert drawn == rng.integers(low, high), (low, high)
        assert ours.integers(low, high) == rng.integers(low, high), (low, high)
    assert ours.standard_normal_block(_BLOCK) == rng.standard_normal(_BLOCK).tolist()


def test_the_c_generator_refuses_what_it_cannot_draw(c_normals: ModuleType) -> None:
    ours = _c_generator(c_normals, 1)
    with pytest.raises(ValueError, match="low < high"):
        ours.integers(5, 5)
    with pytest.raises(ValueError, match="2\\*\\*32"):
        ours.integers(0, 2**32 + 1)
    with pytest.raises(ValueError, match="n must be >= 0"):
        ours.standard_normal_block(-1)
    with pytest.raises(ValueError, match="state_low"):
        c_normals.PCG64Generator(0, -1, 0, 1)
    with pytest.raises(ValueError, match="inc_high"):
        c_normals.PCG64Generator(0, 0, 2**64, 1)
    with pytest.raises(TypeError, match="inc_low must be an int"):
        c_normals.PCG64Generator(0, 0, 0, 1.0)
    with pytest.raises(ValueError, match="odd"):
        c_normals.PCG64Generator(0, 0, 0, 2)


_ROBOT_DRAWS = """\
import json, sys
from pathfinder.config import SimConfig
from pathfinder.maze.files import load_builtin
from pathfinder.sim.robot import SimRobot

out = {}
for seed in json.loads(sys.argv[1]):
    robot = SimRobot(load_builtin("8x8-loops-a"), SimConfig(), seed)
    normals = robot.world.normals.take(3 * 4096)
    out[seed] = [type(robot.world.rng).__name__, robot.boot_id, normals]
print(json.dumps(out))
"""


def test_a_compiled_robot_draws_the_same_boot_id_and_noise(compiled_tree: Path) -> None:
    seeds = json.dumps(_STREAM_SEEDS)
    compiled = json.loads(_python(compiled_tree, "-c", _ROBOT_DRAWS, seeds))
    pure = json.loads(_python(REPO, "-c", _ROBOT_DRAWS, seeds))
    assert {s: v[0] for s, v in compiled.items()} == dict.fromkeys(compiled, "PCG64Generator")
    assert {s: v[0] for s, v in pure.items()} == dict.fromkeys(pure, "NumpySource")
    assert {s: v[1:] for s, v in compiled.items()} == {s: v[1:] for s, v in pure.items()}


@pytest.mark.parametrize("seed", [0, SEED_MAX])
def test_a_compiled_run_imports_no_numpy_and_ends_as_the_pure_run(
    compiled_tree: Path, seed: int
) -> None:
    """numpy's import is ≈ 45 ms of a process; only the fallback pays it."""
    summaries, numpy_imported = {}, {}
    for label, tree in (("compiled", compiled_tree), ("pure", REPO)):
        done = _process(
            tree, "-X", "importtime", "-m", "pathfinder", "run", "--seed", str(seed), "--json",
            check=False,
        )  # fmt: skip
        assert done.returncode in (0, 1), done.stderr[-2000:]  # 1: not home, still a run
        summaries[label] = _strip(json.loads(done.stdout.strip().splitlines()[-1]))
        imported = {line.rsplit("|", 1)[-1].strip() for line in done.stderr.splitlines()}
        numpy_imported[label] = "numpy" in imported
    assert numpy_imported == {"compiled": False, "pure": True}
    assert summaries["compiled"] == summaries["pure"]


def _strip(value: object) -> object:
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if not any(w in k for w in _TIMING)}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


@pytest.mark.parametrize(("noise", "seeds"), [("default", 2), ("high", 1)])
def test_bench_runs_are_identical_compiled_and_pure(
    compiled_tree: Path, tmp_path: Path, noise: str, seeds: int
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
            str(seeds),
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
    assert len(reports["pure"]) >= 10 * seeds  # every built-in maze and seed, both strategies
