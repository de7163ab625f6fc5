"""Helpers for tests that start a ``pathfinder`` process of their own."""

from __future__ import annotations

import signal


def interruptible() -> None:
    """``preexec_fn`` for a child the test stops with SIGINT (Ctrl-C), as a user would.

    A shell starts a background job (``pytest &``, a CI script's ``nohup … &``) with
    SIGINT ignored, and a child inherits that: Python then installs no
    KeyboardInterrupt handler, the child ignores the test's SIGINT, and the test
    waits for it in vain.  The child gets SIGINT's default back before it starts.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
