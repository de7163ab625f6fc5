"""The search space of ``pathfinder tune``, read from the configuration models' own bounds.

Every number of the configuration already declares its range (``Field(ge=…,
le=…)``, checked by ``tests/test_config_bounds.py``), so the tuner searches
inside exactly what a config file may say: one owner for each bound.  A user
may narrow a range (``motion.cruise=60..100``) but never widen it.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from pathfinder.errors import UsageError
from pathfinder.runtime.run_config import RunConfig

# What moves robot time most, searched when ``--params`` is not given: the speeds
# of straights, corners and turns in place, how hard and how early the robot
# brakes, when an arc hands over, and how tight a late corner may be.  Their
# declared ranges are physical (wheel commands 0…100, shares, seconds), so the
# search needs no narrowing.
DEFAULT_PARAMS: tuple[str, ...] = (
    "motion.cruise",
    "motion.corner_speed",
    "motion.rotate_max",
    "motion.brake_share",
    "motion.brake_lead_s",
    "motion.turn_lead_s",
    "motion.exit_swing_share",
    "motion.tight_corner_m",
)


@dataclass(frozen=True)
class Param:
    """One searched configuration value: its dotted path, kind and range."""

    path: str
    kind: str  # "float", "int" or "bool"
    low: float = 0.0
    high: float = 1.0

    def suggest(self, trial: Any) -> float | int | bool:
        """The trial's value (an Optuna trial: the sampler picks it)."""
        if self.kind == "bool":
            return bool(trial.suggest_categorical(self.path, [False, True]))
        if self.kind == "int":
            return int(trial.suggest_int(self.path, int(self.low), int(self.high)))
        return float(trial.suggest_float(self.path, self.low, self.high))

    def contains(self, value: object) -> bool:
        if self.kind == "bool":
            return isinstance(value, bool)
        return isinstance(value, int | float) and self.low <= value <= self.high

    def describe(self) -> str:
        if self.kind == "bool":
            return f"{self.path} ∈ {{false, true}}"
        low = "(0" if 0 < self.low < 1e-300 else f"[{self.low:g}"
        return f"{self.path} ∈ {low}, {self.high:g}]"


