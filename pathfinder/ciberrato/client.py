"""The robot's side of a CiberRato simulator: an asyncio UDP client.

The simulator never waits for its robots: it sends ``Measures`` every cycle
and applies whatever ``Actions`` arrived before the next one.  So the client
answers each ``Measures`` with exactly one ``Actions`` as soon as the agent has
decided (``run``), keeps no backlog (a slow agent loses the oldest Measures,
counted), and treats a second without ``Measures`` as a lost link, the same
way the serial transport treats a silent robot.

Time-outs (registration retries, silence) are measured on an injected
``Clock`` so tests can move time instead of waiting for it.

Only the simulator speaks: the host is resolved once (a name or an IPv6
literal works), and a datagram from any other host, or for the robot from any
other port than the one that answered the registration, is counted and
dropped.  A ``Measures`` whose ``Time`` is negative, goes backwards or lies
beyond the run's ``SimTime`` is dropped and counted too (``bad_time``): one
forged ``Time="1e308"`` used to end the run at once.
"""

from __future__ import annotations

import asyncio
import collections
import ipaddress
import socket
import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, replace
from typing import cast

from pathfinder.ciberrato.config import ClientConfig
from pathfinder.ciberrato.protocol import (
    START,
    VIEW,
    Actions,
    Measures,
    ProtocolError,
    Reply,
    ReplyStatus,
    RobotStatus,
    SimParameters,
    parse_message,
    registration,
)
from pathfinder.clock import Clock, MonotonicClock
from pathfinder.robots.ciberrato import DEFAULT_IR_ANGLES, IR_SENSOR_COUNT

Address = tuple[str, int]


class CiberRatoError(Exception):
    """The simulator at ``host:port`` cannot be used; the CLI exits 2 with this text."""


class RegistrationRefused(CiberRatoError):
    pass


class NoSimulator(CiberRatoError):
    pass


class LinkLost(CiberRatoError):
    """No Measures for ``lost_after_s``: the run pauses with the motors at zero."""


@dataclass(slots=True)
class ClientStats:
    """Counters a run's summary shows; every dropped datagram lands in one of them."""

    registrations_sent: int = 0
    starts_sent: int = 0  # Start sent to the viewer port (start_sim), the resends included
    measures: int = 0
    actions: int = 0
    garbage: int = 0
    unexpected: int = 0
    oversize: int = 0
    dropped_measures: int = 0
    skipped_measures: int = 0  # older Measures passed over for a newer one (newest_measures)
    auto_answered: int = 0
    missed_cycles: int = 0
    repeated_cycles: int = 0
    viewer_messages: int = 0
    lost: int = 0
    extra_actions: int = 0
    foreign: int = 0
    bad_time: int = 0


class _Endpoint(asyncio.DatagramProtocol):
    """Hands every datagram to its owner with its arrival stamp; parsing happens there."""

    def __init__(self, on_datagram: Callable[[bytes, Address, int], None]) -> None:
        self._on_datagram = on_datagram
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # The selector loop's datagram transport does not subclass DatagramTransport.
        self.transport = cast(asyncio.DatagramTransport, transport)

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self._on_datagram(data, addr, time.perf_counter_ns())

    def error_received(self, exc: Exception) -> None:
        # Port-unreachable before the simulator binds: the registration retry covers it.
        pass


