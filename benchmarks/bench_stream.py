"""Does watching the robot slow it down?  Control-cycle timing with 0 and N stream clients.

    python benchmarks/bench_stream.py [--speed 1] [--seconds 15] [--clients 20]

One process serves the dashboard (uvicorn + the real Controller + the real-time
simulator, exactly as ``pathfinder serve``) and drives one long run.  Phase A
measures with no stream client; phase B with N clients in a second process:
N-1 live WebSocket clients that read everything, and one raw-socket client
that completes the handshake and then never reads a byte (a frozen tab).

Method.  The control cycle ends when the slewer writes MOTORS and publishes
its ``motors`` message, so the wall time of each ``motors`` publish (hub
publish is synchronous; the timestamp is taken inside it) gives the cycle
period as the robot experiences it; its p99 is the jitter a slow dashboard
would add.  The slewer's own latencies (frame received -> MOTORS written)
are reported per phase too.  Each live client counts the ``sensors`` messages
it receives (one per cycle) over the phase: its rate must stay >= 20 Hz.
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import multiprocessing as mp
import socket
import statistics
import sys
import threading
import time
from typing import Any

import httpx
from bench_support import machine

from pathfinder.maze.files import load_builtin
from pathfinder.runtime.controller import Controller
from pathfinder.runtime.source import SimSource
from pathfinder.web.app import create_app


class PublishProbe:
    """Wall time of every ``motors`` publish, taken inside the synchronous hub publish."""

    def __init__(self, controller: Controller) -> None:
        self.times: list[float] = []
        hub = controller.hub
        original = hub.publish

        def publish(message: dict[str, Any]) -> None:
            if message.get("type") == "motors":
                self.times.append(time.perf_counter())
            original(message)

        hub.publish = publish  # type: ignore[method-assign]

    def window(self, start: float, end: float) -> list[float]:
        return [t for t in self.times if start <= t <= end]


def quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def period_stats(times: list[float]) -> dict[str, float]:
    gaps = [b - a for a, b in itertools.pairwise(times)]
    return {
        "cycles": len(gaps),
        "mean_ms": statistics.fmean(gaps) * 1e3,
        "p50_ms": quantile(gaps, 0.50) * 1e3,
        "p99_ms": quantile(gaps, 0.99) * 1e3,
        "max_ms": max(gaps) * 1e3,
    }


# -- the client process --------------------------------------------------------


async def _live_client(
    url: str, seconds: float, ready: asyncio.Event, go: asyncio.Event, counts: dict[str, float]
) -> None:
    from websockets.asyncio.client import connect

    async with connect(url, subprotocols=["pathfinder.v1"], max_size=None) as ws:  # type: ignore[list-item]
        ready.set()
        await go.wait()
        sensors = total = skipped = 0
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                raw = await asyncio.wait_for(ws.recv(), left)
            except TimeoutError:
                break
            for message in json.loads(raw):  # a frame is a JSON array of messages
                total += 1
                kind = message["type"]
                sensors += kind == "sensors"
                skipped += kind == "skipped"
        counts.update(sensors_hz=sensors / seconds, msgs_hz=total / seconds, skipped=skipped)


def _frozen_client(host: str, port: int) -> socket.socket:
    """Handshake, then never read: the kernel buffers fill and the server's send blocks."""
    sock = socket.create_connection((host, port))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.sendall(
        (
            f"GET /api/stream HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
            "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
            "Sec-WebSocket-Version: 13\r\n\r\n"
        ).encode()
    )
    return sock


def client_process(host: str, port: int, live: int, seconds: float, conn: Any) -> None:
    async def main() -> list[dict[str, float]]:
        url = f"ws://{host}:{port}/api/stream"
        readies = [asyncio.Event() for _ in range(live)]
        go = asyncio.Event()
        counts: list[dict[str, float]] = [{} for _ in range(live)]
        tasks = [
            asyncio.create_task(_live_client(url, seconds, r, go, c))
            for r, c in zip(readies, counts, strict=True)
        ]
        await asyncio.gather(*(r.wait() for r in readies))
        frozen = _frozen_client(host, port)
        conn.send("connected")
        conn.recv()  # the server side starts its clock
        go.set()
        await asyncio.gather(*tasks)
        frozen.close()
        return counts

    conn.send(asyncio.run(main()))


