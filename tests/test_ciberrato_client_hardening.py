"""Issue 26, minor items of the CiberRato client: host names and IPv6, the simulator's host
checked as well as its port, impossible ``Time`` values, and an Ok reply it cannot read."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import cast

import pytest
from ciberrato_support import PARAMETERS, FakeSocket, corridor, measures

from pathfinder.ciberrato.client import CiberRatoClient, CiberRatoError
from pathfinder.ciberrato.config import ClientConfig, EmulatorConfig
from pathfinder.ciberrato.connection import CiberRatoConnection
from pathfinder.ciberrato.emulator import Emulator, Viewer
from pathfinder.ciberrato.protocol import encode_reply
from pathfinder.clock import ManualClock, MonotonicClock


async def socket_on(host: str) -> FakeSocket:
    loop = asyncio.get_running_loop()
    _, sock = await loop.create_datagram_endpoint(FakeSocket, local_addr=(host, 0))
    return cast(FakeSocket, sock)


@pytest.fixture
async def server() -> AsyncIterator[FakeSocket]:
    sock = await socket_on("127.0.0.1")
    yield sock
    sock.close()


async def settle(condition: object, rounds: int = 500) -> None:
    for _ in range(rounds):
        if condition():  # type: ignore[operator]
            return
        await asyncio.sleep(0)
    raise AssertionError("condition never held")


async def registered(
    server: FakeSocket, host: str = "127.0.0.1"
) -> tuple[CiberRatoClient, FakeSocket, tuple[str, int]]:
    client = CiberRatoClient(ClientConfig(host=host, port=server.port), clock=ManualClock())
    task = asyncio.create_task(client.register())
    _data, addr = await server.received.get()
    robot_port = await socket_on(server.transport.get_extra_info("sockname")[0])  # type: ignore[union-attr]
    robot_port.send(encode_reply(PARAMETERS), addr)
    await task
    return client, robot_port, addr


@pytest.mark.parametrize("host", ["localhost", "::1", "[::1]"])
async def test_a_host_name_or_an_ipv6_literal_reaches_the_simulator(host: str) -> None:
    bind = "::1" if ":" in host else "127.0.0.1"
    emu = Emulator(corridor(4), EmulatorConfig(host=bind, port=0, lockstep=True).without_noise())
    await emu.open()
    runner = asyncio.create_task(emu.run())
    client = CiberRatoClient(ClientConfig(host=host, port=emu.port, start_sim=True))
    try:
        await asyncio.wait_for(client.open(), 10)
        m = await asyncio.wait_for(client.wait_for_start(), 10)
        assert m.start_button and client.stats.measures > 0
    finally:
        client.close()
        runner.cancel()
        emu.close()


async def test_an_unresolvable_host_is_a_clear_error() -> None:
    client = CiberRatoClient(ClientConfig(host="no-such-host.invalid", port=6000))
    with pytest.raises(CiberRatoError, match=r"cannot resolve.*no-such-host.invalid"):
        await client.register()
    client.close()


async def test_measures_from_another_host_on_the_same_port_number_are_dropped(
    server: FakeSocket,
) -> None:
    client, robot_port, addr = await registered(server)
    stranger = await socket_on("127.0.0.2")  # another host of the loopback network
    stranger.send(measures(9), addr)
    robot_port.send(measures(1), addr)
    assert (await asyncio.wait_for(client.next_measures(), 5)).time == 1
    await settle(lambda: client.stats.foreign == 1)
    assert client.stats.measures == 1
    client.close()
    robot_port.close()
    stranger.close()


async def test_a_registration_reply_from_another_host_is_ignored(server: FakeSocket) -> None:
    client = CiberRatoClient(
        ClientConfig(port=server.port, register_retry_s=0.25), clock=ManualClock()
    )
    task = asyncio.create_task(client.register())
    _data, addr = await server.received.get()
    forger = await socket_on("127.0.0.2")
    forger.send(encode_reply(None), addr)  # a forged refusal
    await settle(lambda: client.stats.foreign == 1)
    assert not task.done()
    robot_port = await socket_on("127.0.0.1")
    robot_port.send(encode_reply(PARAMETERS), addr)
    assert (await asyncio.wait_for(task, 5)).sim_time == PARAMETERS.sim_time
    client.close()
    robot_port.close()
    forger.close()


@pytest.mark.parametrize("bad", ["-1", "1e308", "5001", "3"])
async def test_an_impossible_time_is_dropped_and_counted(server: FakeSocket, bad: str) -> None:
    client, robot_port, addr = await registered(server)
    robot_port.send(measures(4), addr)
    assert (await client.next_measures()).time == 4
    forged = measures(7).replace(b'Time="7"', f'Time="{bad}"'.encode())
    assert forged != measures(7)
    robot_port.send(forged, addr)
    robot_port.send(measures(5), addr)
    assert (await asyncio.wait_for(client.next_measures(), 5)).time == 5  # the real one
    assert client.stats.bad_time == 1
    client.close()
    robot_port.close()


async def test_an_ok_reply_that_cannot_be_read_is_reported_as_such(server: FakeSocket) -> None:
    clock = ManualClock()
    client = CiberRatoClient(
        ClientConfig(port=server.port, register_retry_s=0.25, register_timeout_s=5.0), clock=clock
    )
    task = asyncio.create_task(client.register())
    _data, addr = await server.received.get()
    robot_port = await socket_on("127.0.0.1")
    robot_port.send(b'<Reply Status="Ok"><Parameters SimTime="soon"/></Reply>', addr)
    await settle(lambda: client.stats.garbage == 1)
    clock.advance(0.25)
    with pytest.raises(CiberRatoError, match=r"answered the registration.*SimTime") as info:
        await asyncio.wait_for(task, 5)
    assert "no CiberRato simulator answered" not in str(info.value)
    client.close()
    robot_port.close()


class DropsTheFirstStart(Emulator):
    """The real simulator in the cycle it first registers someone: a Start then is ignored.

    (It takes Start only once it has left its initial state, at the end of that cycle;
    our Start follows the viewer's registration by a millisecond.)
    """

    dropped = 0

    def _on_viewer(self, viewer: Viewer, data: bytes) -> None:
        if not self.dropped and b"Start" in data:
            self.dropped += 1
            return
        super()._on_viewer(viewer, data)


@pytest.mark.parametrize("via", ["client", "connection"])
async def test_a_start_the_simulator_ignored_is_sent_again(via: str) -> None:
    # `pathfinder run --ciberrato --start-sim` waited for ever on 4 of 22 tries on the real
    # simulator at CycleTime 10: its one Start landed in the cycle the simulator registered it.
    config = EmulatorConfig(port=0, cycle_ms=5.0).without_noise()
    emu = DropsTheFirstStart(corridor(4), config)
    await emu.open()
    runner = asyncio.create_task(emu.run())
    client_config = ClientConfig(port=emu.port, start_sim=True, start_retry_s=0.05)
    try:
        if via == "client":
            client = CiberRatoClient(client_config, clock=MonotonicClock())
            try:
                await asyncio.wait_for(client.open(), 10)
                m = await asyncio.wait_for(client.wait_for_start(), 10)
                assert m.start_button
                sent = client.stats.starts_sent
            finally:
                client.close()
        else:
            connection = CiberRatoConnection(client_config, MonotonicClock())
            try:
                await asyncio.wait_for(connection.connect(), 10)
                observation = await asyncio.wait_for(connection.read_observation(), 10)
                assert observation.t >= 0 and connection.client is not None
                sent = connection.status().counters["starts_sent"]
            finally:
                await connection.close()
        assert emu.dropped == 1 and sent >= 2  # the second Start set it off
    finally:
        runner.cancel()
        emu.close()


async def test_measures_right_behind_the_registration_reply_are_kept(server: FakeSocket) -> None:
    # The simulator sends the first Measures as soon as the robot is registered: on a loaded
    # machine it is read before register() has woken up to take the reply's address.  It used
    # to be dropped as unexpected: in lockstep our emulator then waited its 10 s for an answer
    # that never came, and the robot started a cycle late (issue 22: a two-robot run that
    # did not repeat under load).
    client = CiberRatoClient(ClientConfig(port=server.port), clock=ManualClock())
    task = asyncio.create_task(client.register())
    _data, addr = await server.received.get()
    robot_port = await socket_on("127.0.0.1")
    robot_port.send(encode_reply(PARAMETERS), addr)
    robot_port.send(measures(0), addr)
    await asyncio.wait_for(task, 5)
    await settle(lambda: client.stats.measures + client.stats.unexpected >= 1)
    assert (client.stats.measures, client.stats.unexpected) == (1, 0)
    assert (await asyncio.wait_for(client.next_measures(), 5)).time == 0
    client.close()
    robot_port.close()
