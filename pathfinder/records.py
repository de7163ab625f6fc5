"""A cheaper ``__init__`` for the frozen dataclasses built every control cycle.

A frozen dataclass sets each field through ``object.__setattr__`` (its own
``__setattr__`` refuses), which makes a 14-field record cost ≈ 1.4 µs to build;
a headless run builds several per cycle (the sensor frame, the observation,
the perception, the actors' messages).  Writing each slot through its member
descriptor does the same thing, the instance stays frozen, and costs about
half.  The replacement keeps the generated one's parameters, defaults and
keyword use, so callers, ``dataclasses.replace`` and pickling see no change.
"""

from __future__ import annotations

import dataclasses
from typing import TypeVar

T = TypeVar("T")


def quick_init(cls: type[T]) -> type[T]:
    """Give the frozen, slotted dataclass ``cls`` an ``__init__`` that writes its slots directly.

    Only plain fields are supported (no ``default_factory``, no ``InitVar``, no
    ``__post_init__``): anything else is refused here, at import time.
    """
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or "__slots__" not in cls.__dict__:
        raise TypeError(f"{cls.__name__}: quick_init is for frozen dataclasses with slots")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"{cls.__name__}: quick_init cannot call __post_init__")
    namespace: dict[str, object] = {}
    args: list[str] = []
    body: list[str] = []
    for i, f in enumerate(dataclasses.fields(cls)):
        if not f.init or f.kw_only or f.default_factory is not dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: quick_init supports plain fields only")
        setter, default = f"_set{i}", f"_default{i}"
        namespace[setter] = cls.__dict__[f.name].__set__  # the slot's member descriptor
        if f.default is dataclasses.MISSING:
            args.append(f.name)
        else:
            namespace[default] = f.default
            args.append(f"{f.name}={default}")
        body.append(f"    {setter}(self, {f.name})")
    source = f"def __init__(self, {', '.join(args)}):\n" + "\n".join(body or ["    pass"])
    exec(source, namespace)  # as dataclasses builds the one it replaces
    init = namespace["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"  # type: ignore[attr-defined]
    init.__module__ = cls.__module__
    cls.__init__ = init  # type: ignore[misc]
    return cls
