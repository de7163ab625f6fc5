"""How fast the serial link is, and what latency it adds over the in-process simulator.

Run: ``python benchmarks/bench_link.py [--seconds S] [--samples N]``.

* codec: SENSORS frames encoded and decoded per second, pure Python;
* pty throughput: SENSORS frames per second a ``SerialConnection`` decodes
  end to end when a robot floods a pseudo-terminal (a pty has no baud limit;
  the 115200 8N1 wire limit is printed beside it);
* sensor-to-motor latency: from the robot writing SENSORS to it receiving the
  MOTORS answer of a runtime that answers at once — emulated firmware over a
  pty versus ``SimConnection`` in process, side by side.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import time
from collections.abc import Callable

from bench_support import machine

from pathfinder.clock import ManualClock, MonotonicClock
from pathfinder.config import NoiseConfig, SimConfig
from pathfinder.link.codec import Decoder, encode
from pathfinder.link.endpoints import PtyEndpoint
from pathfinder.link.firmware import Firmware
from pathfinder.link.serial_connection import SerialConnection
from pathfinder.link.wire_messages import CommandAck, CommandMsg, Hello, HelloAck, Sensors
from pathfinder.maze.files import resolve_maze
from pathfinder.sim.connection import SimConnection
from pathfinder.sim.robot import SimRobot

SAMPLE = Sensors(123456, 700, 698, 694, 31, 344, -1, -11, 1361, 1354, 1, 112)
WIRE_BAUD = 115200
MAZE = resolve_maze(None)
SIM = SimConfig(noise=NoiseConfig.preset("none"))


def bench_codec(seconds: float) -> tuple[float, float]:
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for seq in range(256):
            encode(SAMPLE, seq)
        n += 256
    enc = n / (time.perf_counter() - start)
    stream = b"".join(encode(SAMPLE, i % 256) for i in range(20000))
    d, n, start = Decoder(), 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        n += len(d.feed(stream))
    return enc, n / (time.perf_counter() - start)


async def bench_pty_throughput(seconds: float) -> float:
    """Only the PC side is measured: a bare pty answers the handshake, then floods SENSORS."""
    batch = b"".join(encode(SAMPLE, i % 256) for i in range(64))
    answers = Decoder()

    def reply(data: bytes) -> None:
        for m in answers.feed(data):
            if isinstance(m, Hello):
                robot.write(encode(HelloAck(1, 1, 1, 40), 0))
            elif isinstance(m, CommandMsg):
                robot.write(encode(CommandAck(m.cmd_id, 0), 1))

    robot = PtyEndpoint(reply, tx_limit=1 << 16)
    conn = SerialConnection(robot.path)
    await conn.connect()

    async def flood() -> None:
        while True:
            if robot.pending < len(batch) * 4:
                robot.write(batch)
            await asyncio.sleep(0)

    producer = asyncio.create_task(flood())
    start, got = time.perf_counter(), 0
    while time.perf_counter() - start < seconds:
        await conn.read_frame()
        got += 1
    decoded = conn.status().counters["rx_ok"]
    rate = decoded / (time.perf_counter() - start)
    producer.cancel()
    await conn.close()
    robot.close()
    return rate


async def bench_serial_latency(samples: int) -> list[float]:
    """Firmware over a pty; the next SENSORS goes out as soon as the MOTORS answer arrived."""
    clock = ManualClock()
    robot = SimRobot(MAZE, SIM, seed=1)
    arrived = asyncio.Event()
    sent_at: list[float] = []
    latencies: list[float] = []
    endpoint: PtyEndpoint | None = None
    fw = Firmware(robot, clock, lambda data: endpoint.write(data) if endpoint else None)

    def on_data(data: bytes) -> None:
        before = fw.received["Motors"]
        fw.feed(data)
        if fw.received["Motors"] > before and len(latencies) < len(sent_at):
            latencies.append(time.perf_counter() - sent_at[-1])
            arrived.set()

    endpoint = PtyEndpoint(on_data, tx_limit=1 << 16)
    conn = SerialConnection(endpoint.path, clock=MonotonicClock())
    await conn.connect()

    async def runtime() -> None:
        while True:
            await conn.read_frame()
            await conn.send_motors(10, 10)

    answerer = asyncio.create_task(runtime())
    for _ in range(samples):
        arrived.clear()
        clock.advance(robot.cycle_ms / 1000)
        sent_at.append(time.perf_counter())
        fw.tick()
        await asyncio.wait_for(arrived.wait(), 2)
    answerer.cancel()
    await conn.close()
    endpoint.close()
    return latencies


async def bench_sim_latency(samples: int) -> list[float]:
    robot = SimRobot(MAZE, SIM, seed=1)
    stamps: list[float] = []
    latencies: list[float] = []
    step, set_motors = robot.step, robot.set_motors

    def timed_step() -> object:
        frame = step()
        stamps.append(time.perf_counter())
        return frame

    def timed_set(left: int, right: int, ttl_ms: int) -> None:
        if stamps:
            latencies.append(time.perf_counter() - stamps[-1])
        set_motors(left, right, ttl_ms)

    robot.step = timed_step  # type: ignore[method-assign]
    robot.set_motors = timed_set  # type: ignore[method-assign]
    conn = SimConnection(robot, ManualClock(), mode="lockstep")
    await conn.connect()
    for _ in range(samples + 1):
        await conn.read_frame()
        await conn.send_motors(10, 10)
    await conn.close()
    return latencies


def describe(
    name: str, xs: list[float], scale: Callable[[float], float] = lambda s: s * 1e6
) -> str:
    xs = sorted(xs)
    p = lambda q: scale(xs[min(len(xs) - 1, int(q * len(xs)))])  # noqa: E731
    return (
        f"  {name:<28} median {p(0.5):8.1f} µs   p95 {p(0.95):8.1f} µs   "
        f"p99 {p(0.99):8.1f} µs   mean {scale(statistics.fmean(xs)):8.1f} µs  (n={len(xs)})"
    )


async def main(seconds: float, samples: int) -> None:
    print(f"machine: {machine()}")
    enc, dec = bench_codec(seconds)
    frame_len = len(encode(SAMPLE, 0))
    print(f"codec:   encode {enc:,.0f} SENSORS frames/s, decode {dec:,.0f} frames/s")
    print(f"         ({frame_len} bytes a frame, pure Python)")
    rate = await bench_pty_throughput(seconds)
    wire = WIRE_BAUD / 10 / frame_len
    print(f"pty:     {rate:,.0f} SENSORS frames/s decoded end to end by SerialConnection")
    print(f"         (a {WIRE_BAUD} 8N1 wire carries at most {wire:,.0f}; the robot sends 25/s)")
    serial = await bench_serial_latency(samples)
    sim = await bench_sim_latency(samples)
    print("sensor-to-motor latency, runtime answering at once:")
    print(describe("serial (emulator over pty)", serial))
    print(describe("in-process SimConnection", sim))
    added = statistics.median(serial) - statistics.median(sim)
    print(
        f"  added by the serial path: {added * 1e6:,.0f} µs median (plus wire time on real UART:"
        f" {(frame_len + 10) * 10 / WIRE_BAUD * 1e3:.1f} ms for SENSORS + MOTORS at {WIRE_BAUD})"
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seconds", type=float, default=2.0, help="duration of each rate test")
    parser.add_argument("--samples", type=int, default=2000, help="latency samples per path")
    args = parser.parse_args()
    asyncio.run(main(args.seconds, args.samples))
