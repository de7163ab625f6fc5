"""Replays the attacks of issue 11 against a live ``pathfinder serve`` and prints what they cost.

For each checkout given with ``--repo`` (default: this one) and each attack, a
fresh server is started on a free loopback port with a simulated run going at
``--speed``; its soft open-file limit is set to 1024 first, as on a default
Linux login, so the connection attack means the same on every machine.  While
the attack runs a WebSocket client timestamps every ``arbiter`` message (one
per control cycle); a second pass on a fresh server repeats the attack while
e-stops are pressed every ``--estop-every`` seconds (the first one ends the
run, which is why the gap is measured in a pass of its own).  Printed per attack:

* status   - the HTTP status of the attack request (or what the server did)
* RSS MB   - the server's peak resident memory (VmHWM) over the attack
* gap ms   - the largest wall-clock gap between two control cycles seen on the stream
             while the attack ran
* e-stop ms - the slowest answer to ``POST /api/estop`` while the attack ran
             ("timeout": at least one went unanswered for ``--attack-timeout``)

Every loop is bounded and every wait has a timeout; a server that does not
answer within ``--attack-timeout`` is killed and reported as such.  Compare
before and after in one run::

    git worktree add /tmp/old 8db30d8
    python benchmarks/bench_abuse.py --repo /tmp/old --repo .
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import json
import os
import platform
import resource
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from websockets.sync.client import connect as ws_connect

HOST = "127.0.0.1"
NOFILE_SOFT = 1024


@dataclass
class Result:
    status: str = "-"
    rss_mb: float = 0.0
    gap_ms: float = 0.0
    estop_ms: float | None = None
    note: str = ""


@dataclass
class Server:
    repo: Path
    speed: float
    port: int = 0
    proc: subprocess.Popen[bytes] | None = None
    workdir: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="abuse-")))

    def start(self) -> None:
        with socket.socket() as s:
            s.bind((HOST, 0))
            self.port = s.getsockname()[1]
        env = {**os.environ, "PYTHONPATH": str(self.repo)}

        def limit_files() -> None:
            _soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
            resource.setrlimit(resource.RLIMIT_NOFILE, (min(NOFILE_SOFT, hard), hard))

        cmd = [sys.executable, "-m", "pathfinder", "serve", "--port", str(self.port)]
        cmd += ["--speed", str(self.speed), "--runs-dir", str(self.workdir / "runs")]
        self.proc = subprocess.Popen(
            cmd,
            cwd=self.workdir,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=open(self.workdir / "server.log", "wb"),  # noqa: SIM115
            preexec_fn=limit_files,
        )
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            with contextlib.suppress(OSError):
                if request("GET", self.url("/api/state"), timeout=1)[0] == 200:
                    return
            time.sleep(0.1)
        raise RuntimeError(f"the server from {self.repo} did not start")

    def url(self, path: str) -> str:
        return f"http://{HOST}:{self.port}{path}"

    def peak_rss_mb(self) -> float:
        assert self.proc is not None
        with contextlib.suppress(OSError):
            for line in Path(f"/proc/{self.proc.pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
        return float("nan")

    def log_bytes(self) -> int:
        return (self.workdir / "server.log").stat().st_size

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)


def request(
    method: str, url: str, body: bytes | None = None, timeout: float = 10.0
) -> tuple[int, bytes]:
    headers = {"Content-Type": "application/json"} if body is not None else {}
    req = urllib.request.Request(url, data=body, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()[:200]


def raw_request(
    server: Server, method: str, path: str, body: bytes, timeout: float
) -> tuple[str, int]:
    """Send a request over a plain socket and read the answer even if the server answers
    before the body is sent (a 413 with ``Connection: close``); returns (status, bytes)."""
    head = (
        f"{method} {path} HTTP/1.1\r\nHost: {HOST}:{server.port}\r\n"
        f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n"
        "Connection: close\r\n\r\n"
    ).encode()
    answer = b""
    with socket.create_connection((HOST, server.port), timeout=timeout) as sock:
        with contextlib.suppress(OSError):  # refused mid-body: the answer is already waiting
            sock.sendall(head + body)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                chunk = sock.recv(1 << 20)
            except OSError:  # a timeout or a reset ends the answer
                break
            if not chunk:
                break
            answer += chunk
    if not answer:
        return "no answer", 0
    return answer.split(b" ", 2)[1].decode(), len(answer)


class CycleWatch:
    """Timestamps every arbiter message on the stream; the largest gap is the loop's stall."""

    def __init__(self, server: Server) -> None:
        self.server = server
        self.arrivals: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> CycleWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5)

    def _run(self) -> None:
        uri = f"ws://{HOST}:{self.server.port}/api/stream"
        with (
            contextlib.suppress(Exception),
            ws_connect(uri, subprotocols=["pathfinder.v1"], open_timeout=10) as ws,
        ):
            while not self._stop.is_set():
                try:
                    frame = ws.recv(timeout=0.5)
                except TimeoutError:
                    continue
                now = time.monotonic()
                for message in json.loads(frame):
                    if message.get("type") == "arbiter":
                        self.arrivals.append(now)

    def largest_gap_ms(self, start: float, end: float) -> float:
        times = [t for t in self.arrivals if start <= t <= end]
        edges = [start, *times, end]
        return max(b - a for a, b in itertools.pairwise(edges)) * 1000


