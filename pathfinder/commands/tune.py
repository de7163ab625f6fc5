"""pathfinder tune: search agent parameters for the least robot time, with Optuna.

Each trial runs the agent with one set of values on every maze × seed; its
value is the median robot time of those runs.  A trial any of whose runs is
not home, not home by the true shortest route, collides or maps a wrong wall
is infeasible, never the best.  Trials that are already slower than the
others' median after a maze are pruned.  The best trial is then checked
against the base configuration on --validate mazes (never searched on), and
--out is written only if it is no worse there.

Many workers (processes or machines) can work on one study: give them the
same --storage and --study (see docs/tuning.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import threading
import warnings
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from pathfinder.commands.bench import expand, label, one_run, run_jobs
from pathfinder.commands.run import add_agent_arguments, run_config
from pathfinder.config import NoisePreset
from pathfinder.errors import UsageError
from pathfinder.maze.files import resolve_maze
from pathfinder.progress import Progress
from pathfinder.report.runs import CONSTRAINTS, failures, violations
from pathfinder.runtime.config_file import load_run_config
from pathfinder.runtime.run_config import RunConfig
from pathfinder.tuning.space import Param, parse_params, value_at, with_values, within_rules
from pathfinder.tuning.storage import (
    DEFAULT_STORAGE,
    fail_dead_workers_trials,
    open_storage,
    worker_name,
)

INSTALL_HINT = "pathfinder tune needs Optuna: pip install 'pathfinder[tune]'"
# What a trial keeps of each run (its user attributes; the report and the constraints read them).
_RUN_KEYS = (
    "maze",
    "seed",
    "outcome",
    "sim_time_s",
    "phase_times",
    "explore_cells",
    "prove_cells",
    "return_cells",
    "shortest_return_cells",
    "collisions",
    "recoveries",
    "proof",
)
# Everything in a study's set-up that makes its trials' values comparable: a worker
# started with anything else is refused rather than mixing two questions in one study.
_SETUP_KEYS = ("mazes", "seeds", "noise", "params", "base", "max_sim_time")
_SETUP_ATTR = "setup"  # the study attribute that holds them, as one dict


def _finished() -> tuple[Any, ...]:
    """The trial states that count towards --trials."""
    from optuna.trial import TrialState

    return (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)


class InvalidTrial(Exception):
    """The sampled values break a cross-field rule of the configuration (no run made)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "tune",
        help="search agent parameters for the least robot time (Optuna)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "mazes", nargs="+", metavar="MAZE", help="maze files, folders or built-in names to tune on"
    )
    p.add_argument(
        "--trials",
        type=int,
        default=30,
        help="finished trials the study should hold, all workers together (default 30); "
        "a restarted worker runs only what is missing",
    )
    cpus = os.cpu_count() or 1
    p.add_argument(
        "--jobs",
        type=int,
        default=cpus,
        help=f"trials and runs in parallel on this machine (default: one per CPU, {cpus} here)",
    )
    p.add_argument(
        "--params",
        metavar="KEY[=LO..HI],…",
        help="comma-separated configuration values to search, e.g. "
        "motion.cruise,motion.corner_speed=40..90; each within the range its model declares "
        "(or a narrower one). Default: motion.cruise, corner_speed, rotate_max, brake_share, "
        "brake_lead_s, turn_lead_s, exit_swing_share, tight_corner_m",
    )
    p.add_argument("--seeds", type=int, default=2, help="seeds 1…N per maze (default 2)")
    p.add_argument("--noise", choices=[n.value for n in NoisePreset], default="default")
    add_agent_arguments(p)
    p.add_argument(
        "--max-sim-time",
        type=float,
        default=None,
        metavar="SECONDS",
        help="give a run up after this much robot time (default 8 s per cell, at least 1800)",
    )
    p.add_argument(
        "--validate",
        nargs="+",
        metavar="MAZE",
        help="mazes never searched on: the best trial must be no worse than the base there "
        "before --out is written",
    )
    p.add_argument(
        "--out",
        metavar="TUNED.toml",
        help="write the best configuration here (loads with --config as is); needs --validate",
    )
    p.add_argument(
        "--storage",
        default=DEFAULT_STORAGE,
        help=f"where the study lives: a journal file (default {DEFAULT_STORAGE}), a .db "
        "SQLite file, or any database URL Optuna takes (postgresql://…) for many machines",
    )
    p.add_argument(
        "--study", default="pathfinder", help="the study's name in the storage (default pathfinder)"
    )
    p.add_argument(
        "--sampler",
        choices=["tpe", "random"],
        default="tpe",
        help="Optuna's sampler: tpe (default; knows the constraints) or random",
    )
    p.add_argument("--sampler-seed", type=int, default=None, help="seed of the sampler")
    p.add_argument(
        "--pruner",
        choices=["median", "none"],
        default="median",
        help="median (default): stop a trial slower than the median of the others after a maze",
    )
    p.add_argument(
        "--report",
        metavar="FILE.html",
        help="write a self-contained HTML report: optimisation history, parameter "
        "importances, best against base per maze",
    )
    p.set_defaults(handler=handle)


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise UsageError(INSTALL_HINT) from None
    # Our progress line says how the trials end; Optuna's per-trial log lines would bury it.
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    # Optuna flags the heartbeat and other parts as experimental: nothing a tuner can act on.
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def _compact(run: dict[str, Any]) -> dict[str, Any]:
    out = {k: run.get(k) for k in _RUN_KEYS}
    out["map_errors"] = list(run.get("map_errors") or [])[:20]
    return out


