"""A fault-injecting relay between two pseudo-terminals: a bad cable you can configure.

The robot (``pathfinder emulate --port ROBOT_PATH``, or a test's emulator)
opens one end, the runtime (``pathfinder serve --serial PC_PATH``) the other;
bytes are forwarded both ways with seeded random drops, insertions,
duplications and bit flips, and a direction can be cut (a pulled wire) or fed
hand-made bytes.  Run it with ``python -m pathfinder.link.relay --help``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import random
from collections import Counter
from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from pathfinder.link.endpoints import PtyEndpoint


class FaultConfig(BaseModel):
    """Per-byte fault probabilities for one direction."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    drop: float = Field(0.0, ge=0, le=1, description="the byte is lost")
    insert: float = Field(0.0, ge=0, le=1, description="a random byte is inserted before it")
    duplicate: float = Field(0.0, ge=0, le=1, description="the byte arrives twice")
    flip: float = Field(0.0, ge=0, le=1, description="one random bit of the byte is inverted")


class Direction(StrEnum):
    TO_PC = "to_pc"
    TO_ROBOT = "to_robot"


class Faults:
    """Applies a ``FaultConfig`` to a byte stream with its own seeded generator."""

    def __init__(self, config: FaultConfig, rng: random.Random) -> None:
        self.config = config
        self._rng = rng
        self.counts: Counter[str] = Counter()

    def apply(self, data: bytes) -> bytes:
        c, rng = self.config, self._rng
        if not (c.drop or c.insert or c.duplicate or c.flip):
            return data
        out = bytearray()
        for byte in data:
            if c.insert and rng.random() < c.insert:
                out.append(rng.randrange(256))
                self.counts["inserted"] += 1
            if c.drop and rng.random() < c.drop:
                self.counts["dropped"] += 1
                continue
            if c.flip and rng.random() < c.flip:
                byte ^= 1 << rng.randrange(8)
                self.counts["flipped"] += 1
            out.append(byte)
            if c.duplicate and rng.random() < c.duplicate:
                out.append(byte)
                self.counts["duplicated"] += 1
        return bytes(out)


class Relay:
    """Two ptys joined back to back; ``robot_path`` for the robot, ``pc_path`` for the runtime."""

    def __init__(
        self,
        to_pc: FaultConfig | None = None,
        to_robot: FaultConfig | None = None,
        *,
        seed: int = 0,
        tx_limit: int = 1 << 16,
    ) -> None:
        rng = random.Random(seed)
        self.faults = {
            Direction.TO_PC: Faults(to_pc or FaultConfig(), random.Random(rng.random())),
            Direction.TO_ROBOT: Faults(to_robot or FaultConfig(), random.Random(rng.random())),
        }
        self.cut: set[Direction] = set()
        """Directions currently dropping everything."""
        self.forwarded: Counter[Direction] = Counter()
        self._robot = PtyEndpoint(lambda d: self._relay(Direction.TO_PC, d), tx_limit)
        self._pc = PtyEndpoint(lambda d: self._relay(Direction.TO_ROBOT, d), tx_limit)
        self.robot_path = self._robot.path
        self.pc_path = self._pc.path

    def _relay(self, direction: Direction, data: bytes) -> None:
        if direction in self.cut:
            return
        data = self.faults[direction].apply(data)
        self.forwarded[direction] += len(data)
        self.inject(direction, data)

    def inject(self, direction: Direction, data: bytes) -> None:
        """Deliver hand-made bytes as if they came down the wire (ignores ``cut``)."""
        (self._pc if direction is Direction.TO_PC else self._robot).write(data)

    def close(self) -> None:
        self._robot.close()
        self._pc.close()


async def _main(faults: FaultConfig, seed: int) -> None:
    relay = Relay(faults, faults, seed=seed)
    print(f"robot side: {relay.robot_path}\nPC side:    {relay.pc_path}", flush=True)
    print(
        f"run: pathfinder emulate --port {relay.robot_path}  and  "
        f"pathfinder serve --serial {relay.pc_path}",
        flush=True,
    )
    try:
        await asyncio.Event().wait()
    finally:
        relay.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pathfinder.link.relay", description=__doc__)
    for name in ("drop", "insert", "duplicate", "flip"):
        parser.add_argument(f"--{name}", type=float, default=0.0, help=f"per-byte {name} chance")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        faults = FaultConfig(
            drop=args.drop, insert=args.insert, duplicate=args.duplicate, flip=args.flip
        )
    except ValidationError as exc:
        parser.error(f"fault chances must lie in 0…1: {exc.errors()[0]['msg']}")
    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(_main(faults, args.seed))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