def timed_estop(server: Server, timeout: float) -> float | None:
    started = time.perf_counter()
    try:
        status, _ = request("POST", server.url("/api/estop"), timeout=timeout)
    except OSError:
        return None
    return (time.perf_counter() - started) * 1000 if status == 200 else None


# -- the attacks ---------------------------------------------------------------------------


def _in_thread(fn: Callable[[], str]) -> tuple[threading.Thread, list[str]]:
    out: list[str] = []

    def run() -> None:
        try:
            out.append(fn())
        except Exception as exc:  # the attack's own failure is its result
            out.append(type(exc).__name__)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, out


def body_attack(path: str, method: str, body: Callable[[], bytes]) -> Callable[..., str]:
    def attack(server: Server, timeout: float) -> Iterator[str]:
        data = body()  # built before the measurement starts: it would stall the watcher

        def send() -> str:
            status, size = raw_request(server, method, path, data, timeout)
            return f"{status} ({size / 1024:.0f} kB answer)"

        def steps() -> Iterator[str]:
            thread, out = _in_thread(send)
            yield "running"
            thread.join(timeout)
            yield out[0] if out else f"no answer in {timeout:g} s"

        return steps()

    return attack


def lab(height: str) -> bytes:
    text = f'<Lab Width="2" Height="{height}"><Target X="1" Y="1" Radius="1"/></Lab>'
    grid = '<Grid><Position X="1" Y="1" Dir="0"/></Grid>'
    return json.dumps({"name": "big", "format": "xml", "text": text, "grid": grid}).encode()


def text_maze(side: int) -> bytes:
    rows = ["o" + "---o" * side]
    for y in range(side):
        cells = "|" + "".join(" G " + (" " if x < side - 1 else "|") for x in range(side))
        rows.append(cells if y == 0 else cells.replace("G", " "))
        rows.append("o" + ("---o" if y == side - 1 else "   o") * side)
    return json.dumps({"name": f"m{side}", "text": "\n".join(rows) + "\n"}).encode()


def big_sim_body(megabytes: int) -> bytes:
    pad = "x" * (megabytes * 1024 * 1024)
    return json.dumps({"maze": pad, "seed": 1, "noise": "none", "speed": 1.0}).encode()


def half_open(count: int, hold_s: float) -> Callable[..., Iterator[str]]:
    def attack(server: Server, timeout: float) -> Iterator[str]:
        socks: list[socket.socket] = []
        refused = 0
        log_before = server.log_bytes()
        for _ in range(count):
            try:
                s = socket.create_connection((HOST, server.port), timeout=2)
                s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # never finished
                socks.append(s)
            except OSError:
                refused += 1
        yield "running"
        time.sleep(hold_s)
        closed = 0
        for s in socks:
            s.settimeout(0)
            try:
                closed += s.recv(1) == b""
            except BlockingIOError:
                pass
            except OSError:
                closed += 1
            s.close()
        logged = (server.log_bytes() - log_before) / 1024
        yield f"{len(socks)} held, {closed} closed by server, log +{logged:.0f} kB"

    return attack


def idle(seconds: float) -> Iterator[str]:
    yield "running"
    time.sleep(seconds)
    yield "-"


