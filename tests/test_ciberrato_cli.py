"""``pathfinder emulate --ciberrato``: a CiberRato simulator our client can drive, from the CLI."""

from __future__ import annotations

import asyncio
import json
import re
import signal
import sys
from pathlib import Path

import pytest
from process_support import interruptible

from pathfinder.ciberrato.client import CiberRatoClient
from pathfinder.ciberrato.config import ClientConfig
from pathfinder.ciberrato.protocol import Actions
from pathfinder.cli import build_parser, main
from pathfinder.commands.emulate import ciberrato_config
from pathfinder.recording.facts import run_facts


async def test_the_cli_simulator_serves_a_builtin_lab_to_our_client() -> None:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", "emulate", "--ciberrato", "--port", "0",
        "--maze", "lab-8x8.xml", "--cycle-ms", "5", "--seed", "3",
        preexec_fn=interruptible, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    try:
        line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()  # type: ignore[union-attr]
        match = re.search(r"CiberRato simulator on 127\.0\.0\.1:(\d+) \(5 ms cycles\)", line)
        assert match, line
        detail = (await asyncio.wait_for(proc.stdout.readline(), 5)).decode()  # type: ignore[union-attr]
        assert "maze lab-8x8, 1 start position(s), seed 3" in detail, detail
        config = ClientConfig(port=int(match[1]), start_sim=True, register_timeout_s=10)
        client = CiberRatoClient(config)
        parameters = await asyncio.wait_for(client.open(), 15)
        assert parameters.cycle_time == 5 and parameters.lab == "lab-8x8.xml"
        started = await asyncio.wait_for(client.wait_for_start(), 10)
        last = await asyncio.wait_for(
            client.run(lambda _m: Actions(0.05, 0.05), until=lambda m: m.time >= started.time + 20),
            10,
        )
        assert last.time >= started.time + 20 and last.compass is not None
        assert client.stats.measures >= 20
        client.close()
        proc.send_signal(signal.SIGINT)
        assert await asyncio.wait_for(proc.wait(), 10) == 0
        rest = (await proc.stdout.read()).decode()  # type: ignore[union-attr]
        assert "1 registration(s), 0 refused" in rest, rest
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


def _args(*argv: str) -> object:
    return build_parser().parse_args(["emulate", *argv])


def test_the_options_reach_the_emulator_settings(tmp_path: Path) -> None:
    param = tmp_path / "params.xml"
    param.write_text('<Parameters SimTime="1800" MotorsNoise="0" ScoreSensor="On"/>')
    config = ciberrato_config(
        _args("--ciberrato", "--port", "6123", "--lockstep", "--seed", "9", "--param", str(param))
    )
    assert (config.port, config.lockstep, config.seed) == (6123, True, 9)
    assert (config.sim_time, config.motors_noise, config.score_sensor) == (1800, 0.0, True)
    assert config.compass_noise == 2.0  # not in the file: the default
    quiet = ciberrato_config(_args("--ciberrato", "--noise", "none", "--cycle-ms", "20"))
    assert (quiet.cycle_ms, quiet.motors_noise, quiet.line_sensor_true_prob) == (20.0, 0.0, 1.0)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--maze", "no-such-lab.xml"], "no-such-lab.xml: no such file"),
        ([], "--ciberrato needs --maze"),
        (["--maze", "lab-8x8.xml", "--port", "udp"], "--port udp: with --ciberrato the port is"),
        (["--maze", "lab-8x8.xml", "--port", "70000"], "port"),
        (["--maze", "lab-8x8.xml", "--cycle-ms", "-5"], "--cycle-ms -5.0: Input should be"),
        (["--maze", "lab-8x8.xml", "--noise", "high"], "--noise high"),
        (["--maze", "lab-8x8.xml", "--pty"], "--pty do not go with --ciberrato"),
        (["--maze", "lab-8x8.xml", "--param", "no-such-params.xml"], "no-such-params.xml"),
    ],
)
def test_bad_input_is_a_clear_message_and_status_2(
    argv: list[str], words: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["emulate", "--ciberrato", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pathfinder: error: ") and words in err, err


def test_a_grid_position_outside_the_lab_is_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = tmp_path / "grid.xml"
    grid.write_text(
        '<Grid><Position X="1" Y="13" Dir="90"/><Position X="99" Y="1" Dir="0"/></Grid>'
    )
    assert main(["emulate", "--ciberrato", "--maze", "lab-8x8.xml", "--grid", str(grid)]) == 2
    err = capsys.readouterr().err
    assert "grid.xml" in err and "line 1" in err, err


def test_the_ciberrato_options_need_ciberrato(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["emulate", "--lockstep", "--host", "0.0.0.0"]) == 2
    assert "--host, --lockstep only go with --ciberrato" in capsys.readouterr().err


async def _emulator(*extra: str) -> tuple[asyncio.subprocess.Process, int]:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", "emulate", "--ciberrato", "--port", "0",
        "--maze", "lab-8x8.xml", "--lockstep", *extra,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    line = (await asyncio.wait_for(proc.stdout.readline(), 20)).decode()  # type: ignore[union-attr]
    match = re.search(r"on 127\.0\.0\.1:(\d+)", line)
    assert match, line
    return proc, int(match[1])


async def _pathfinder(*argv: str) -> tuple[int, str, str]:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "pathfinder", *argv,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )  # fmt: skip
    out, err = await asyncio.wait_for(proc.communicate(), 120)
    assert proc.returncode is not None
    return proc.returncode, out.decode(), err.decode()


@pytest.mark.slow
async def test_run_ciberrato_drives_the_robot_home_and_reports_the_simulators_verdict(
    tmp_path: Path,
) -> None:
    emulator, port = await _emulator("--seed", "2")
    try:
        where = f"127.0.0.1:{port}"
        code, out, err = await _pathfinder(
            "run", "--ciberrato", where, "--start-sim", "--arena", "8x8", "--heading", "N",
            "--json", "--record", "--runs-dir", str(tmp_path / "runs"),
        )  # fmt: skip
        assert code == 0, err
        summary = json.loads(out.strip().splitlines()[-1])
        assert summary["outcome"] == "home" and summary["frame"] == "start"
        assert summary["return_path"][-1] == [0, 0]
        assert summary["return_cells"] == 13  # lab-8x8's shortest way home
        c = summary["ciberrato"]
        assert c["leds"] == {"visiting": True, "returning": True, "end": True}
        assert c["score"] is not None and c["score"] <= 1 + 2 * c["collisions"]
        assert c["cycles"] < c["sim_time"] == 5000
        assert summary["time_limit_s"] == 250.0  # SimTime × 50 ms: the run's clock
        # --record: the run can be looked back at, with what the simulator said
        assert "-robot1-run1" in summary["recording"]  # whose run, when several share a folder
        facts = run_facts(Path(summary["recording_path"]))
        assert (facts["source"], facts["outcome"]) == ("CiberRato", "home")
        assert facts["return_cells"] == 13 and facts["collisions"] == summary["collisions"]
        # the grid has one start position, now taken: a second robot is refused, exit 2
        code, _, err = await _pathfinder("run", "--ciberrato", where, "--arena", "8x8")
        assert code == 2 and where in err and "refused" in err, err
    finally:
        emulator.kill()
        await emulator.wait()


def test_a_malformed_ciberrato_address_is_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--ciberrato", "localhost"]) == 2
    assert "HOST:PORT" in capsys.readouterr().err
