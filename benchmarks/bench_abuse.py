"""Replays the attacks of issues 11 and 26 against a live ``pathfinder serve`` and prints what
they cost; ``--ciberrato`` also replays issue 26's against ``pathfinder emulate --ciberrato``.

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
             while the attack ran (over at least ``MIN_WINDOW_S``, 2 s, from its start)
* e-stop ms - the slowest answer to ``POST /api/estop`` while the attack ran
             ("timeout": at least one went unanswered for ``--attack-timeout``)
* cyc/s    - control cycles per robot second seen on the stream while the attack ran
             (the controller runs 25)
* fds      - the server's most open file descriptors, sampled every 0.1 s

The CiberRato server's table (``--ciberrato``): per checkout, a fresh emulator
(soft NOFILE 1024, 50 ms cycles) takes 1,100 refused registrations and 900
viewers from their own sockets; printed are its open files after each, whether
a robot can still register, and the Measures per second that robot then gets
(20 expected).

Every loop is bounded and every wait has a timeout; a server that does not
answer within ``--attack-timeout`` is killed and reported as such.  Compare
before and after in one run::

    python benchmarks/bench_abuse.py --baseline 069552f --ciberrato

(``--baseline REF`` makes a detached worktree of REF, see ``bench_support``;
``--repo PATH`` adds any checkout.)
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import contextlib
import itertools
import json
import os
import platform
import resource
import shutil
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
MIN_WINDOW_S = 2.0  # the gap and the control rate are taken over at least this long


@dataclass
class Result:
    status: str = "-"
    rss_mb: float = 0.0
    gap_ms: float = 0.0
    estop_ms: float | None = None
    cycles_per_s: float = 0.0
    fds: int = 0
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

    def open_fds(self) -> int:
        assert self.proc is not None
        try:
            return len(os.listdir(f"/proc/{self.proc.pid}/fd"))
        except OSError:
            return 0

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
        # the log and the recordings are read while the server runs; none outlive it
        shutil.rmtree(self.workdir, ignore_errors=True)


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

    def cycles_per_robot_s(self, start: float, end: float, speed: float) -> float:
        count = sum(1 for t in self.arrivals if start <= t <= end)
        return count / max(end - start, 1e-9) / speed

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


def _raise_own_file_limit() -> None:
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < hard:
        resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


def ws_never_read(count: int, hold_s: float) -> Callable[..., Iterator[str]]:
    """WebSocket upgrades whose streams are never read (issue 26, Major 1)."""

    def attack(server: Server, timeout: float) -> Iterator[str]:
        _raise_own_file_limit()
        socks: list[socket.socket] = []
        refused = 0
        for _ in range(count):
            try:
                s = socket.create_connection((HOST, server.port), timeout=2)
                s.sendall(
                    f"GET /api/stream HTTP/1.1\r\nHost: {HOST}:{server.port}\r\n"
                    "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                    f"Sec-WebSocket-Key: {base64.b64encode(os.urandom(16)).decode()}\r\n"
                    "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: pathfinder.v1\r\n"
                    "\r\n".encode()
                )
                socks.append(s)
            except OSError:
                refused += 1
        yield "running"
        time.sleep(hold_s)
        upgraded = busy = 0
        for s in socks:
            s.settimeout(0)
            with contextlib.suppress(OSError):
                head = s.recv(12)
                upgraded += head == b"HTTP/1.1 101"
                busy += head == b"HTTP/1.1 503"
            s.close()
        return_note = f", {refused} not connected" if refused else ""
        yield f"{upgraded} streams, {busy} 503{return_note}"

    return attack


def entity_bomb_lab() -> bytes:
    refs = "&e;" * ((240 * 1024 - 400) // 3)  # 240 kB expanding to about 20 M characters
    text = (
        f'<?xml version="1.0"?>\n<!DOCTYPE Lab [<!ENTITY e "{"A" * 240}">]>\n'
        f'<Lab Name="{refs}" Width="4" Height="2"><Target X="3" Y="1" Radius="1"/>'
        '<Row Pos="0" Pattern="      "/></Lab>\n'
    )
    grid = '<Grid><Position X="1" Y="1" Dir="0"/></Grid>'
    return json.dumps({"name": "bomb", "format": "xml", "text": text, "grid": grid}).encode()


def parallel_uploads(count: int) -> Callable[..., Iterator[str]]:
    """``count`` entity-bomb labs uploaded at once (issue 26, Major 2)."""

    def attack(server: Server, timeout: float) -> Iterator[str]:
        data = entity_bomb_lab()
        threads = [
            _in_thread(lambda: raw_request(server, "POST", "/api/mazes", data, timeout)[0])
            for _ in range(count)
        ]
        yield "running"
        for thread, _ in threads:
            thread.join(timeout)
        answers = [out[0] if out else "none" for _, out in threads]
        yield ", ".join(f"{answers.count(a)}x {a}" for a in sorted(set(answers)))

    return attack


def big_frames(seconds: float) -> Callable[..., Iterator[str]]:
    """A stream client sending 60 kB frames, compressed if the server agrees (the 440 MB)."""

    def attack(server: Server, timeout: float) -> Iterator[str]:
        frame = "x" * 60_000
        sent: list[int] = [0]

        def send() -> str:
            uri = f"ws://{HOST}:{server.port}/api/stream"
            try:
                with ws_connect(
                    uri, subprotocols=["pathfinder.v1"], compression="deflate", open_timeout=10
                ) as ws:  # type: ignore[arg-type]
                    end = time.monotonic() + seconds
                    while time.monotonic() < end:
                        ws.send(frame)
                        sent[0] += 1
                return f"{sent[0]} frames taken"
            except Exception as exc:
                code = getattr(getattr(exc, "rcvd", None), "code", None)
                return f"closed ({code}) after {sent[0]} frames"

        thread, out = _in_thread(send)
        yield "running"
        thread.join(seconds + timeout)
        yield out[0] if out else "no answer"

    return attack


def runs_dir_removed(wait_s: float) -> Callable[..., Iterator[str]]:
    """The runs directory deleted mid-run (issue 26, Major 4): is it reported?"""

    def attack(server: Server, timeout: float) -> Iterator[str]:
        shutil.rmtree(server.workdir / "runs", ignore_errors=True)
        yield "running"
        deadline = time.monotonic() + wait_s
        error = None
        while time.monotonic() < deadline and error is None:
            with contextlib.suppress(OSError, ValueError):
                error = json.loads(request("GET", server.url("/api/state"), timeout=5)[1]).get(
                    "recording_error"
                )
            time.sleep(0.1)
        yield "reported" if error else f"silent for {wait_s:g} s"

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
    "2000 streams unread": ws_never_read(2000, 3.0),
    "6 entity-bomb labs": parallel_uploads(6),
    "60 kB frames 3 s": big_frames(3.0),
    "runs dir removed": runs_dir_removed(4.0),
}


def _fresh(repo: Path, args: argparse.Namespace) -> Server:
    server = Server(repo, args.speed)
    server.start()
    request("POST", server.url("/api/run/start"))
    return server


def measure_gap(repo: Path, name: str, args: argparse.Namespace, result: Result) -> None:
    """Pass 1: the attack alone; the stream shows every control cycle until it is over."""
    server = _fresh(repo, args)
    peak = [server.open_fds()]
    sampling = threading.Event()

    def sample() -> None:
        while not sampling.wait(0.1):
            peak[0] = max(peak[0], server.open_fds())

    sampler = threading.Thread(target=sample, daemon=True)
    try:
        with CycleWatch(server) as watch:
            steps = ATTACKS[name](server, args.attack_timeout)
            time.sleep(1.0)  # the stream is live and the run has settled
            sampler.start()
            start = time.monotonic()
            next(steps)
            result.status = next(steps)
            time.sleep(max(0.0, start + MIN_WINDOW_S - time.monotonic()))
            end = time.monotonic()
            result.gap_ms = watch.largest_gap_ms(start, end)
            result.cycles_per_s = watch.cycles_per_robot_s(start, end, args.speed)
        sampling.set()
        sampler.join(2)
        result.fds = peak[0]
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


# -- the CiberRato server (issue 26, Major 3) --------------------------------------------------


def _start_emulator(repo: Path, workdir: Path) -> tuple[subprocess.Popen[bytes], int]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((HOST, 0))
        port = s.getsockname()[1]

    def limit_files() -> None:
        _soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(NOFILE_SOFT, hard), hard))

    cmd = [sys.executable, "-m", "pathfinder", "emulate", "--ciberrato", "--maze", "lab-8x8.xml"]
    cmd += ["--port", str(port), "--cycle-ms", "50", "--sim-time", "100000"]
    proc = subprocess.Popen(
        cmd,
        cwd=workdir,
        env={**os.environ, "PYTHONPATH": str(repo)},
        stdout=subprocess.PIPE,
        stderr=open(workdir / "emulator.log", "wb"),  # noqa: SIM115
        preexec_fn=limit_files,
    )
    assert proc.stdout is not None
    proc.stdout.readline()  # "CiberRato simulator on ..." once it listens
    return proc, port


class _Probe(asyncio.DatagramProtocol):
    def __init__(self) -> None:
        self.got: list[tuple[bytes, tuple[str, int]]] = []
        self.arrived = asyncio.Event()

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.got.append((data, addr))
        self.arrived.set()


async def _emulator_attack(port: int, fds: Callable[[], int]) -> dict[str, str]:
    loop = asyncio.get_running_loop()
    main = (HOST, port)
    out: dict[str, str] = {}
    attacker, _probe = await loop.create_datagram_endpoint(_Probe, local_addr=(HOST, 0))
    for _ in range(22):  # 1,100 refused registrations, in bursts a socket buffer holds
        for _ in range(50):
            attacker.sendto(b'<Robot Id="99" Name="x"/>', main)
        await asyncio.sleep(0.05)
    await asyncio.sleep(0.5)
    out["fds after 1100 refusals"] = str(fds())
    viewers = []
    for _ in range(900):
        transport, _ = await loop.create_datagram_endpoint(_Probe, local_addr=(HOST, 0))
        transport.sendto(b"<View/>", main)
        viewers.append(transport)
        if len(viewers) % 50 == 0:
            await asyncio.sleep(0.02)
    await asyncio.sleep(0.5)
    out["fds after 900 viewers"] = str(fds())
    robot, rp = await loop.create_datagram_endpoint(_Probe, local_addr=(HOST, 0))
    robot.sendto(b'<Robot Id="1" Name="legit"/>', main)
    try:
        await asyncio.wait_for(rp.arrived.wait(), 3)
        reply = rp.got[0][0]
        out["robot registers"] = "yes" if b'Status="Ok"' in reply else "refused"
    except TimeoutError:
        out["robot registers"] = "no answer"
    if out["robot registers"] == "yes":
        start = len(rp.got)
        await asyncio.sleep(2.0)
        out["Measures/s"] = f"{(len(rp.got) - start) / 2.0:.1f}"
    else:
        out["Measures/s"] = "-"
    for t in (attacker, robot, *viewers):
        t.close()
    return out


def ciberrato_table(repos: list[Path]) -> None:
    _raise_own_file_limit()
    rows: dict[Path, dict[str, str]] = {}
    for repo in repos:
        workdir = Path(tempfile.mkdtemp(prefix="abuse-cr-"))
        proc, port = _start_emulator(repo, workdir)

        def fds(pid: int = proc.pid) -> int:
            try:
                return len(os.listdir(f"/proc/{pid}/fd"))
            except OSError:
                return 0

        try:
            rows[repo] = asyncio.run(_emulator_attack(port, fds))
        finally:
            proc.terminate()
            proc.wait(5)
        rows[repo]["log kB"] = f"{(workdir / 'emulator.log').stat().st_size / 1024:.0f}"
        shutil.rmtree(workdir, ignore_errors=True)
    keys = list(next(iter(rows.values())))
    print(f"## CiberRato server (emulate --ciberrato, soft NOFILE {NOFILE_SOFT})")
    print(f"{'':<26}" + "".join(f"{r.name[:18]:>20}" for r in repos))
    for key in keys:
        print(f"{key:<26}" + "".join(f"{rows[r][key]:>20}" for r in repos))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--repo",
        action="append",
        type=Path,
        help="checkout to run the server from (repeat to compare; default: this one)",
    )
    parser.add_argument(
        "--baseline", metavar="REF", help="also measure this commit (a detached worktree)"
    )
    parser.add_argument(
        "--ciberrato", action="store_true", help="also attack `pathfinder emulate --ciberrato`"
    )
    parser.add_argument("--speed", type=float, default=2.0, help="simulated run speed")
    parser.add_argument("--attack-timeout", type=float, default=12.0, help="seconds per attack")
    parser.add_argument("--only", action="append", help="run only attacks containing this text")
    parser.add_argument(
        "--estop-every", type=float, default=0.2, help="seconds between e-stops in pass 2"
    )
    args = parser.parse_args()
    here = Path(__file__).resolve().parent.parent
    repos = [r.resolve() for r in (args.repo or [here])]
    if args.baseline:
        from bench_support import baseline_checkout

        repos.insert(0, baseline_checkout(here, args.baseline).path)
    names = [n for n in ATTACKS if not args.only or any(o in n for o in args.only)]
    print(
        f"# bench_abuse: {platform.node()}, {os.cpu_count()} cores, {platform.python_version()}, "
        f"speed x{args.speed:g}, server soft NOFILE {NOFILE_SOFT}"
    )
    results = {(r, n): run_attack(r, n, args) for n in names for r in repos}
    head = (
        f"{'attack':<22} {'server':<16} {'status':<40} {'RSS MB':>7} {'gap ms':>8} "
        f"{'e-stop ms':>9} {'cyc/s':>6} {'fds':>5}"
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
                f"{res.gap_ms:>8.0f} {estop:>9} {res.cycles_per_s:>6.1f} {res.fds:>5}"
            )
    if args.ciberrato:
        print()
        ciberrato_table(repos)
    return 0


if __name__ == "__main__":
    sys.exit(main())
