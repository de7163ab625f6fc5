"""quick_init: the per-cycle records built faster behave exactly as their dataclasses say."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from pathfinder.connection import Observation
from pathfinder.records import quick_init
from pathfinder.robots.mr32 import SensorFrame
from pathfinder.types import Pose


@quick_init
@dataclasses.dataclass(frozen=True, slots=True)
class _Sample:
    a: int
    b: float = 2.5
    c: object = None


@dataclasses.dataclass(frozen=True, slots=True)
class _Plain:
    a: int
    b: float = 2.5
    c: object = None


def test_positional_keyword_and_defaults_as_the_generated_init() -> None:
    for args, kwargs in [((1,), {}), ((1, 3.0), {}), ((1,), {"c": "x"}), ((), {"a": 4, "b": 1.0})]:
        fast, plain = _Sample(*args, **kwargs), _Plain(*args, **kwargs)
        assert dataclasses.astuple(fast) == dataclasses.astuple(plain)
    with pytest.raises(TypeError):
        _Sample()  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        _Sample(1, 2.0, 3, 4)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        _Sample(1, d=5)  # type: ignore[call-arg]


def test_stays_frozen_hashable_replaceable_and_picklable() -> None:
    s = _Sample(1, c=(1, 2))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.a = 2  # type: ignore[misc]
    assert hash(s) == hash(_Sample(1, c=(1, 2))) and s == _Sample(1, c=(1, 2))
    assert dataclasses.replace(s, b=7.0) == _Sample(1, 7.0, (1, 2))
    assert pickle.loads(pickle.dumps(s)) == s


def test_the_runtime_records_keep_their_fields() -> None:
    frame = SensorFrame(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, received_s=0.5)
    assert (frame.t_ms, frame.battery_dv, frame.received_s, frame.boot_id) == (1, 12, 0.5, 0)
    obs = Observation(0.04, (0.1, 0.2), (False,), Pose(0, 0, 0), None, 1, raw=frame)
    assert (obs.received_s, obs.boot_id, obs.collision, obs.raw) == (0.0, 0, False, frame)


def test_refuses_what_it_cannot_reproduce() -> None:
    with pytest.raises(TypeError, match="frozen dataclasses with slots"):

        @quick_init
        @dataclasses.dataclass(frozen=True)
        class _NoSlots:
            a: int

    with pytest.raises(TypeError, match="plain fields only"):

        @quick_init
        @dataclasses.dataclass(frozen=True, slots=True)
        class _Factory:
            a: list[int] = dataclasses.field(default_factory=list)

    with pytest.raises(TypeError, match="__post_init__"):

        @quick_init
        @dataclasses.dataclass(frozen=True, slots=True)
        class _Post:
            a: int

            def __post_init__(self) -> None:
                pass
