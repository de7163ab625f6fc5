"""The CiberRato wire format and the UDP client, against scripted servers and the emulator."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest
from ciberrato_support import PARAMETERS, FakeSocket, corridor, fake_socket, measures

from pathfinder.ciberrato.client import (
    CiberRatoClient,
    CiberRatoError,
    LinkLost,
    NoSimulator,
    RegistrationRefused,
)
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.emulator import Emulator
from pathfinder.ciberrato.protocol import (
    MOTOR_LIMIT,
    Actions,
    ProtocolError,
    Reply,
    ReplyStatus,
    RobotStatus,
    SimParameters,
    encode_reply,
    parse_actions,
    parse_client_message,
    parse_measures,
    parse_message,
    parse_reply,
    registration,
)
from pathfinder.clock import ManualClock
from pathfinder.robots.ciberrato import ROBOT

# What the simulator sends, as documented for the PathFinder default lab (first running cycle).
SAMPLE_MEASURES = (
    b'<Measures Time="1">\n\t<Sensors Collision="No" Compass="-1" Ground="-1">\n'
    b'\t\t<IRSensor Id="0" Value="0.7"/>\n\t\t<IRSensor Id="1" Value="2.1"/>\n'
    b'\t\t<IRSensor Id="2" Value="2"/>\n\t\t<IRSensor Id="3" Value="0.5"/>\n'
    b'\t\t<LineSensor Value="0000000" />\n\t</Sensors>\n'
    b'\t<Leds EndLed="Off" ReturningLed="Off" VisitingLed="Off"/>\n'
    b'\t<Buttons Start="On" Stop="Off"/>\n</Measures>\n\x00'
)

SAMPLE_REPLY = (
    b'<Reply Status="Ok">\n\t<Parameters SimTime="5000" CycleTime="50"\n\t\tCompassNoise="2" '
    b'BeaconNoise="2" ObstacleNoise="0.1"\n\t\tMotorsNoise="1.5" KeyTime="4000"\n\t\tGPS="Off" '
    b'GPSLinNoise="0.5" GPSDirNoise="5" BeaconSensor="Off" CompassSensor="On" ScoreSensor="Off" '
    b'ShowActions="True" NBeacons="1" NRequestsPerCycle="0" CollisionWallPenalty="2" '
    b'CollisionRobotPenalty="2" Lab="lab.xml" Grid="grid.xml"\n/>\n</Reply>\n\x00'
)


# -- the wire format ----------------------------------------------------------------------


def test_registration_names_the_ir_angles_and_parses_back() -> None:
    data = registration(2, "pf & co", (0.0, 90.0, -90.0, 180.0))
    parsed = parse_client_message(data)
    assert parsed.robot_id == 2
    assert parsed.name == "pf & co"
    assert parsed.ir_angles == {0: 0.0, 1: 90.0, 2: -90.0, 3: 180.0}


def test_registration_without_a_number_asks_for_the_first_free_position() -> None:
    assert parse_client_message(b'<Robot Id="x" Name="a"/>').robot_id == 0
    assert parse_client_message(b'<Robot Name="a"/>').robot_id == 0


def test_actions_clamp_the_motors_and_leave_out_what_is_unset() -> None:
    actions = Actions(left=0.4, right=-1.0, visiting_led=True)
    assert (actions.left, actions.right) == (MOTOR_LIMIT, -MOTOR_LIMIT)
    text = actions.encode().decode()
    assert "ReturningLed" not in text and "EndLed" not in text
    parsed = parse_actions(actions.encode())
    assert (parsed.left, parsed.right, parsed.visiting_led) == (0.15, -0.15, True)
    assert parsed.returning_led is None
    assert parse_actions(Actions(returning_led=False).encode()).returning_led is False


def test_actions_refuse_a_power_that_is_not_a_number() -> None:
    with pytest.raises(ValueError, match="finite"):
        Actions(left=float("nan"))


def test_measures_parse_with_the_trailing_nul() -> None:
    m = parse_measures(SAMPLE_MEASURES)
    assert m.time == 1
    assert m.collision is False
    assert m.compass == -1
    assert m.ground == -1
    assert m.ir == (0.7, 2.1, 2.0, 0.5)
    assert m.line == "0000000"
    assert not (m.leds.end or m.leds.returning or m.leds.visiting)
    assert m.start_button and not m.stop_button
    assert m.score is None and m.gps is None


def test_measures_with_gps_beacon_and_score() -> None:
    data = SAMPLE_MEASURES.replace(
        b'\t\t<LineSensor Value="0000000" />',
        b'\t\t<BeaconSensor Id="0" Value="NotVisible"/>\n\t\t<GPS X="845.2" Y="401.4" />\n'
        b'\t\t<LineSensor Value="0010000" />\n\t\t<Score Score="200" ArrivalTime="2" '
        b'ReturningTime="0" Collisions="1" Collision="False" VisitedMask="0" />',
    )
    m = parse_measures(data)
    assert m.gps == (845.2, 401.4)
    assert m.line == "0010000"
    assert m.score is not None and m.score.score == 200 and m.score.collisions == 1
    assert m.beacon is not None and m.beacon != m.beacon  # NotVisible is NaN


def test_ok_reply_gives_typed_parameters() -> None:
    reply = parse_reply(SAMPLE_REPLY)
    assert reply.status is ReplyStatus.OK
    p = reply.parameters
    assert p is not None
    assert (p.sim_time, p.cycle_time, p.motors_noise, p.compass_noise) == (5000, 50, 1.5, 2.0)
    assert p.gps is False and p.compass_sensor is True
    assert (p.lab, p.grid) == ("lab.xml", "grid.xml")
    again = parse_reply(encode_reply(p)).parameters
    assert again is not None
    assert {f: getattr(again, f) for f in type(p).model_fields} == {
        f: getattr(p, f) for f in type(p).model_fields
    }
    assert p.model_extra is not None and p.model_extra["GPSDirNoise"] == "5"  # kept, not lost


def test_refusal_reply() -> None:
    assert parse_reply(b'<Reply Status="Refused"></Reply>\n\x00') == Reply(ReplyStatus.REFUSED)


@pytest.mark.parametrize(
    ("data", "complaint"),
    [
        (b"", "empty"),
        (b"\x00<Measures/>", "empty"),
        (b"<Measures Time='1'>", "malformed"),
        (b"\xff\xfe<a/>", "malformed|undecodable"),
        (SAMPLE_MEASURES.replace(b'Time="1"', b'Time="one"'), "Time"),
        (SAMPLE_MEASURES.replace(b'Value="0.7"', b'Value="inf"'), "Value"),
        (SAMPLE_MEASURES.replace(b'Id="3"', b'Id="7"'), "IRSensor"),
        (SAMPLE_MEASURES.replace(b'Start="On"', b'Start="Maybe"'), "Start"),
        (SAMPLE_MEASURES.replace(b"0000000", b"00"), "LineSensor"),
        (SAMPLE_REPLY.replace(b'SimTime="5000"', b'SimTime="soon"'), "sim_time|SimTime"),
        (b'<Reply Status="Maybe"/>', "Status"),
        (b"<Hello/>", "unexpected"),
        (b" " * 9000, "cap"),
        (
            b'<?xml version="1.0"?><!DOCTYPE m [<!ENTITY a "aaaaaaaa">]><Measures Time="&a;"/>',
            "refused|DTD",
        ),
    ],
)
def test_malformed_datagrams_raise_a_protocol_error(data: bytes, complaint: str) -> None:
    with pytest.raises(ProtocolError, match=complaint):
        parse_message(data)


# -- the client against scripted servers ---------------------------------------------------


@pytest.fixture
async def server() -> AsyncIterator[FakeSocket]:
    sock = await fake_socket()
    yield sock
    sock.close()


def client_for(port: int, clock: ManualClock | None = None, **settings: object) -> CiberRatoClient:
    angles = settings.pop("ir_angles", None)
    config = ClientConfig.model_validate({"port": port, **settings})
    if angles is None:
        return CiberRatoClient(config, clock=clock)
    return CiberRatoClient(config, clock=clock, ir_angles=angles)  # type: ignore[arg-type]


async def accept(server: FakeSocket) -> tuple[FakeSocket, tuple[str, int]]:
    """Answer the next registration from a fresh socket, as the simulator does."""
    data, addr = await server.received.get()
    assert data.startswith(b"<Robot")
    robot_port = await fake_socket()
    robot_port.send(encode_reply(PARAMETERS), addr)
    return robot_port, addr


async def settle(condition: object, rounds: int = 200) -> None:
    """Let the loop deliver loopback datagrams until ``condition()`` holds (no wall-time waits)."""
    for _ in range(rounds):
        if condition():  # type: ignore[operator]
            return
        await asyncio.sleep(0)
    raise AssertionError("condition never held")


async def test_registration_learns_the_reply_port_and_acts_there(server: FakeSocket) -> None:
    client = client_for(server.port, ir_angles=(0.0, 90.0, -90.0, 180.0))
    task = asyncio.create_task(client.register())
    robot_port, addr = await accept(server)
    parameters = await task
    assert parameters.sim_time == 5000
    assert client.robot_address == ("127.0.0.1", robot_port.port)
    robot_port.send(measures(0), addr)
    m = await client.next_measures()
    client.send_actions(Actions(0.1, 0.05))
    data, _ = await robot_port.received.get()
    assert parse_actions(data).right == 0.05
    assert m.time == 0
    assert server.received.empty()  # nothing but the registration went to the main port
    client.close()
    robot_port.close()


async def test_registration_is_retried_until_the_late_simulator_answers(
    server: FakeSocket,
) -> None:
    clock = ManualClock()
    client = client_for(server.port, clock, register_retry_s=0.25, register_timeout_s=5.0)
    task = asyncio.create_task(client.register())
    for _ in range(3):  # the simulator is still building its lab: these are lost
        await server.received.get()
        clock.advance(0.25)
    robot_port, _ = await accept(server)
    await task
    assert client.stats.registrations_sent == 4
    client.close()
    robot_port.close()


async def test_no_answer_names_host_and_port(server: FakeSocket) -> None:
    clock = ManualClock()
    client = client_for(server.port, clock, register_retry_s=0.5, register_timeout_s=2.0)
    task = asyncio.create_task(client.register())
    for _ in range(4):
        await server.received.get()
        assert not task.done()
        clock.advance(0.5)
    with pytest.raises(NoSimulator, match=f"127.0.0.1:{server.port}"):
        await task
    client.close()


async def test_refusal_names_host_and_port(server: FakeSocket) -> None:
    client = client_for(server.port, robot_id=3)
    task = asyncio.create_task(client.register())
    _, addr = await server.received.get()
    refusing = await fake_socket()
    refusing.send(encode_reply(None), addr)
    with pytest.raises(RegistrationRefused, match=rf"127.0.0.1:{server.port}.*Id 3"):
        await task
    client.close()
    refusing.close()


Registered = tuple[CiberRatoClient, FakeSocket, tuple[str, int], ManualClock]


async def registered(server: FakeSocket, **settings: object) -> Registered:
    clock = ManualClock()
    client = client_for(server.port, clock, **settings)
    task = asyncio.create_task(client.register())
    robot_port, addr = await accept(server)
    await task
    return client, robot_port, addr, clock


async def test_garbage_is_counted_and_dropped_and_the_run_goes_on(server: FakeSocket) -> None:
    client, robot_port, addr, _ = await registered(server)
    for junk in (b"\x00\x01garbage", b"<Measures Time='2'>", b"<Bogus/>", b"x" * 9000):
        robot_port.send(junk, addr)
    robot_port.send(measures(5), addr)
    m = await client.next_measures()
    assert m.time == 5
    assert client.stats.garbage == 3
    assert client.stats.oversize == 1
    assert client.stats.measures == 1
    client.close()
    robot_port.close()


async def test_measures_from_another_port_are_not_ours(server: FakeSocket) -> None:
    client, robot_port, addr, _ = await registered(server)
    stranger = await fake_socket()
    stranger.send(measures(9), addr)
    robot_port.send(measures(1), addr)
    assert (await client.next_measures()).time == 1
    await settle(lambda: client.stats.unexpected == 1)
    client.close()
    robot_port.close()
    stranger.close()


async def test_a_silent_simulator_is_a_lost_link_after_one_second(server: FakeSocket) -> None:
    client, robot_port, addr, clock = await registered(server, lost_after_s=1.0)
    robot_port.send(measures(1), addr)
    await client.next_measures()
    client.send_actions(Actions(0.0, 0.0))
    clock.advance(5.0)  # time passes while the agent thinks; wakes any stale sleeper too
    waiting = asyncio.create_task(client.next_measures())
    await settle(lambda: clock.next_deadline() == clock.now() + 1.0)
    clock.advance(0.99)
    await asyncio.sleep(0)
    assert not waiting.done()
    clock.advance(0.02)
    with pytest.raises(LinkLost, match=f"127.0.0.1:{server.port}"):
        await waiting
    assert client.stats.lost == 1
    robot_port.send(measures(2), addr)  # the simulator is back: so is the run
    assert (await client.next_measures()).time == 2
    client.close()
    robot_port.close()


async def test_the_first_measures_get_more_patience(server: FakeSocket) -> None:
    client, robot_port, _, clock = await registered(server, lost_after_s=1.0, first_measures_s=5.0)
    clock.advance(1.0)  # wakes the registration's cancelled retry timer
    waiting = asyncio.create_task(client.next_measures())
    await settle(lambda: clock.next_deadline() == clock.now() + 5.0)
    clock.advance(1.5)  # a simulator setting a new robot up may be this slow
    await asyncio.sleep(0)
    assert not waiting.done()
    clock.advance(3.6)
    with pytest.raises(LinkLost, match="for 5 s"):
        await waiting
    client.close()
    robot_port.close()


async def test_a_missing_cycle_is_counted(server: FakeSocket) -> None:
    client, robot_port, addr, _ = await registered(server)
    seen = []
    for t in (1, 2, 4, 5):
        robot_port.send(measures(t), addr)
        seen.append((await client.next_measures()).time)
        client.send_actions(Actions())
    assert seen == [1, 2, 4, 5]
    assert client.stats.missed_cycles == 1
    client.close()
    robot_port.close()


async def test_exactly_one_actions_per_measures(server: FakeSocket) -> None:
    client, robot_port, addr, _ = await registered(server)
    robot_port.send(measures(1), addr)
    await client.next_measures()
    client.send_actions(Actions(0.1, 0.1))
    with pytest.raises(CiberRatoError, match="one Actions per Measures"):
        client.send_actions(Actions(0.1, 0.1))
    robot_port.send(measures(2), addr)
    robot_port.send(measures(3), addr)
    await client.next_measures()  # left unanswered …
    await client.next_measures()  # … so it was answered with an empty Actions
    client.send_actions(Actions(0.0, 0.0))
    sent = [parse_actions((await robot_port.received.get())[0]) for _ in range(3)]
    assert [a.left for a in sent] == [0.1, None, 0.0]
    assert client.stats.auto_answered == 1
    assert client.stats.actions == 3
    client.close()
    robot_port.close()


async def test_the_runtime_acts_on_the_newest_measures(server: FakeSocket) -> None:
    # Behind the simulator's timer (a loaded machine, a 10 ms CycleTime), answering each
    # old Measures in turn would keep the robot cycles behind for good.
    client, robot_port, addr, _ = await registered(server)
    for t in (1, 2, 3):
        robot_port.send(measures(t), addr)
    await settle(lambda: client.stats.measures == 3)
    assert (await client.newest_measures()).time == 3
    assert client.stats.skipped_measures == 2
    client.send_actions(Actions(0.1, 0.1))
    robot_port.send(measures(4), addr)
    assert (await client.newest_measures()).time == 4
    assert client.stats.skipped_measures == 2
    client.close()
    robot_port.close()


async def test_a_slow_agent_loses_the_oldest_measures(server: FakeSocket) -> None:
    client, robot_port, addr, _ = await registered(server, measures_queue=2)
    for t in (1, 2, 3):
        robot_port.send(measures(t), addr)
    await settle(lambda: client.stats.measures == 3)
    assert (await client.next_measures()).time == 2
    assert client.stats.dropped_measures == 1
    client.close()
    robot_port.close()


async def test_an_answer_sent_after_newer_measures_arrived_drives_from_the_tick_after_them(
    server: FakeSocket,
) -> None:
    # A stalled agent answers Measures 2 after 3 and 4 arrived: the simulator's timer had
    # already run ticks 3 and 4 on the previous command, so this one drives from tick 5.
    # The dead reckoning needs to know, or the robot's pose runs cycles behind its own.
    connection = CiberRatoConnection(ClientConfig(port=server.port), ManualClock())
    opening = asyncio.create_task(connection.connect())
    _registration, addr = await server.received.get()
    robot_port = await fake_socket()
    slow_timer = SimParameters(SimTime=5000, CycleTime=60_000)  # no answer here is late by time
    robot_port.send(encode_reply(slow_timer), addr)
    await opening
    cycle_s = ROBOT.config.cycle_ms / 1000.0
    try:
        robot_port.send(measures(1), addr)
        first = await connection.read_observation()
        assert first.command_from_t is None  # nothing sent yet
        await connection.send_motors(40, 40)
        robot_port.send(measures(2), addr)
        prompt = await connection.read_observation()
        assert prompt.command_from_t == pytest.approx(2 * cycle_s)  # the tick after Measures 1
        robot_port.send(measures(3), addr)
        robot_port.send(measures(4), addr)
        assert connection.client is not None
        await settle(lambda: connection.client.last_time == 4)
        await connection.send_motors(40, 40)  # the answer to Measures 2, two ticks late
        late = await connection.read_observation()
        assert late.t == pytest.approx(4 * cycle_s)
        assert late.command_from_t == pytest.approx(5 * cycle_s)
    finally:
        await connection.close()
        robot_port.close()


# -- the client against the emulator -----------------------------------------------------


@pytest.fixture
async def emulator() -> AsyncIterator[Emulator]:
    emu = Emulator(corridor(4), EmulatorConfig(port=0, lockstep=True).without_noise())
    await emu.open()
    task = asyncio.create_task(emu.run())
    yield emu
    task.cancel()
    emu.close()


async def test_start_sim_registers_a_viewer_and_starts_the_run(emulator: Emulator) -> None:
    client = client_for(emulator.port, start_sim=True)
    await client.open()
    before = await client.next_measures()
    assert before.time == 0
    client.send_actions(Actions(0.1, 0.1))
    started = await client.wait_for_start()
    assert started.time == 0 and started.start_button and not started.stop_button
    first = await client.run(lambda m: Actions(0.1, 0.1), until=lambda m: m.time >= 1)
    assert first.time == 1
    await client.run(lambda m: Actions(0.1, 0.1), until=lambda m: m.time >= 20)
    await settle(lambda: client.status is not None and client.status.time >= 20)
    status = client.status
    assert isinstance(status, RobotStatus)
    assert status.x > 1.5  # the actions moved the robot east from (1, 1)
    assert status.score.score == 200  # nothing visited yet: the full penalty shows
    client.close()


async def test_the_second_robot_on_a_one_position_grid_is_refused(emulator: Emulator) -> None:
    first = client_for(emulator.port)
    await first.register()
    second = client_for(emulator.port)
    with pytest.raises(RegistrationRefused):
        await second.register()
    anyone = client_for(emulator.port, robot_id=0)
    with pytest.raises(RegistrationRefused):
        await anyone.register()
    assert emulator.stats.refusals == 2
    for c in (first, second, anyone):
        c.close()