ATTACKS: dict[str, Callable[..., Iterator[str]]] = {
    "idle (no attack)": lambda server, timeout: idle(2.0),
    "lab Height=4e7": body_attack("/api/mazes", "POST", lambda: lab("4e7")),
    "lab Height=1e308": body_attack("/api/mazes", "POST", lambda: lab("1e308")),
    "349x349 text maze": body_attack("/api/mazes", "POST", lambda: text_maze(349)),
    "100 MB PUT /api/sim": body_attack("/api/sim", "PUT", lambda: big_sim_body(100)),
    "1100 half-open conns": half_open(1100, 3.0),
}


def _fresh(repo: Path, args: argparse.Namespace) -> Server:
    server = Server(repo, args.speed)
    server.start()
    request("POST", server.url("/api/run/start"))
    return server


def measure_gap(repo: Path, name: str, args: argparse.Namespace, result: Result) -> None:
    """Pass 1: the attack alone; the stream shows every control cycle until it is over."""
    server = _fresh(repo, args)
    try:
        with CycleWatch(server) as watch:
            steps = ATTACKS[name](server, args.attack_timeout)
            time.sleep(1.0)  # the stream is live and the run has settled
            start = time.monotonic()
            next(steps)
            result.status = next(steps)
            result.gap_ms = watch.largest_gap_ms(start, time.monotonic())
        result.rss_mb = server.peak_rss_mb()
        if server.proc is not None and server.proc.poll() is not None:
            result.note = f"server exited {server.proc.returncode}"
    finally:
        server.stop()


def measure_estop(repo: Path, name: str, args: argparse.Namespace, result: Result) -> None:
    """Pass 2: the same attack with an e-stop every ``--estop-every`` s; the slowest answer."""
    server = _fresh(repo, args)
    latencies: list[float | None] = []
    done = threading.Event()

    def press() -> None:
        while not done.is_set() and len(latencies) < 100:
            latencies.append(timed_estop(server, args.attack_timeout))
            done.wait(args.estop_every)

    try:
        steps = ATTACKS[name](server, args.attack_timeout)
        time.sleep(0.5)
        next(steps)
        presser = threading.Thread(target=press, daemon=True)
        presser.start()
        next(steps)
        done.set()
        presser.join(args.attack_timeout + 1)
    finally:
        server.stop()
    answered = [x for x in latencies if x is not None]
    result.estop_ms = None if len(answered) < len(latencies) or not answered else max(answered)


def run_attack(repo: Path, name: str, args: argparse.Namespace) -> Result:
    result = Result()
    try:
        measure_gap(repo, name, args, result)
        measure_estop(repo, name, args, result)
    except Exception as exc:
        result.note = f"{type(exc).__name__}: {exc}"
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--repo",
        action="append",
        type=Path,
        help="checkout to run the server from (repeat to compare; default: this one)",
    )
    parser.add_argument("--speed", type=float, default=2.0, help="simulated run speed")
    parser.add_argument("--attack-timeout", type=float, default=12.0, help="seconds per attack")
    parser.add_argument("--only", action="append", help="run only attacks containing this text")
    parser.add_argument(
        "--estop-every", type=float, default=0.2, help="seconds between e-stops in pass 2"
    )
    args = parser.parse_args()
    repos = [r.resolve() for r in (args.repo or [Path(__file__).resolve().parent.parent])]
    names = [n for n in ATTACKS if not args.only or any(o in n for o in args.only)]
    print(
        f"# bench_abuse: {platform.node()}, {os.cpu_count()} cores, {platform.python_version()}, "
        f"speed x{args.speed:g}, server soft NOFILE {NOFILE_SOFT}"
    )
    results = {(r, n): run_attack(r, n, args) for n in names for r in repos}
    head = (
        f"{'attack':<22} {'server':<16} {'status':<40} {'RSS MB':>7} {'gap ms':>8} {'e-stop ms':>9}"
    )
    print(head)
    print("-" * len(head))
    for name in names:
        for repo in repos:
            res = results[(repo, name)]
            estop = "timeout" if res.estop_ms is None else f"{res.estop_ms:.0f}"
            status = (res.status + (f" [{res.note}]" if res.note else ""))[:40]
            print(
                f"{name:<22} {repo.name[:16]:<16} {status:<40} {res.rss_mb:>7.0f} "
                f"{res.gap_ms:>8.0f} {estop:>9}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