class Evaluator:
    """Runs one configuration on mazes × seeds, on a pool of worker processes (or in here)."""

    def __init__(
        self, seeds: int, noise: str, max_sim_time: float | None, pool: Executor | None
    ) -> None:
        self.seeds = seeds
        self.noise = noise
        self.max_sim_time = max_sim_time
        self.pool = pool

    def maze(self, config: dict[str, Any], maze: str) -> list[dict[str, Any]]:
        jobs = [
            (maze, seed, self.noise, config["strategy"], self.max_sim_time, config)
            for seed in range(1, self.seeds + 1)
        ]
        if self.pool is None:
            return [_compact(one_run(*job)) for job in jobs]
        return [_compact(f.result()) for f in [self.pool.submit(one_run, *job) for job in jobs]]


def constraint_values(runs: list[dict[str, Any]]) -> list[float]:
    """Per constraint, how many times the runs broke it (Optuna: ≤ 0 is feasible)."""
    totals = dict.fromkeys(CONSTRAINTS, 0)
    for r in runs:
        for k, v in violations(r).items():
            totals[k] += v
    return [float(totals[k]) for k in CONSTRAINTS]


def _set_constraints(trial: Any, values: list[float]) -> None:
    """Optuna's own constraints (samplers and ``best_trial`` read them); set once, at the end."""
    for name, value in zip(CONSTRAINTS, values, strict=True):
        trial.set_constraint(name, value)


def make_objective(
    params: list[Param], base: dict[str, Any], mazes: list[str], evaluator: Evaluator
) -> Any:
    import optuna

    def objective(trial: optuna.Trial) -> float:
        from pydantic import ValidationError

        trial.set_user_attr("worker", worker_name())
        values = {p.path: p.suggest(trial) for p in params}
        try:
            config = RunConfig.model_validate(with_values(base, values)).model_dump(mode="json")
        except ValidationError as exc:  # the values break a rule between them
            first = exc.errors()[0]
            where = ".".join(str(part) for part in first["loc"])
            reason = f"{where}: {first['msg']}" if where else first["msg"]
            trial.set_user_attr("invalid", reason)
            raise InvalidTrial(reason) from None
        runs: list[dict[str, Any]] = []

        def end(feasible: bool | None) -> list[float]:
            """What the trial keeps, written once as it ends (a journal line each)."""
            constraints = constraint_values(runs)
            trial.set_user_attr("runs", runs)
            trial.set_user_attr("constraints", constraints)
            if feasible is not None:
                trial.set_user_attr("feasible", feasible)
            _set_constraints(trial, constraints)
            return constraints

        for step, maze in enumerate(mazes):
            runs += evaluator.maze(config, maze)
            value = statistics.median(r["sim_time_s"] for r in runs)
            if any(c > 0 for c in constraint_values(runs)):
                end(False)  # infeasible: the other mazes cannot make it feasible
                return value
            trial.report(value, step)
            if trial.should_prune():
                end(None)
                raise optuna.TrialPruned(f"slower than the median after {label(maze)}")
        end(True)
        return value

    return objective


