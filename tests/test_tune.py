"""``pathfinder tune``: Optuna over the config models' own ranges, with hard constraints.

Tiny mazes, one seed, a short robot-time limit: a trial costs a fraction of a second.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from optuna.storages.journal import JournalFileBackend, JournalStorage  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from pathfinder.cli import main  # noqa: E402
from pathfinder.commands.tune import best_trial  # noqa: E402
from pathfinder.errors import UsageError  # noqa: E402
from pathfinder.runtime.config_file import load_run_config  # noqa: E402
from pathfinder.tuning.space import parse_param, parse_params  # noqa: E402

MAZES = ["tiny-3x2", "5x5-small"]
QUICK = ["--seeds", "1", "--max-sim-time", "120", "--jobs", "1"]
# With these the robot never sees a wall in front of it and drives into it.
BLIND = {"survey.front_wall_cm": 1.0, "survey.front_free_cm": 2.0}
BLIND_SPACE = "survey.front_wall_cm=1..25,survey.front_free_cm=2..40"


def _study(path: Path, name: str = "t") -> optuna.Study:
    storage = JournalStorage(JournalFileBackend(str(path)))
    return optuna.load_study(study_name=name, storage=storage)


def test_four_trials_on_two_mazes_a_colliding_one_is_infeasible(tmp_path, capsys):
    journal = tmp_path / "study.journal"
    storage = JournalStorage(JournalFileBackend(str(journal)))
    study = optuna.create_study(study_name="t", storage=storage, direction="minimize")
    study.enqueue_trial(BLIND)  # the trial made to collide
    out = tmp_path / "tuned.toml"
    base = tmp_path / "base.toml"  # no obstacle watch: it would stop the blind robot short
    base.write_text("[obstacles]\nenabled = false\n")
    code = main(
        [
            "tune",
            *MAZES,
            "--trials",
            "4",
            *QUICK,
            "--params",
            BLIND_SPACE,
            "--storage",
            str(journal),
            "--study",
            "t",
            "--sampler",
            "random",
            "--sampler-seed",
            "1",
            "--validate",
            "8x8-open",
            "--config",
            str(base),
            "--out",
            str(out),
        ]
    )
    text, progress = capsys.readouterr()
    assert code == 0, text
    # progress (stderr is no terminal here: plain lines): elapsed, ETA, best so far
    last = [line for line in progress.splitlines() if "trials" in line][-1]
    assert last.startswith("4/4 trials, elapsed 0:00:") and "ETA 0:00:00" in last
    assert f"best {best_trial(_study(journal)).value:.1f} s" in last and " infeasible" in last
    study = _study(journal)
    trials = study.get_trials()
    assert len([t for t in trials if t.state.is_finished()]) == 4
    blind = trials[0]
    assert blind.params == BLIND and blind.state == TrialState.COMPLETE
    assert blind.user_attrs["feasible"] is False
    assert blind.user_attrs["constraints"][2] > 0  # collisions
    assert blind.system_attrs["constraints:collisions"] > 0  # Optuna's own constraint
    base = trials[1]
    assert base.user_attrs["base"] and base.params == {
        "survey.front_wall_cm": 25.0,
        "survey.front_free_cm": 35.0,
    }
    best = best_trial(study)
    assert best is not None and best.user_attrs["feasible"] and best.number != 0
    assert study.best_trial.number == best.number  # Optuna agrees: infeasible is never best
    feasible = [t for t in trials if t.user_attrs.get("feasible")]
    assert all(best.value <= t.value for t in feasible)
    assert f"best: trial {best.number}" in text and "validation on 1 mazes" in text
    tuned = load_run_config(out)  # loads with --config as is
    assert tuned.survey.front_wall_cm == pytest.approx(best.params["survey.front_wall_cm"])
    assert tuned.budget.time_limit_s is None
    assert main(["run", "--maze", "8x8-open", "--config", str(out)]) == 0


def test_the_best_is_not_written_when_the_validation_mazes_say_it_is_worse(tmp_path, capsys):
    out = tmp_path / "tuned.toml"
    journal = tmp_path / "s.journal"
    # every value searched is far slower than the base's 90 (outside the range: not enqueued)
    code = main(
        [
            "tune",
            "tiny-3x2",
            "--trials",
            "2",
            *QUICK,
            "--params",
            "motion.cruise=20..25",
            "--storage",
            str(journal),
            "--validate",
            "5x5-small",
            "--out",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert code == 1 and not out.exists()
    assert "not written: the best trial is worse than the base" in text


def test_a_study_refuses_a_worker_with_other_mazes(tmp_path, capsys):
    journal = tmp_path / "s.journal"
    args = ["--trials", "1", *QUICK, "--params", "motion.cruise=80..95", "--storage", str(journal)]
    assert main(["tune", "tiny-3x2", *args]) == 0
    assert main(["tune", "5x5-small", *args]) == 2
    err = capsys.readouterr().err
    assert "was started with other mazes" in err and "--study" in err


def test_a_second_worker_never_sees_half_a_setup():
    # Two workers starting together on a new study: the first one's setup must reach
    # the second whole (key by key, the second once read it half-written and refused
    # the very same search: "started with other max_sim_time").
    import optuna

    from pathfinder.commands.tune import _SETUP_KEYS, _check_setup

    setup = {k: f"{k}-value" for k in _SETUP_KEYS}
    study = optuna.create_study()
    writes: list[str] = []
    real_set = study.set_user_attr

    def set_user_attr(key, value):  # the other worker reads after every write
        writes.append(key)
        real_set(key, value)
        _check_setup(study, setup, "s")

    study.set_user_attr = set_user_attr  # type: ignore[method-assign]
    _check_setup(study, setup, "s")
    assert writes == ["setup"]
    with pytest.raises(UsageError, match="other noise"):
        _check_setup(study, {**setup, "noise": "high"}, "s")
    # a study begun when the setup was written key by key still compares
    old = optuna.create_study()
    for k, v in setup.items():
        old.set_user_attr(k, v)
    _check_setup(old, setup, "s")
    with pytest.raises(UsageError, match="other mazes"):
        _check_setup(old, {**setup, "mazes": ["x"]}, "s")


def test_out_needs_validation_mazes_never_searched_on(capsys):
    assert main(["tune", "tiny-3x2", "--out", "x.toml"]) == 2
    assert "--out needs --validate" in capsys.readouterr().err
    assert main(["tune", "tiny-3x2", "--validate", "tiny-3x2", "--out", "x.toml"]) == 2
    assert "never searched on" in capsys.readouterr().err


def test_without_optuna_it_says_in_one_line_what_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna raises ImportError
    assert main(["tune", "tiny-3x2", "--trials", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'pathfinder[tune]'" in err


def test_the_search_space_is_the_models_declared_range():
    cruise = parse_param("motion.cruise")
    assert cruise.kind == "float" and 0 < cruise.low < 1e-300 and cruise.high == 100
    assert parse_param("survey.min_samples").kind == "int"
    assert (parse_param("survey.min_samples").low, parse_param("survey.min_samples").high) == (
        1,
        100,
    )
    assert parse_param("behaviours.explore_corners").kind == "bool"
    narrow = parse_param("motion.cruise=60..95")
    assert (narrow.low, narrow.high) == (60, 95)
    assert len(parse_params(None)) >= 6  # the documented default set
    for spec, message in (
        ("motion.cruse", "did you mean 'motion.cruise'"),
        ("motion.cruise=60..120", "leaves the range motion.cruise declares (> 0 and <= 100)"),
        ("motion.cruise=90..60", "LOW < HIGH"),
        ("behaviours.searching", "not a number or a switch"),
    ):
        with pytest.raises(UsageError, match=message.replace("(", r"\(").replace(")", r"\)")):
            parse_param(spec)


def _tune_process(journal: Path, trials: int) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pathfinder",
            "tune",
            *MAZES,
            "--trials",
            str(trials),
            *QUICK,
            "--params",
            "motion.cruise=60..100,motion.corner_speed=40..90",
            "--storage",
            str(journal),
            "--study",
            "t",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finished_by(journal: Path, pid: int) -> dict[int, float | None]:
    try:
        study = _study(journal)
    except KeyError:  # the study is not created yet
        return {}
    return {
        t.number: t.value
        for t in study.get_trials(deepcopy=False)
        if t.state.is_finished() and t.user_attrs.get("worker", "").endswith(f":{pid}")
    }


def _running_by(journal: Path, pid: int) -> bool:
    return any(
        t.user_attrs.get("worker", "").endswith(f":{pid}")
        for t in _study(journal).get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    )


def test_a_trial_a_worker_was_killed_before_naming_is_failed_once_it_is_old(tmp_path):
    # Optuna creates (and samples) a trial a moment before the objective names its worker:
    # a worker killed then leaves a running trial with no name.  Failed once it is older
    # than the grace a live worker could need; a young one may be a live worker's.
    from datetime import datetime, timedelta

    from pathfinder.tuning.storage import GRACE_S, fail_dead_workers_trials

    study = optuna.create_study(
        study_name="t", storage=JournalStorage(JournalFileBackend(str(tmp_path / "j")))
    )
    unnamed = study.ask()
    assert fail_dead_workers_trials(study) == 0  # just started: a live worker's, maybe
    later = datetime.now() + timedelta(seconds=GRACE_S + 1)
    assert fail_dead_workers_trials(study, now=later) == 1
    assert study.get_trials()[unnamed.number].state == TrialState.FAIL


@pytest.mark.slow
def test_two_workers_one_study_a_killed_one_loses_no_finished_trial(tmp_path):
    journal = tmp_path / "study.journal"
    a = _tune_process(journal, 16)
    b = _tune_process(journal, 16)
    deadline = time.monotonic() + 120
    # Killed in the middle of a trial it has named as its own (the moment between Optuna
    # creating a trial and the worker naming it is the unnamed case's test, below).
    while len(_finished_by(journal, a.pid)) < 2 or not _running_by(journal, a.pid):
        assert a.poll() is None and time.monotonic() < deadline, a.communicate()
        time.sleep(0.05)
    a.send_signal(signal.SIGKILL)
    a.wait(30)
    before_kill = _finished_by(journal, a.pid)
    out, err = b.communicate(timeout=300)
    assert b.returncode == 0, err
    study = _study(journal)
    finished = [t for t in study.get_trials() if t.state.is_finished()]
    assert len(finished) >= 16
    by_b = _finished_by(journal, b.pid)
    assert by_b and before_kill
    # every trial the killed worker had finished is still there, with its value
    assert {n: v for n, v in _finished_by(journal, a.pid).items() if n in before_kill} == (
        before_kill
    )
    # the killed worker's trial in progress is not left running for ever
    assert not [t for t in study.get_trials() if t.state == TrialState.RUNNING]
    # a restarted worker continues the study up to the new total
    c = _tune_process(journal, 20)
    out, err = c.communicate(timeout=300)
    assert c.returncode == 0, err
    study = _study(journal)
    assert len([t for t in study.get_trials() if t.state.is_finished()]) >= 20
    assert _finished_by(journal, c.pid)
    assert os.path.getsize(journal) > 0 and "best: trial" in out


def test_ranges_are_cut_where_the_models_cross_field_rules_refuse_every_value():
    from pathfinder.runtime.run_config import RunConfig
    from pathfinder.tuning.space import within_rules

    base = RunConfig().model_dump(mode="json")  # min_drive 8, rotate_min 6
    cruise, rotate = within_rules(parse_params("motion.cruise,motion.rotate_max"), base)
    assert cruise.low == pytest.approx(8.0) and cruise.high == 100
    assert rotate.low == pytest.approx(6.0)
    # searched together, each may go where the other one's range lets it
    wall, free = within_rules(parse_params(BLIND_SPACE), base)
    assert (wall.low, wall.high, free.low, free.high) == (1, 25, 2, 40)


def test_parallel_trials_on_a_sqlite_storage_run_the_base_once(tmp_path, capsys):
    db = tmp_path / "tune.db"
    args = ["tune", "tiny-3x2", "--trials", "6", "--seeds", "1", "--max-sim-time", "120"]
    args += ["--jobs", "2", "--params", "motion.cruise=60..100", "--storage", str(db)]
    assert main(args) == 0, capsys.readouterr()
    study = optuna.load_study(study_name="pathfinder", storage=f"sqlite:///{db}")
    trials = study.get_trials()
    assert len([t for t in trials if t.state.is_finished()]) == 6
    assert [t.number for t in trials if t.user_attrs.get("base")] == [0]
