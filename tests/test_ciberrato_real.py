"""Opt-in: our client against a real CiberRato simulator, and our emulator against it.

Set ``CIBERRATO_SIMULATOR`` to the built ``simulator`` binary (the CiberRato tools
are GPL and are never fetched or built by this project).  The lab, grid and
parameter files come from ``CIBERRATO_LAB``, ``CIBERRATO_GRID`` and
``CIBERRATO_PARAM``, or else from ``Labs/PathFinder`` next to the binary
(``pathFinderDefault_lab.xml``, ``pathGrid0.xml``, ``PathFinderDefaultConfig.xml``).

With a parameter file whose noises are all 0 (and ``LineSensorTrueProb="1"``),
the emulator's Measures and poses are compared with the real ones, cycle by
cycle, for the same open-loop drive.
"""

from __future__ import annotations

import asyncio
import os
import signal
import socket
import subprocess
from collections.abc import AsyncIterator, Iterator
from pathlib import Path

import pytest
from ciberrato_support import OpenLoopRun, open_loop

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.emulator import Emulator, start_poses
from pathfinder.maze.files import load_maze
from pathfinder.testing.ciberrato_runs import run_against

CYCLES = 150


def _discover(env: str, name: str, binary: Path) -> Path:
    given = os.environ.get(env)
    if given:
        return Path(given)
    for folder in (binary.parent, *binary.parents):
        candidate = folder / "Labs" / "PathFinder" / name
        if candidate.is_file():
            return candidate
    pytest.skip(f"{env} is not set and no Labs/PathFinder/{name} was found next to {binary}")


@pytest.fixture(scope="module")
def files() -> dict[str, Path]:
    raw = os.environ.get("CIBERRATO_SIMULATOR")
    if not raw:
        pytest.skip("set CIBERRATO_SIMULATOR to a built CiberRato simulator binary to run these")
    binary = Path(raw)
    if not binary.is_file():
        pytest.skip(f"CIBERRATO_SIMULATOR={raw} is not a file")
    return {
        "binary": binary,
        "lab": _discover("CIBERRATO_LAB", "pathFinderDefault_lab.xml", binary),
        "grid": _discover("CIBERRATO_GRID", "pathGrid0.xml", binary),
        "param": _discover("CIBERRATO_PARAM", "PathFinderDefaultConfig.xml", binary),
    }


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def simulator(files: dict[str, Path]) -> Iterator[int]:
    port = _free_udp_port()
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    process = subprocess.Popen(
        [
            str(files["binary"].resolve()),
            "--port",
            str(port),
            "--param",
            str(files["param"].resolve()),
            "--lab",
            str(files["lab"].resolve()),
            "--grid",
            str(files["grid"].resolve()),
        ],
        cwd=files["binary"].parent,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        yield port
    finally:
        process.send_signal(signal.SIGTERM)  # it never exits by itself
        try:
            process.wait(5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


async def drive(port: int, run: OpenLoopRun) -> CiberRatoClient:
    config = ClientConfig(port=port, start_sim=True, register_timeout_s=15.0)
    client = CiberRatoClient(config, status_sink=run.record)
    await client.open()
    assert client.parameters is not None
    budget = 20.0 + 3 * CYCLES * client.parameters.cycle_time / 1000.0
    try:
        async with asyncio.timeout(budget):
            await open_loop(client, CYCLES, run)
    except TimeoutError:
        pytest.fail(
            f"{CYCLES} cycles did not pass in {budget:.0f} s: last Time {client.last_time}, "
            f"{client.stats}, viewer status {client.status}"
        )
    for _ in range(100):  # the viewer's status for the last cycle follows its Measures
        if CYCLES in run.statuses:
            break
        await asyncio.sleep(0.01)
    return client


async def test_registration_start_measures_and_motion(simulator: int) -> None:
    run = OpenLoopRun()
    client = await drive(simulator, run)
    client.close()
    assert client.parameters is not None and client.parameters.sim_time > CYCLES
    assert client.robot_address is not None and client.robot_address[1] != simulator
    assert set(range(1, CYCLES + 1)) <= set(run.measures)  # no cycle missed
    assert client.stats.garbage == 0 and client.stats.missed_cycles == 0
    start, moved = run.statuses[0], run.statuses[39]
    assert moved.x - start.x > 2.5  # 39 cycles at 0.1 with the motor lag: about 3.8


@pytest.fixture
async def twin(files: dict[str, Path]) -> AsyncIterator[Emulator]:
    maze = load_maze(files["lab"], files["grid"])
    config = EmulatorConfig(port=0, lockstep=True).without_noise()
    emu = Emulator(maze, config, poses=start_poses(maze, files["grid"]))
    await emu.open()
    task = asyncio.create_task(emu.run())
    yield emu
    task.cancel()
    emu.close()


async def test_the_emulator_matches_the_real_simulator_without_noise(
    simulator: int, twin: Emulator
) -> None:
    real_run, our_run = OpenLoopRun(), OpenLoopRun()
    real = await drive(simulator, real_run)
    real.close()
    p = real.parameters
    assert p is not None
    if p.motors_noise or p.obstacle_noise or p.compass_noise:
        pytest.skip("the comparison needs a CIBERRATO_PARAM file with all noises 0")
    ours = await drive(twin.port, our_run)
    ours.close()
    pose_diff = ir_diff = compass_diff = 0.0
    first_collision = None
    for t in range(1, CYCLES + 1):
        r, o = real_run.measures[t], our_run.measures[t]
        if first_collision is None and (r.collision or o.collision):
            first_collision = t
        rs, os_ = real_run.statuses[t], our_run.statuses[t]
        pose_diff = max(pose_diff, abs(rs.x - os_.x), abs(rs.y - os_.y))
        ir_diff = max(ir_diff, *(abs(a - b) for a, b in zip(r.ir, o.ir, strict=True)))
        assert r.compass is not None and o.compass is not None
        compass_diff = max(compass_diff, abs(r.compass - o.compass))
        assert r.collision == o.collision, f"cycle {t}: collision {r.collision} vs {o.collision}"
        assert r.ground == o.ground, f"cycle {t}"
    print(
        f"\nreal vs emulator over {CYCLES} cycles: max |pose| {pose_diff:.2e}, max |IR| "
        f"{ir_diff:.2f}, max |compass| {compass_diff:.0f}, first collision {first_collision}"
    )
    assert pose_diff < 1e-3
    assert ir_diff <= 0.1 + 1e-9  # at most one rounding step
    assert compass_diff <= 1


async def test_the_agent_finds_the_target_and_comes_home_in_the_real_simulator(
    simulator: int, files: dict[str, Path]
) -> None:
    """``pathfinder run --ciberrato --start-sim`` as a competitor runs it, start frame."""
    maze = load_maze(files["lab"], files["grid"])
    run = await asyncio.wait_for(run_against(simulator, maze), timeout=400)
    s, c = run.summary, run.summary["ciberrato"]
    print(
        f"\nreal simulator: {s['outcome']}, {c['cycles']} of {c['sim_time']} cycles, score "
        f"{c['score']}, collisions {c['collisions']}, return {s['return_cells']} cells, "
        f"dead reckoning off by {run.dead_reckoning_error_m * 100:.1f} cm"
    )
    assert s["outcome"] == "home"
    assert s["return_cells"] == maze.shortest_return_length()
    sent = run.connection.leds_sent
    assert sent["visiting"] is not None and sent["returning"] is not None
    assert sent["visiting"] < sent["returning"] < sent["end"]
    assert c["collisions"] <= 1 and c["cycles"] < c["sim_time"]