def best_trial(study: Any) -> Any | None:
    """The feasible finished trial of least median robot time (the earliest of equals)."""
    from optuna.trial import TrialState

    done = [
        t
        for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if t.user_attrs.get("feasible") and t.value is not None
    ]
    return min(done, key=lambda t: (t.value, t.number), default=None)


def _setup(args: argparse.Namespace, mazes: list[str], params: list[Param], base: dict) -> dict:
    return {
        "mazes": [label(m) for m in mazes],
        "seeds": args.seeds,
        "noise": args.noise,
        "params": [p.describe() for p in params],
        "base": json.dumps(base, sort_keys=True),
        "max_sim_time": args.max_sim_time,
    }


def _check_setup(study: Any, setup: dict[str, Any], name: str) -> None:
    """Refuse a worker whose trials would not compare with the study's.

    The setup is one study attribute, written in one go: a second worker starting at
    the same moment sees all of it or none (key by key, it saw a half-written setup
    and refused a search that was the same).  Of two that both found none and wrote
    different setups, the one whose write did not stay refuses when it reads back.
    """
    known = study.user_attrs.get(_SETUP_ATTR)
    if known is None:  # a study begun before the setup was one attribute
        legacy = {k: study.user_attrs[k] for k in _SETUP_KEYS if k in study.user_attrs}
        known = legacy if len(legacy) == len(_SETUP_KEYS) else None
    if known is None:
        study.set_user_attr(_SETUP_ATTR, setup)
        known = study.user_attrs.get(_SETUP_ATTR, setup)  # read back: another may have won
    differ = [k for k in _SETUP_KEYS if known.get(k) != setup[k]]
    if differ:
        what = ", ".join("base config" if k == "base" else k for k in differ)
        raise UsageError(
            f"study {name!r} was started with other {what}: its trials would not compare; "
            "give this search another --study name"
        )


def _check_args(args: argparse.Namespace) -> None:
    if args.trials < 1 or args.jobs < 1 or args.seeds < 1:
        raise UsageError("--trials, --jobs and --seeds must be at least 1")
    if args.max_sim_time is not None and not args.max_sim_time > 0:
        raise UsageError("--max-sim-time must be positive")
    if args.out and not args.validate:
        raise UsageError(
            "--out needs --validate MAZES: the tuned configuration is written only once it is "
            "no worse than the base on mazes it was not searched on"
        )
    if args.report and not args.report.endswith((".html", ".htm")):
        raise UsageError(f"--report writes HTML: name it FILE.html, not {args.report!r}")


def handle(args: argparse.Namespace) -> int:
    _check_args(args)
    optuna = _optuna()
    from optuna.study import MaxTrialsCallback

    params = parse_params(args.params)
    mazes = expand(args.mazes)
    validate = expand(args.validate) if args.validate else []
    for spec in [*mazes, *validate]:
        resolve_maze(spec)  # a bad file fails now, naming its line
    overlap = {label(m) for m in mazes} & {label(m) for m in validate}
    if overlap:
        raise UsageError(
            f"--validate must be mazes never searched on; also searched: {', '.join(overlap)}"
        )
    base_config = run_config(args)
    base = base_config.model_dump(mode="json")
    params = within_rules(params, base)
    sampler = (
        optuna.samplers.TPESampler(seed=args.sampler_seed)
        if args.sampler == "tpe"
        else optuna.samplers.RandomSampler(seed=args.sampler_seed)
    )
    pruner = (
        optuna.pruners.MedianPruner(n_startup_trials=4)
        if args.pruner == "median"
        else optuna.pruners.NopPruner()
    )
    study = optuna.create_study(
        study_name=args.study,
        storage=open_storage(args.storage),
        direction="minimize",
        sampler=sampler,
        pruner=pruner,
        load_if_exists=True,
    )
    _check_setup(study, _setup(args, mazes, params, base), args.study)
    if fail_dead_workers_trials(study):
        print("trials left running by a killed worker on this machine: marked failed")
    base_values = {p.path: value_at(base_config, p.path) for p in params}
    if all(p.contains(base_values[p.path]) for p in params):
        study.enqueue_trial(base_values, user_attrs={"base": True}, skip_if_exists=True)
    finished = _finished()
    missing = args.trials - len(study.get_trials(deepcopy=False, states=finished))
    pool = ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else None
    try:
        evaluator = Evaluator(args.seeds, args.noise, args.max_sim_time, pool)
        if missing > 0:
            enough = MaxTrialsCallback(args.trials, states=finished)
            try:
                _optimise(study, params, base, mazes, evaluator, args, missing, enough)
            except KeyboardInterrupt:
                done = len(study.get_trials(deepcopy=False, states=finished))
                print(
                    f"interrupted: the study holds {done} finished trials; the same command "
                    "continues it",
                    file=sys.stderr,
                )
                return 130
        return _finish(study, params, base_config, base, mazes, validate, args)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


