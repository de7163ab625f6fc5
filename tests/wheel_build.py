"""The compiled wheel, built in the background while the rest of the suite runs.

Building it (an isolated build environment, mypyc, and a C compiler on one
5 MB file) takes most of a minute on one core.  The suite itself runs on one
core, so starting the build as soon as collection knows test_compiled.py is
selected, and running that module's tests last, takes the build off the
suite's critical path on a machine with a second core.  Nothing here waits on
wall time: ``result()`` waits for the build process itself.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


class BackgroundWheel:
    """One ``pip wheel`` of the repository, started now and collected later."""

    def __init__(self) -> None:
        self.out = Path(tempfile.mkdtemp(prefix="pathfinder-wheel-"))
        env = {k: v for k, v in os.environ.items() if k != "PATHFINDER_PURE"}
        self._log = (self.out / "build.log").open("w")
        command = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(self.out)]
        self._process = subprocess.Popen(
            [*command, str(REPO)],
            env=env,
            stdout=self._log,
            stderr=subprocess.STDOUT,
        )

    def result(self) -> Path:
        """The built wheel's path; raises with the build's log when it failed."""
        code = self._process.wait()
        self._log.close()
        if code:
            log = (self.out / "build.log").read_text()
            raise RuntimeError(f"pip wheel exited {code}:\n{log[-3000:]}")
        (wheel,) = self.out.glob("pathfinder-*.whl")
        return wheel

    def close(self) -> None:
        """Stop a build nobody collected and remove what it made."""
        if self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        self._log.close()
        shutil.rmtree(self.out, ignore_errors=True)
