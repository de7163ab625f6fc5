"""Where a study lives: a local file by default, any database Optuna takes for many machines.

A plain path is an Optuna journal file (appends under a file lock: several
workers on one machine, or on machines sharing the folder over NFS, work on one
study).  A path ending ``.db`` / ``.sqlite`` is a local SQLite database.  A URL
(``postgresql://…``, ``mysql+pymysql://…``, ``sqlite:///…``) goes to Optuna's
RDB storage as is: that is Optuna's own distributed mode.  RDB storages get a
heartbeat, so a worker that died mid-trial has that trial failed and retried
by the others; every storage keeps each finished trial as soon as it ends.
"""

from __future__ import annotations

import os
import socket
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

DEFAULT_STORAGE = "pathfinder-tune.journal"
HEARTBEAT_S = 30  # RDB storages: a running trial's worker says it is alive this often
GRACE_S = 120  # …and a trial silent this long belongs to a dead worker


def open_storage(spec: str) -> Any:
    import optuna
    from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    if "://" in spec:
        url = spec
    elif Path(spec).suffix in (".db", ".sqlite", ".sqlite3"):
        url = f"sqlite:///{Path(spec).resolve()}"
    else:
        return JournalStorage(JournalFileBackend(str(Path(spec))))
    try:
        return RDBStorage(
            url,
            heartbeat_interval=HEARTBEAT_S,
            grace_period=GRACE_S,
            heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=1),
        )
    except (ImportError, ModuleNotFoundError) as exc:
        from pathfinder.errors import UsageError

        raise UsageError(
            f"--storage {spec}: the database driver is missing ({exc.name}); "
            "install it with pip (e.g. psycopg2-binary for PostgreSQL)"
        ) from None
    except optuna.exceptions.StorageInternalError as exc:  # pragma: no cover - server gone
        from pathfinder.errors import UsageError

        raise UsageError(f"--storage {spec}: cannot open the study storage: {exc}") from None


def worker_name() -> str:
    """Who ran a trial: the machine and the process (a report and the clean-up read it)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def fail_dead_workers_trials(study: Any, now: datetime | None = None) -> int:
    """Trials left running by a worker of this machine that is gone (killed): failed now.

    A journal file has no heartbeat; without this a killed worker's trial would
    stay "running" for ever.  Only this machine's processes can be checked.  A
    worker names itself first thing in each trial, but Optuna creates the trial
    (and samples it) a moment before: one killed in that moment leaves a trial
    running with no name.  A live worker names its trial within milliseconds, so
    one still unnamed ``GRACE_S`` after it started belongs to a dead worker
    (wherever it ran).  ``now``: the wall clock Optuna stamps trials with (tests move it).
    """
    from optuna.trial import TrialState

    host = socket.gethostname()
    unnamed_before = (now or datetime.now()) - timedelta(seconds=GRACE_S)
    failed = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = t.user_attrs.get("worker")
        if worker is None:
            dead = t.datetime_start is not None and t.datetime_start < unnamed_before
        else:
            name, _, pid = str(worker).rpartition(":")
            dead = name == host and pid.isdigit() and not _alive(int(pid))
        if dead:
            study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
            failed += 1
    return failed