def _optimise(
    study: Any,
    params: list[Param],
    base: dict[str, Any],
    mazes: list[str],
    evaluator: Evaluator,
    args: argparse.Namespace,
    missing: int,
    enough: Any,
) -> None:
    lock = threading.Lock()
    counts = {"infeasible": 0, "pruned": 0, "invalid": 0}

    with Progress(missing, "trials") as progress:

        def after(study: Any, trial: Any) -> None:
            with lock:
                if trial.user_attrs.get("feasible") is False:
                    counts["infeasible"] += 1
                if trial.state.name == "PRUNED":
                    counts["pruned"] += 1
                if "invalid" in trial.user_attrs:
                    counts["invalid"] += 1
                best = best_trial(study)
                status = f"best {best.value:.1f} s (trial {best.number})" if best else "no best yet"
                extra = [f"{n} {k}" for k, n in counts.items() if n]
                progress.advance(status=", ".join([status, *extra]))
            enough(study, trial)

        objective = make_objective(params, base, mazes, evaluator)
        # Enqueued trials (the base) first, one at a time: two threads popping the same
        # waiting trial from an SQLite storage would both run it.
        from optuna.trial import TrialState

        waiting = len(study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
        first = min(waiting, missing)
        if first:
            study.optimize(
                objective, n_trials=first, n_jobs=1, catch=(InvalidTrial,), callbacks=[after]
            )
        rest = min(
            missing - first, args.trials - len(study.get_trials(deepcopy=False, states=_finished()))
        )
        if rest > 0:
            study.optimize(
                objective,
                n_trials=rest,
                n_jobs=args.jobs,
                catch=(InvalidTrial,),
                callbacks=[after],
            )


def _median(runs: list[dict[str, Any]]) -> float:
    return statistics.median(r["sim_time_s"] for r in runs) if runs else math.nan


def _finish(
    study: Any,
    params: list[Param],
    base_config: RunConfig,
    base: dict[str, Any],
    mazes: list[str],
    validate: list[str],
    args: argparse.Namespace,
) -> int:
    from optuna.trial import TrialState

    fail_dead_workers_trials(study)  # a worker killed beside this one: its trial is over
    trials = study.get_trials(deepcopy=False)
    states = {s: sum(1 for t in trials if t.state == s) for s in TrialState}
    infeasible = sum(1 for t in trials if t.user_attrs.get("feasible") is False)
    print(
        f"study {args.study!r}: {len(trials)} trials — {states[TrialState.COMPLETE]} complete "
        f"({infeasible} infeasible), {states[TrialState.PRUNED]} pruned, "
        f"{states[TrialState.FAIL]} failed, {states[TrialState.RUNNING]} running"
    )
    best = best_trial(study)
    if best is None:
        print(
            "no feasible trial: every trial broke a constraint (home, shortest route, "
            "no collision, correct map); nothing written"
        )
        if args.report:
            _write_report(args, study, None, [], [], base)
        return 1
    base_trial = next(
        (t for t in trials if t.user_attrs.get("base") and t.user_attrs.get("runs")), None
    )
    print(
        f"best: trial {best.number}, median robot time {best.value:.1f} s on the search mazes"
        + (f" (base {base_trial.value:.1f} s)" if base_trial and base_trial.value else "")
    )
    for p in params:
        was, now = value_at(base_config, p.path), best.params.get(p.path)
        print(f"  {p.path} = {_show(now)}   (base {_show(was)})")
    tuned = RunConfig.model_validate(with_values(base, dict(best.params)))
    base_runs = list(base_trial.user_attrs["runs"]) if base_trial else []
    search = [{**r, "variant": "base"} for r in base_runs] + [
        {**r, "variant": "best"} for r in best.user_attrs.get("runs", [])
    ]
    validation: list[dict[str, Any]] = []
    code = 0
    if validate:
        validation, code = _validate(args, base, tuned, validate)
    if args.report:
        _write_report(args, study, best, search, validation, base)
    return code


def _show(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v).lower()


def _validate(
    args: argparse.Namespace, base: dict[str, Any], tuned: RunConfig, validate: list[str]
) -> tuple[list[dict[str, Any]], int]:
    """Best against base on the validation mazes; write --out when it is no worse."""
    tuned_data = tuned.model_dump(mode="json")
    jobs, labels = [], []
    for name, config in (("base", base), ("best", tuned_data)):
        for m in validate:
            for seed in range(1, args.seeds + 1):
                jobs.append((m, seed, args.noise, config["strategy"], args.max_sim_time, config))
                labels.append(name)
    results = run_jobs(jobs, args.jobs, what="validation runs")
    runs = [{**_compact(r), "variant": v} for r, v in zip(results, labels, strict=True)]
    base_runs = [r for r in runs if r["variant"] == "base"]
    best_runs = [r for r in runs if r["variant"] == "best"]
    b, t = _median(base_runs), _median(best_runs)
    best_failed = sum(1 for r in best_runs if failures(r))
    base_failed = sum(1 for r in base_runs if failures(r))
    change = round(t - b, 1) + 0.0  # + 0.0: no "-0.0"
    note = (
        f"validation on {len(validate)} mazes × {args.seeds} seeds: median robot time "
        f"{t:.1f} s against the base's {b:.1f} s: {change:+.1f} s "
        f"({round(change / b, 3) + 0.0:+.1%}); "
        f"failed runs {best_failed} (base {base_failed})"
    )
    print(note)
    no_worse = best_failed == 0 and (t <= b or base_failed > 0)
    if not args.out:
        return runs, 0
    if not no_worse:
        print(
            f"not written: the best trial is worse than the base on the validation mazes; "
            f"{args.out} left as it was"
        )
        return runs, 1
    _write_toml(Path(args.out), tuned, args, note)
    print(f"wrote {args.out} (use it: pathfinder run --config {args.out})")
    return runs, 0


def _write_toml(path: Path, tuned: RunConfig, args: argparse.Namespace, note: str) -> None:
    from pathfinder.commands.config import to_toml

    # The competition's --time-limit is the caller's, not a tuned value: not baked in.
    limit = load_run_config(args.config).budget.time_limit_s if args.config else None
    tuned = tuned.model_copy(
        update={"budget": tuned.budget.model_copy(update={"time_limit_s": limit})}
    )
    head = (
        f"# Tuned by pathfinder tune (study {args.study!r}) on {', '.join(args.mazes)}; "
        f"{args.seeds} seeds, noise {args.noise}.\n# {note}\n"
    )
    text = head + to_toml(tuned)
    load_check = path.with_name(path.name + ".tmp")
    load_check.write_text(text, encoding="utf-8")
    try:
        load_run_config(load_check)  # what is written loads with --config as is, or not at all
    except UsageError:
        load_check.unlink()
        raise
    os.replace(load_check, path)


def _write_report(
    args: argparse.Namespace,
    study: Any,
    best: Any,
    search: list[dict[str, Any]],
    validation: list[dict[str, Any]],
    base: dict[str, Any],
) -> None:
    from pathfinder.report.tune_report import tune_report

    Path(args.report).write_text(
        tune_report(study, best, search, validation, args.study), encoding="utf-8"
    )
    print(f"HTML report: {args.report}")