class CiberRatoClient:
    """One registered robot (and optionally a viewer that starts the simulation).

    ``latency_sink`` receives, for each Actions sent, the nanoseconds from the
    arrival of the Measures it answers to the moment it left the socket;
    ``status_sink`` every viewer ``<Robot>`` status of our robot (the true pose
    and score, for a dashboard or a dead-reckoning check).
    """

    def __init__(
        self,
        config: ClientConfig | None = None,
        *,
        clock: Clock | None = None,
        latency_sink: Callable[[int], None] | None = None,
        status_sink: Callable[[RobotStatus], None] | None = None,
        ir_angles: Sequence[float] = DEFAULT_IR_ANGLES,
    ) -> None:
        if not 1 <= len(ir_angles) <= IR_SENSOR_COUNT:
            raise ValueError(f"give 1 to {IR_SENSOR_COUNT} IR angles, not {len(ir_angles)}")
        self.config = config or ClientConfig()
        self.ir_angles = tuple(ir_angles)  # registered: degrees from the heading, Ids 0…3
        self.clock = clock or MonotonicClock()
        self.latency_sink = latency_sink
        self.status_sink = status_sink
        self.stats = ClientStats()
        self.parameters: SimParameters | None = None
        self.robot_address: Address | None = None
        self.viewer_address: Address | None = None
        self.status: RobotStatus | None = None
        self.last_time: int | None = None
        self._robot: _Endpoint | None = None
        self._viewer: _Endpoint | None = None
        self._replies: asyncio.Queue[tuple[Reply, Address]] = asyncio.Queue()
        self._viewer_replies: asyncio.Queue[tuple[Reply, Address]] = asyncio.Queue()
        self._measures: collections.deque[Measures] = collections.deque()
        self._arrived = asyncio.Event()
        self._unanswered: Measures | None = None
        self._target: tuple[str, int] | None = None  # the simulator's resolved address
        self._family = socket.AF_INET
        self._unreadable_reply: str | None = None
        self._start_sent_at: float | None = None  # when Start last went out (start_sim)

    @property
    def where(self) -> str:
        return f"{self.config.host}:{self.config.port}"

    # -- life -------------------------------------------------------------------------------

    async def __aenter__(self) -> CiberRatoClient:
        await self.open()
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()

    async def open(self) -> SimParameters:
        """Register the robot; with ``start_sim`` also a viewer, then send Start."""
        parameters = await self.register()
        if self.config.start_sim:
            await self.register_viewer()
            self.start_simulation()
        return parameters

    def close(self) -> None:
        for endpoint in (self._robot, self._viewer):
            if endpoint is not None and endpoint.transport is not None:
                endpoint.transport.close()
        self._robot = self._viewer = None

    async def _resolve(self) -> tuple[str, int]:
        """The simulator's address as an IP literal; IPv4 first (the simulator's own)."""
        if self._target is None:
            host = self.config.host.strip("[]")
            try:
                found = await asyncio.get_running_loop().getaddrinfo(
                    host, self.config.port, type=socket.SOCK_DGRAM
                )
            except (OSError, UnicodeError) as exc:
                raise NoSimulator(
                    f"cannot resolve the CiberRato simulator's host {host!r}: {exc}"
                ) from None
            found.sort(key=lambda info: info[0] != socket.AF_INET)
            family, *_rest, sockaddr = found[0]
            self._family = family
            self._target = (str(sockaddr[0]), int(sockaddr[1]))
        return self._target

    async def _endpoint(self, on_datagram: Callable[[bytes, Address, int], None]) -> _Endpoint:
        await self._resolve()
        loop = asyncio.get_running_loop()
        anywhere = "::" if self._family == socket.AF_INET6 else "0.0.0.0"
        _, protocol = await loop.create_datagram_endpoint(
            lambda: _Endpoint(on_datagram), local_addr=(anywhere, 0), family=self._family
        )
        return protocol

    def _from_simulator(self, addr: Address) -> bool:
        """Whether a datagram comes from the simulator's host (any of its ports).

        Sent to 0.0.0.0 (or ::) a datagram reaches this machine, whose answers come
        from a loopback address.
        """
        if self._target is None:
            return False
        if addr[0] == self._target[0]:
            return True
        return ipaddress.ip_address(self._target[0]).is_unspecified and _is_loopback(addr[0])

    async def _register(
        self, endpoint: _Endpoint, message: bytes, replies: asyncio.Queue[tuple[Reply, Address]]
    ) -> tuple[Reply, Address]:
        """Send ``message`` every ``register_retry_s`` until a reply or the time-out."""
        assert endpoint.transport is not None
        target = await self._resolve()
        deadline = self.clock.now() + self.config.register_timeout_s
        while True:
            endpoint.transport.sendto(message, target)
            self.stats.registrations_sent += 1
            wait = min(self.config.register_retry_s, deadline - self.clock.now())
            got = asyncio.ensure_future(replies.get())
            tick = asyncio.ensure_future(self.clock.sleep(wait))
            try:
                await asyncio.wait({got, tick}, return_when=asyncio.FIRST_COMPLETED)
            finally:
                tick.cancel()
                if not got.done():
                    got.cancel()
            if got.done() and not got.cancelled():
                return got.result()
            if self._unreadable_reply is not None:
                raise CiberRatoError(
                    f"the CiberRato simulator at {self.where} answered the registration, "
                    f"but its reply cannot be read: {self._unreadable_reply}"
                )
            if self.clock.now() >= deadline:
                raise NoSimulator(
                    f"no CiberRato simulator answered at {self.where} within "
                    f"{self.config.register_timeout_s:g} s ({self.stats.registrations_sent} "
                    f"registrations sent); is it running on that port?"
                )

    async def register(self) -> SimParameters:
        if self._robot is None:
            self._robot = await self._endpoint(self._on_robot_datagram)
        message = registration(self.config.robot_id, self.config.robot_name, self.ir_angles)
        reply, address = await self._register(self._robot, message, self._replies)
        if reply.status is ReplyStatus.REFUSED or reply.parameters is None:
            raise RegistrationRefused(
                f"the CiberRato simulator at {self.where} refused robot Id "
                f"{self.config.robot_id} ({self.config.robot_name!r}): the grid position is "
                f"taken or does not exist"
            )
        self.robot_address = address
        self.parameters = reply.parameters
        return reply.parameters

    async def register_viewer(self) -> None:
        if self._viewer is None:
            self._viewer = await self._endpoint(self._on_viewer_datagram)
        reply, address = await self._register(self._viewer, VIEW, self._viewer_replies)
        if reply.status is not ReplyStatus.OK:
            raise RegistrationRefused(f"the CiberRato simulator at {self.where} refused a viewer")
        self.viewer_address = address

    def start_simulation(self) -> None:
        """Send Start to the viewer port; it takes effect at the end of the next cycle."""
        if self._viewer is None or self._viewer.transport is None or not self.viewer_address:
            raise CiberRatoError("Start goes through a viewer: call register_viewer first")
        self._viewer.transport.sendto(START, self.viewer_address)
        self.stats.starts_sent += 1
        self._start_sent_at = self.clock.now()

    def start_again_if_due(self) -> None:
        """With ``start_sim``, Start once more if the run has not begun ``start_retry_s`` after it.

        The real simulator takes a Start only once it has left its initial state,
        which happens at the end of the cycle it first registers someone: a Start
        that arrives in that same cycle (ours follows the viewer's registration by
        a millisecond) is dropped without a word, and the run would wait for ever.
        A Start while the run goes on changes nothing, so resending is safe.
        """
        if not self.config.start_sim or self._start_sent_at is None:
            return
        if self.clock.now() - self._start_sent_at >= self.config.start_retry_s:
            self.start_simulation()

    # -- inbound ----------------------------------------------------------------------------

    def _parse(
        self, data: bytes, addr: Address, awaiting_reply: bool
    ) -> Reply | Measures | RobotStatus | None:
        if not self._from_simulator(addr):
            self.stats.foreign += 1  # only the simulator's host speaks for it
            return None
        if len(data) > self.config.max_datagram_bytes:
            self.stats.oversize += 1
            return None
        try:
            return parse_message(data)
        except ProtocolError as exc:
            self.stats.garbage += 1
            if awaiting_reply and data.lstrip().startswith(b"<Reply"):
                # An answer that is not "no simulator": say what was wrong with it.
                self._unreadable_reply = str(exc)  # the next retry tick reports it
            return None

    def _time_is_sane(self, measures: Measures) -> bool:
        """A Time the simulator could have sent: 0…SimTime, never going backwards."""
        limit = self.parameters.sim_time if self.parameters is not None else None
        if measures.time < 0 or (limit is not None and measures.time > limit):
            return False
        return self.last_time is None or measures.time >= self.last_time

    def _on_robot_datagram(self, data: bytes, addr: Address, stamp_ns: int) -> None:
        message = self._parse(data, addr, self.robot_address is None)
        if message is None:
            return
        if isinstance(message, Reply):
            if self.robot_address is None:
                if message.status is ReplyStatus.OK and message.parameters is not None:
                    # Ours from now on, not once register() wakes: the first Measures
                    # follows the reply at once and can be read first (a loaded machine),
                    # and dropped, a lockstep simulator would wait for its answer in vain.
                    self.robot_address = addr
                self._replies.put_nowait((message, addr))
            else:
                self.stats.unexpected += 1
            return
        if not isinstance(message, Measures) or self.robot_address is None:
            self.stats.unexpected += 1
            return
        if addr[1] != self.robot_address[1]:
            self.stats.unexpected += 1  # only our port on the simulator speaks for our robot
            return
        if not self._time_is_sane(message):
            self.stats.bad_time += 1
            return
        self.stats.measures += 1
        if self.last_time is not None:
            if message.time > self.last_time + 1:
                self.stats.missed_cycles += message.time - self.last_time - 1
            elif message.time == self.last_time and message.time > 0:
                self.stats.repeated_cycles += 1
        self.last_time = message.time
        if len(self._measures) >= self.config.measures_queue:
            self._measures.popleft()
            self.stats.dropped_measures += 1
        self._measures.append(_stamped(message, stamp_ns))
        self._arrived.set()

    def _on_viewer_datagram(self, data: bytes, addr: Address, stamp_ns: int) -> None:
        message = self._parse(data, addr, self.viewer_address is None)
        if message is None:
            return
        if isinstance(message, Reply) and self.viewer_address is None:
            self._viewer_replies.put_nowait((message, addr))
        elif isinstance(message, RobotStatus):
            self.stats.viewer_messages += 1
            if message.robot_id == self.config.robot_id or self.config.robot_id == 0:
                self.status = message
                if self.status_sink is not None:
                    self.status_sink(message)
        else:
            self.stats.unexpected += 1

    # -- the cycle --------------------------------------------------------------------------

    async def next_measures(self) -> Measures:
        """The oldest waiting Measures; ``LinkLost`` after ``lost_after_s`` of silence.

        Before the first Measures the patience is ``first_measures_s`` instead: a
        link that never started is not lost after the usual second.

        A Measures the caller never answered gets an empty ``<Actions/>`` (the
        simulator keeps its last inputs), so there is still one Actions per Measures.
        """
        if self._unanswered is not None:
            self.stats.auto_answered += 1
            self.send_actions(Actions())
        if not self._measures:
            self._arrived.clear()
            got = asyncio.ensure_future(self._arrived.wait())
            patience = (
                self.config.lost_after_s if self.stats.measures else self.config.first_measures_s
            )
            tick = asyncio.ensure_future(self.clock.sleep(patience))
            try:
                await asyncio.wait({got, tick}, return_when=asyncio.FIRST_COMPLETED)
            finally:
                tick.cancel()
                got.cancel()
            if not self._measures:
                self.stats.lost += 1
                raise LinkLost(
                    f"no Measures from the CiberRato simulator at {self.where} for {patience:g} s"
                )
        measures = self._measures.popleft()
        self._unanswered = measures
        return measures

    async def newest_measures(self) -> Measures:
        """The newest waiting Measures: the older ones are skipped (counted), never queued behind.

        When the agent falls behind the simulator's timer (a loaded machine at a
        short CycleTime), answering each old Measures in turn would keep it
        cycles behind for good: it acts on the newest world instead.  The real
        simulator needs no Actions for a skipped Measures (it keeps the last inputs).
        """
        if len(self._measures) > 1:
            self.stats.skipped_measures += len(self._measures) - 1
            newest = self._measures[-1]
            self._measures.clear()
            self._measures.append(newest)
        return await self.next_measures()

    def send_actions(self, actions: Actions) -> None:
        """Answer the Measures last returned by ``next_measures``; once per Measures."""
        answered = self._unanswered
        if answered is None:
            raise CiberRatoError("one Actions per Measures: this one is already answered")
        if self._robot is None or self._robot.transport is None or self.robot_address is None:
            raise CiberRatoError(f"not registered with the CiberRato simulator at {self.where}")
        self._unanswered = None
        if answered.cycle is not None:  # a lockstep emulator: say which Measures this answers
            actions = replace(actions, cycle=answered.cycle)
        self._robot.transport.sendto(actions.encode(), self.robot_address)
        self.stats.actions += 1
        if self.latency_sink is not None and answered.received_ns:
            self.latency_sink(time.perf_counter_ns() - answered.received_ns)

    def send_out_of_cycle(self, actions: Actions) -> None:
        """An extra Actions outside the one-per-Measures rhythm: only to stop the robot now.

        The simulator applies every Actions that arrives before its next cycle
        (the last value wins), so this stops the wheels even when the Measures
        in hand was answered already.
        """
        if self._robot is None or self._robot.transport is None or self.robot_address is None:
            return
        self._robot.transport.sendto(actions.encode(), self.robot_address)
        self.stats.extra_actions += 1

    async def run(
        self,
        decide: Callable[[Measures], Awaitable[Actions] | Actions],
        *,
        until: Callable[[Measures], bool] | None = None,
    ) -> Measures:
        """Answer each Measures with ``decide``'s Actions until ``until`` holds; return it."""
        while True:
            measures = await self.next_measures()
            decision = decide(measures)
            if not isinstance(decision, Actions):
                decision = await decision
            self.send_actions(decision)
            if until is not None and until(measures):
                return measures

    async def wait_for_start(self) -> Measures:
        """Hold the motors still until a Measures shows the Start button (the run has begun)."""

        def still(_m: Measures) -> Actions:
            self.start_again_if_due()
            return Actions(0.0, 0.0)

        return await self.run(still, until=lambda m: m.start_button)


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _stamped(measures: Measures, stamp_ns: int) -> Measures:
    return replace(measures, received_ns=stamp_ns)
