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

Compiling is optional in every way: an editable install (``pip install -e``)
stays pure Python, so edits to those files take effect; ``PATHFINDER_PURE=1``
builds a pure wheel; and a machine without a C compiler or Python headers
gets a pure wheel with a warning instead of a failed install.
"""

from __future__ import annotations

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

# What the build runs in a scratch copy of the package: mypyc's own setuptools entry point.
_SETUP = """\
import sys
from setuptools import setup
from mypyc.build import mypycify

modules = sys.argv[1:sys.argv.index("--")]
sys.argv = [sys.argv[0], *sys.argv[sys.argv.index("--") + 1:]]
extensions = mypycify(
    ["--config-file", "mypy.ini", *modules], opt_level="3", group_name="pathfinder"
)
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

    def _modules(self) -> list[str]:
        modules = self.config.get("compiled-modules", [])
        if not isinstance(modules, list) or not all(isinstance(m, str) for m in modules):
            raise TypeError("tool.hatch...hooks.custom.compiled-modules must be a list of paths")
        return modules

    def dependencies(self) -> list[str]:
        # pydantic for mypy's pydantic plugin: the config models' fields typed as declared.
        return [] if _pure_requested() else [*MYPYC_REQUIREMENTS, "pydantic>=2.6"]

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        self._scratch: str | None = None
        if self.target_name != "wheel" or version == "editable" or _pure_requested():
            return
        modules = self._modules()
        if not modules:
            return
        self._scratch = tempfile.mkdtemp(prefix="pathfinder-mypyc-")
        try:
            built = self._compile(Path(self._scratch), modules)
        except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
            self.app.display_warning(
                f"pathfinder: building the pure-Python wheel (compiling with mypyc failed: "
                f"{exc}); set {PURE_ENV}=1 to skip the attempt"
            )
            return
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        build_data["force_include"].update(built)
        self.app.display_info(f"pathfinder: compiled {len(modules)} modules with mypyc")

    def finalize(self, version: str, build_data: dict[str, Any], artifact_path: str) -> None:
        if getattr(self, "_scratch", None):
            shutil.rmtree(self._scratch, ignore_errors=True)

    def _compile(self, scratch: Path, modules: list[str]) -> dict[str, str]:
        """Compile ``modules`` in a copy of the package; {built file: path in the wheel}."""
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
        done = subprocess.run(
            [sys.executable, "setup.py", *modules, "--", "build_ext", "--inplace"],
            cwd=scratch,
            capture_output=True,
            text=True,
            timeout=_BUILD_TIMEOUT_S,
        )
        if done.returncode:
            tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-15:])
            raise RuntimeError(f"mypyc exited {done.returncode}:\n{tail}")
        suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
        built = {}
        for module in modules:
            stem = module.removesuffix(".py")
            path = scratch / f"{stem}{suffix}"
            if not path.is_file():
                raise RuntimeError(f"mypyc built no {path.name} for {module}")
            built[str(path)] = f"{stem}{suffix}"
        shared = scratch / f"pathfinder__mypyc{suffix}"
        if not shared.is_file():
            raise RuntimeError(f"mypyc built no {shared.name}")
        built[str(shared)] = shared.name
        return built