def _field(path: str) -> FieldInfo:
    """The model field at a dotted path of ``RunConfig``, or a usage error naming the nearest."""
    model: type[BaseModel] = RunConfig
    parts = path.split(".")
    for i, part in enumerate(parts):
        fields = model.model_fields
        if part not in fields:
            known = _all_paths()
            near = difflib.get_close_matches(path, known, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise UsageError(f"--params: {path!r} is not a configuration value{hint}")
        info = fields[part]
        annotation = info.annotation
        if i < len(parts) - 1:
            if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
                raise UsageError(f"--params: {'.'.join(parts[: i + 1])!r} is not a section")
            model = annotation
    return info


def _all_paths(model: type[BaseModel] = RunConfig, prefix: str = "") -> list[str]:
    out = []
    for name, info in model.model_fields.items():
        a = info.annotation
        if isinstance(a, type) and issubclass(a, BaseModel):
            out += _all_paths(a, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}")
    return out


def _bounds(path: str, info: FieldInfo, kind: str) -> tuple[float, float, str]:
    """The declared range, and how it reads; an open end moves inward by the smallest step."""
    low = high = None
    said = []
    for m in info.metadata:
        name = type(m).__name__
        if name == "Ge":
            low = float(m.ge)
            said.append(f">= {m.ge:g}")
        elif name == "Gt":
            low = float(m.gt) + 1 if kind == "int" else math.nextafter(float(m.gt), math.inf)
            said.append(f"> {m.gt:g}")
        elif name == "Le":
            high = float(m.le)
            said.append(f"<= {m.le:g}")
        elif name == "Lt":
            high = float(m.lt) - 1 if kind == "int" else math.nextafter(float(m.lt), -math.inf)
            said.append(f"< {m.lt:g}")
    if low is None or high is None:
        raise UsageError(f"--params: {path} declares no range to search in")
    return low, high, " and ".join(said)


def parse_param(spec: str) -> Param:
    """``section.key`` or ``section.key=LOW..HIGH`` (a range inside the declared one)."""
    path, _, narrowed = spec.strip().partition("=")
    path = path.strip()
    info = _field(path)
    annotation = info.annotation
    if annotation is bool:
        if narrowed:
            raise UsageError(f"--params: {path} is a switch (true/false): it takes no range")
        return Param(path, "bool")
    if annotation is int:
        kind = "int"
    elif annotation is float or str(annotation) == "float | None":
        kind = "float"
    else:
        raise UsageError(f"--params: {path} is not a number or a switch; it cannot be searched")
    low, high, declared = _bounds(path, info, kind)
    if narrowed:
        lo_text, sep, hi_text = narrowed.partition("..")
        try:
            lo, hi = float(lo_text), float(hi_text)
        except ValueError:
            sep = ""
        if not sep or not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
            raise UsageError(
                f"--params: {spec!r}: a range looks like {path}=LOW..HIGH with LOW < HIGH"
            )
        if lo < low or hi > high:
            raise UsageError(f"--params: {spec!r} leaves the range {path} declares ({declared})")
        low, high = lo, hi
    return Param(path, kind, low, high)


def parse_params(text: str | None) -> list[Param]:
    specs = [s for s in (text.split(",") if text else DEFAULT_PARAMS) if s.strip()]
    params = [parse_param(s) for s in specs]
    seen = [p.path for p in params]
    if len(set(seen)) != len(seen):
        raise UsageError("--params: a value is named twice")
    return params


def value_at(config: BaseModel, path: str) -> object:
    node: Any = config
    for part in path.split("."):
        node = getattr(node, part)
    return node


def with_values(base: dict[str, Any], values: dict[str, object]) -> dict[str, Any]:
    """``base`` (a config as JSON data) with the dotted ``values`` set in it."""
    import copy

    data = copy.deepcopy(base)
    for path, value in values.items():
        node = data
        *parents, leaf = path.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return data


def _valid(data: dict[str, Any]) -> bool:
    from pydantic import ValidationError

    try:
        RunConfig.model_validate(data)
    except ValidationError:
        return False
    return True


def within_rules(params: list[Param], base: dict[str, Any]) -> list[Param]:
    """Each range cut to where the configuration's cross-field rules can hold.

    ``motion.cruise`` may be any speed in (0, 100], but not below the base's
    ``min_drive`` when that is not searched too: a trial there would be refused
    before any run.  The models' own validators decide (one owner for each rule),
    by bisection between the range's end and the base's value.  A value counts
    as possible when it validates with the base's other values, or with one other
    searched value moved to an end of its range; rules between searched values
    can still be broken by a trial, which then ends as failed, without a run.
    """
    moves = [{}] + [
        {q.path: _cast(q, end)} for q in params if q.kind != "bool" for end in (q.low, q.high)
    ]

    def possible(p: Param, value: float) -> bool:
        mine = {p.path: _cast(p, value)}
        return any(_valid(with_values(base, {**m, **mine})) for m in moves if p.path not in m)

    out = []
    for p in params:
        at_base = _at(base, p.path)
        if p.kind == "bool" or not p.contains(at_base) or not _valid(base):
            out.append(p)
            continue
        ends = []
        for end in (p.low, p.high):
            if possible(p, end):
                ends.append(end)
                continue
            good, bad = float(at_base), end  # bisect: the rule's edge lies between them
            for _ in range(40):
                mid = (good + bad) / 2
                if possible(p, mid):
                    good = mid
                else:
                    bad = mid
                if abs(good - bad) < (1 if p.kind == "int" else 1e-9 * max(1.0, abs(good))):
                    break
            ends.append(float(round(good)) if p.kind == "int" else good)
        out.append(Param(p.path, p.kind, ends[0], ends[1]))
    return out


def _at(data: dict[str, Any], path: str) -> Any:
    for part in path.split("."):
        data = data[part]
    return data


def _cast(p: Param, value: float) -> float | int:
    return round(value) if p.kind == "int" else value
