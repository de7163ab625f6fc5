"""Wheel build hook: compile the control cycle's numeric modules with mypyc, when it can.

A headless run spends most of its time in a few pure-numeric modules (the
simulator's physics and ray casts, the sensor filter, the localiser, the map,
the survey and the motion laws).  mypyc compiles those same ``.py`` files into
C extensions that Python imports in their place; the ``.py`` files stay in the
wheel and remain the source of truth.  The compiled code does the same IEEE
double operations in the same order, and ``-ffp-contract=off`` stops the C
compiler fusing a multiply and an add into one rounding (its default on CPUs
with FMA), so a run gives the same result, bit for bit, compiled or not.  One
construct differs: mypyc turns ``sum(<generator>)`` into a plain loop of
additions, where CPython 3.12+ sums floats with compensated rounding, so float
sums in these modules stay ``sum(map(...))`` or ``sum(a_list)``.

The same build compiles the hand-written C extensions pyproject.toml lists
(``c-extensions``): ``pathfinder/sim/_normals.c`` draws numpy's
``Generator(PCG64(seed))`` normals bit for bit, so a compiled ``pathfinder run``
need not import numpy (world.py falls back to numpy where it is not built).
They get the same ``-ffp-contract=off``.

Compiling is optional in every way: an editable install (``pip install -e``)
stays pure Python, so edits to those files take effect; ``PATHFINDER_PURE=1``
builds a pure wheel; and a machine without a C compiler or Python headers
gets a pure wheel with a warning instead of a failed install.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

PURE_ENV = "PATHFINDER_PURE"
# The mypy (mypyc) release the compiled modules were checked against (identical results,
# tests/test_compiled.py); a new release is a new check.
MYPYC_REQUIREMENTS = ["mypy==2.4.1", "setuptools>=65"]
_BUILD_TIMEOUT_S = 600

# What the build runs in a scratch copy of the package: mypyc's own setuptools entry point,
# plus one setuptools Extension per C file (pathfinder/sim/_normals.c -> pathfinder.sim._normals).
_SETUP = """\
import json
from setuptools import Extension, setup

todo = json.loads(open("build.json").read())
extensions = []
if todo["modules"]:
    from mypyc.build import mypycify

    extensions += mypycify(
        ["--config-file", "mypy.ini", *todo["modules"]], opt_level="3", group_name="pathfinder"
    )
for source in todo["c_extensions"]:
    name = source.removesuffix(".c").replace("/", ".")
    extensions.append(Extension(name, [source], libraries=["m"]))
for ext in extensions:
    ext.extra_compile_args = [*ext.extra_compile_args, "-ffp-contract=off"]
setup(name="pathfinder-compiled", py_modules=[], packages=[], ext_modules=extensions)
"""

# Imports outside the compiled modules are checked silently (they are plain Python to
# mypyc); numpy need not be in the build environment.
_MYPY_INI = """\
[mypy]
plugins = pydantic.mypy
follow_imports = silent
ignore_missing_imports = True
"""


def _pure_requested() -> bool:
    return os.environ.get(PURE_ENV, "").strip() not in ("", "0")


class CompiledHotPathHook(BuildHookInterface):
    """Adds the compiled modules to a standard wheel, or leaves it pure."""

    PLUGIN_NAME = "custom"

    def _paths(self, key: str, suffix: str) -> list[str]:
        paths = self.config.get(key, [])
        if not isinstance(paths, list) or not all(
            isinstance(p, str) and p.endswith(suffix) for p in paths
        ):
            raise TypeError(f"tool.hatch...hooks.custom.{key} must be a list of {suffix} paths")
        return paths

    def dependencies(self) -> list[str]:
        # pydantic for mypy's pydantic plugin: the config models' fields typed as declared.
        return [] if _pure_requested() else [*MYPYC_REQUIREMENTS, "pydantic>=2.6"]

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        self._scratch: str | None = None
        if self.target_name != "wheel" or version == "editable" or _pure_requested():
            return
        modules = self._paths("compiled-modules", ".py")
        c_sources = self._paths("c-extensions", ".c")
        if not modules and not c_sources:
            return
        self._scratch = tempfile.mkdtemp(prefix="pathfinder-mypyc-")
        try:
            built = self._compile(Path(self._scratch), modules, c_sources)
        except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
            self.app.display_warning(
                f"pathfinder: building the pure-Python wheel (compiling failed: "
                f"{exc}); set {PURE_ENV}=1 to skip the attempt"
            )
            return
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        build_data["force_include"].update(built)
        self.app.display_info(
            f"pathfinder: compiled {len(modules)} modules with mypyc and "
            f"{len(c_sources)} C extensions"
        )

    def finalize(self, version: str, build_data: dict[str, Any], artifact_path: str) -> None:
        if getattr(self, "_scratch", None):
            shutil.rmtree(self._scratch, ignore_errors=True)

    def _compile(self, scratch: Path, modules: list[str], c_sources: list[str]) -> dict[str, str]:
        """Compile ``modules`` and ``c_sources`` in a copy of the package.

        Returns {built file: its path in the wheel}.
        """
        if not Path(sysconfig.get_paths()["include"], "Python.h").is_file():
            raise RuntimeError("no Python headers (Python.h): install python3-dev")
        compiler = (os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc").split()[0]
        if shutil.which(compiler) is None:
            raise RuntimeError(f"no C compiler ({compiler}): install gcc")
        shutil.copytree(
            Path(self.root, "pathfinder"),
            scratch / "pathfinder",
            ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyd"),
        )
        (scratch / "setup.py").write_text(_SETUP)
        (scratch / "mypy.ini").write_text(_MYPY_INI)
        (scratch / "build.json").write_text(
            json.dumps({"modules": modules, "c_extensions": c_sources})
        )
        done = subprocess.run(
            [sys.executable, "setup.py", "build_ext", "--inplace"],
            cwd=scratch,
            capture_output=True,
            text=True,
            timeout=_BUILD_TIMEOUT_S,
        )
        if done.returncode:
            tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-15:])
            raise RuntimeError(f"the build exited {done.returncode}:\n{tail}")
        suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
        built = {}
        for source in [*modules, *c_sources]:
            stem = source.removesuffix(".py").removesuffix(".c")
            path = scratch / f"{stem}{suffix}"
            if not path.is_file():
                raise RuntimeError(f"the build made no {path.name} for {source}")
            built[str(path)] = f"{stem}{suffix}"
        if modules:
            shared = scratch / f"pathfinder__mypyc{suffix}"
            if not shared.is_file():
                raise RuntimeError(f"mypyc built no {shared.name}")
            built[str(shared)] = shared.name
        return built
