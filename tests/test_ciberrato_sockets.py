"""Issue 26, Major 3: our CiberRato server's sockets.

It kept a reply socket for every refused registration and every viewer, forever:
about 1,000 datagrams reached a 1,024-file limit, after which no robot could
register.  Refusals now cost no socket, viewers are capped and expire, a robot is
stored only once its socket exists, and Actions and Start/Stop are taken only from
the address that registered."""

from __future__ import annotations

import asyncio
import errno
import os
from collections.abc import AsyncIterator

import pytest
from ciberrato_support import FakeSocket, corridor, fake_socket

from pathfinder.ciberrato.config import EmulatorConfig
from pathfinder.ciberrato.emulator import Emulator
from pathfinder.ciberrato.protocol import (
    Actions,
    parse_reply,
    registration,
)
from pathfinder.clock import ManualClock

QUIET = EmulatorConfig(port=0, lockstep=True).without_noise()


def open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


@pytest.fixture
async def emulator() -> AsyncIterator[Emulator]:
    emu = Emulator(corridor(4), QUIET, clock=ManualClock())
    await emu.open()
    yield emu
    emu.close()


async def settle(condition: object, rounds: int = 2000) -> None:
    """Let the loop deliver loopback datagrams until ``condition()`` holds."""
    for _ in range(rounds):
        if condition():  # type: ignore[operator]
            return
        await asyncio.sleep(0)
    raise AssertionError("condition never held")


async def replies(sock: FakeSocket, count: int) -> list[tuple[bytes, tuple[str, int]]]:
    return [await asyncio.wait_for(sock.received.get(), 10) for _ in range(count)]


async def test_refused_registrations_cost_no_socket(emulator: Emulator) -> None:
    sock = await fake_socket()
    main = ("127.0.0.1", emulator.port)
    before = open_fds()
    got = []
    for _ in range(22):  # in bursts a socket buffer holds
        for _ in range(50):
            sock.send(b'<Robot Id="99" Name="x"/>', main)
        got += await replies(sock, 50)
    assert all(parse_reply(data).status == "Refused" for data, _ in got)
    assert {source[1] for _, source in got} == {emulator.port}
    assert emulator.stats.refusals == 1100
    assert open_fds() - before < 5  # was one per refusal, forever
    sock.send(registration(1, "real", (0, 90, -90, 180)), main)
    data, _ = (await replies(sock, 1))[0]
    assert parse_reply(data).status == "Ok" and 1 in emulator.robots
    sock.close()


async def test_viewers_are_capped_and_the_newest_are_kept(emulator: Emulator) -> None:
    main = ("127.0.0.1", emulator.port)
    before = open_fds()
    viewers = [await fake_socket() for _ in range(60)]
    for v in viewers:
        v.send(b"<View/>", main)
        await replies(v, 1)
    cap = emulator.config.max_viewers
    assert len(emulator.viewers) == cap
    kept = {v.address[1] for v in emulator.viewers}
    assert kept == {v.port for v in viewers[-cap:]}
    assert open_fds() - before < 60 + cap + 5  # our 60 sockets, the server's `cap`
    viewers[-1].send(b"<View/>", main)  # registering again keeps the one socket
    await replies(viewers[-1], 1)
    assert len(emulator.viewers) == cap
    for v in viewers:
        v.close()


async def test_a_gone_viewer_is_dropped_and_a_silent_one_expires(emulator: Emulator) -> None:
    main = ("127.0.0.1", emulator.port)
    robot, gone, silent = await fake_socket(), await fake_socket(), await fake_socket()
    robot.send(registration(1, "real", (0, 90, -90, 180)), main)  # viewers see robots
    await replies(robot, 1)
    for v in (gone, silent):
        v.send(b"<View/>", main)
        await replies(v, 1)
    gone.close()

    def stepped_until_dropped() -> bool:
        emulator.step()  # a status to each viewer: the closed port answers "unreachable"
        return len(emulator.viewers) == 1

    await settle(stepped_until_dropped)
    assert [v.address[1] for v in emulator.viewers] == [silent.port]
    assert isinstance(emulator.clock, ManualClock)
    emulator.clock.advance(emulator.config.viewer_ttl_s + 1)
    emulator.step()
    assert emulator.viewers == [] and emulator.stats.viewers_dropped == 2
    silent.close()
    robot.close()


async def test_a_robot_is_stored_only_once_its_socket_exists(
    emulator: Emulator, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = emulator._socket

    async def no_files(*args: object, **kwargs: object) -> object:
        raise OSError(errno.EMFILE, "Too many open files")

    monkeypatch.setattr(emulator, "_socket", no_files)
    sock = await fake_socket()
    main = ("127.0.0.1", emulator.port)
    sock.send(registration(1, "unlucky", (0, 90, -90, 180)), main)
    data, _ = (await replies(sock, 1))[0]
    assert parse_reply(data).status == "Refused"
    assert emulator.robots == {} and emulator.stats.socket_errors == 1
    monkeypatch.setattr(emulator, "_socket", real)  # a file descriptor is free again
    sock.send(registration(1, "unlucky", (0, 90, -90, 180)), main)
    data, _ = (await replies(sock, 1))[0]
    assert parse_reply(data).status == "Ok" and emulator.robots[1].socket is not None
    sock.close()


async def test_actions_and_stop_come_only_from_the_registered_addresses(
    emulator: Emulator,
) -> None:
    main = ("127.0.0.1", emulator.port)
    robot, viewer, stranger = await fake_socket(), await fake_socket(), await fake_socket()
    robot.send(registration(1, "real", (0, 90, -90, 180)), main)
    _, robot_port = (await replies(robot, 1))[0]
    viewer.send(b"<View/>", main)
    _, viewer_port = (await replies(viewer, 1))[0]
    viewer.send(b"<Start/>", viewer_port)
    await settle(lambda: emulator._pending.start)
    emulator.step()
    emulator.step()
    assert emulator.running
    stranger.send(Actions(0.15, -0.15).encode(), robot_port)
    stranger.send(b"<Stop/>", viewer_port)
    robot.send(Actions(0.05, 0.05).encode(), robot_port)
    body = emulator.robots[1].body
    await settle(lambda: body.in_left == 0.05)
    assert emulator.robots[1].actions == 1  # the stranger's never arrived
    emulator.step()
    assert emulator.running  # and neither did its Stop
    for s in (robot, viewer, stranger):
        s.close()