# -- the serving process -------------------------------------------------------


def serve(args: argparse.Namespace) -> tuple[Controller, str, int, Any]:
    import uvicorn

    source = SimSource(
        load_builtin(args.maze),
        seed=1,
        noise="default",
        mode="realtime",  # type: ignore[arg-type]
        speed=args.speed,
    )
    controller = Controller(source)
    probe = PublishProbe(controller)
    app = create_app(controller, runs_dir=args.runs_dir)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.05)
    return controller, "127.0.0.1", port, probe


def run(args: argparse.Namespace) -> int:
    controller, host, port, probe = serve(args)
    base = f"http://{host}:{port}"
    httpx.post(f"{base}/api/run/start").raise_for_status()
    time.sleep(args.warmup)
    session = controller.session
    assert session is not None and session.slewer is not None
    lat = session.slewer.latencies

    def phase(seconds: float) -> tuple[dict[str, float], list[float]]:
        first, start = len(lat), time.perf_counter()
        time.sleep(seconds)
        end = time.perf_counter()
        return period_stats(probe.window(start, end)), lat[first:]

    alone, lat_alone = phase(args.seconds)
    parent, child = mp.Pipe()
    proc = mp.get_context("spawn").Process(
        target=client_process, args=(host, port, args.clients - 1, args.seconds, child)
    )
    proc.start()
    assert parent.recv() == "connected"
    parent.send("go")
    watched, lat_watched = phase(args.seconds)
    clients = parent.recv()
    proc.join()
    state = controller.state.value
    httpx.post(f"{base}/api/run/stop")

    print(f"machine: {machine()}")
    print(
        f"run: {args.maze}, speed x{args.speed:g}, nominal cycle {40 / args.speed:.1f} ms, "
        f"{args.seconds:g} s per phase, run state at the end: {state}"
    )
    print(
        f"{'':24}{'cycles':>8}{'mean ms':>9}{'p50 ms':>8}{'p99 ms':>8}{'max ms':>8}"
        f"{'lat p99 ms':>11}"
    )
    for name, stats, lats in (
        ("0 clients", alone, lat_alone),
        (f"{args.clients} clients (1 frozen)", watched, lat_watched),
    ):
        print(
            f"{name:24}{stats['cycles']:>8}{stats['mean_ms']:>9.2f}{stats['p50_ms']:>8.2f}"
            f"{stats['p99_ms']:>8.2f}{stats['max_ms']:>8.2f}{quantile(lats, 0.99) * 1e3:>11.2f}"
        )
    rates = [c["sensors_hz"] for c in clients]
    print(
        f"live clients: {len(clients)}, sensors rate per client min {min(rates):.1f} Hz, "
        f"mean {statistics.fmean(rates):.1f} Hz; all messages per client mean "
        f"{statistics.fmean(c['msgs_hz'] for c in clients):.0f}/s; skipped notices "
        f"{sum(int(c['skipped']) for c in clients)}"
    )
    change = (watched["p99_ms"] - alone["p99_ms"]) / alone["p99_ms"] * 100
    ok_p99, ok_rate = abs(change) < 10, min(rates) >= 20
    print(
        f"p99 change {change:+.1f} % ({'ok' if ok_p99 else 'over'} the 10 % aim); "
        f"every live client >= 20 Hz: {'yes' if ok_rate else 'no'}"
    )
    return 0 if (ok_p99 and ok_rate) or not args.strict else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--speed", type=float, default=1.0, help="simulator speed factor (default 1)")
    p.add_argument("--seconds", type=float, default=15.0, help="length of each phase")
    p.add_argument("--warmup", type=float, default=2.0, help="seconds before measuring")
    p.add_argument("--clients", type=int, default=20, help="stream clients in phase B")
    p.add_argument("--maze", default="16x16-loops", help="a maze that takes long to explore")
    p.add_argument("--runs-dir", default="/tmp/pathfinder-bench-runs", help="recordings go here")
    p.add_argument("--strict", action="store_true", help="exit 1 when an aim is missed")
    args = p.parse_args()
    from pathlib import Path

    args.runs_dir = Path(args.runs_dir)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
