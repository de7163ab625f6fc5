"""``RobotConnection`` to a robot in a CiberRato simulator: the agent drives it like any other.

The client (``client.py``) speaks the protocol; this adapter makes the robot
look like every other robot to the runtime:

* each ``Measures`` becomes an ``Observation`` in SI units: IR values
  (≈ 1 / distance in lab units) become metres through the lab's scale, the
  compass radians, the target sensor one ground sensor; there is no odometry
  (the filter dead-reckons from the commands this connection was sent);
* ``send_motors`` answers the Measures in hand with exactly one ``Actions``:
  the agent's ±FULL_SPEED scaled to the profile's motor range, and the LEDs;
* the simulator's clock is the robot clock (its ``Time`` × the profile's
  cycle), so a run does not depend on the simulator's ``CycleTime``;
* nothing moves before the simulator starts (a viewer's Start, or ours with
  ``start_sim``): until then each Measures is answered with the motors at 0.

The LEDs follow the simulator's scoring rules, which only credit a signal
given on the target: ``VisitingLed`` goes on the first cycle the target sensor
fires, ``ReturningLed`` a later cycle while it still fires (the robot stops
there when it finds the target), and ``EndLed`` when the agent says it is
home.  The simulator scores the return by the distance left at ``EndLed``, so
the proof walk after the visit costs time, not points.
"""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import asdict, replace

from pathfinder.ciberrato.client import CiberRatoClient, CiberRatoError
from pathfinder.ciberrato.client import LinkLost as ClientLinkLost
from pathfinder.ciberrato.config import ClientConfig
from pathfinder.ciberrato.protocol import Actions, Measures, RobotStatus, SimParameters
from pathfinder.clock import Clock, ManualClock
from pathfinder.config import FULL_SPEED, IRModelConfig, RobotConfig
from pathfinder.connection import (
    Command,
    CommandResult,
    CompetitionStatus,
    Indicators,
    LinkLost,
    LinkState,
    LinkStatus,
    Observation,
    RobotConnection,
    RobotConnectionError,
)
from pathfinder.connection import RobotStatus as StatusBits
from pathfinder.results import SourceKind
from pathfinder.robots.ciberrato import IR_SENSOR_COUNT, ROBOT, UNIT_M


class CiberRatoConnection(RobotConnection):
    def __init__(self, config: ClientConfig, clock: Clock, *, unit_m: float = UNIT_M) -> None:
        self.config = config
        self.clock = clock
        self.unit_m = unit_m
        self.robot = ROBOT.config
        self.client: CiberRatoClient | None = None
        self.parameters: SimParameters | None = None
        self.latencies_ns: list[int] = []  # Measures arrival → its Actions leaving
        self.truth: RobotStatus | None = None  # the viewer's true pose and score (start_sim)
        self._state = LinkState.DISCONNECTED
        self._detail = ""
        self._armed = False
        self._estopped = False
        self._started = False
        self._in_hand: Measures | None = None  # the Measures the next Actions answers
        self._last: Measures | None = None
        self._command_from: int | None = None  # the cycle the last Actions sent drives from
        self._wanted = Indicators()  # what the agent signals
        self._visited_at: int | None = None  # Time we lit VisitingLed
        self._returned_at: int | None = None  # …ReturningLed
        self._ended_at: int | None = None  # …EndLed
        self._return_taken = False  # the simulator's Leds showed ReturningLed on the target
        self._visit_taken = False  # the simulator's Leds showed VisitingLed (the visit counts)
        self.collisions = 0  # collision events: a flagged cycle after an unflagged one
        self._colliding = False
        self._cycle_s = self.robot.cycle_ms / 1000.0
        self._answered = asyncio.Event()
        self.late_answers = 0  # Measures the runtime did not answer within a cycle
        self.bad_messages = 0  # other robots' <Message>s dropped unread (no usable From, too long)
        self._robot_clock: ManualClock | None = None  # a lockstep simulator's Time, in seconds

    # -- set-up ---------------------------------------------------------------------

    def use_profile(self, robot: RobotConfig, ir: IRModelConfig) -> None:
        if len(robot.ir_sensors) > IR_SENSOR_COUNT:
            raise RobotConnectionError(
                f"a CiberRato robot has {IR_SENSOR_COUNT} IR sensors; profile {robot.name!r} names "
                f"{len(robot.ir_sensors)}"
            )
        if robot.ground_sensors != 1:
            raise RobotConnectionError(
                f"a CiberRato robot has one target sensor; profile {robot.name!r} "
                f"expects {robot.ground_sensors}"
            )
        self.robot = robot
        self._cycle_s = robot.cycle_ms / 1000.0

    async def connect(self) -> None:
        if self._state is LinkState.CLOSED:
            raise RobotConnectionError("this CiberRato connection was closed; make a new one")
        if self.client is not None:
            return
        client = CiberRatoClient(
            self.config,
            clock=self.clock,
            latency_sink=self._latency,
            status_sink=self._status,
            ir_angles=tuple(s.angle_deg for s in self.robot.ir_sensors),
        )
        self._state = LinkState.CONNECTING
        self._detail = f"registering with {client.where}"
        try:
            self.parameters = await client.open()
        except CiberRatoError as exc:
            client.close()
            self._state = LinkState.DISCONNECTED
            raise RobotConnectionError(str(exc)) from None
        self.client = client
        if self.parameters.lockstep:
            self._robot_clock = ManualClock()
        self._state = LinkState.LIVE
        self._detail = "waiting for the simulator's Start"

    async def close(self) -> None:
        if self._state is LinkState.CLOSED:
            return
        if self.client is not None:
            self.client.send_out_of_cycle(Actions(0.0, 0.0))
            self.client.close()
        self._state = LinkState.CLOSED

    @property
    def leds_sent(self) -> dict[str, int | None]:
        """The cycle each signal went out (None: not yet), for the summary."""
        return {
            "visiting": self._visited_at,
            "returning": self._returned_at,
            "end": self._ended_at,
        }

    def robot_clock(self) -> Clock | None:
        """A lockstep simulator (our emulator's ``Lockstep``) waits for us: its Time is the clock.

        Against the real simulator's timer a slow answer is a late one, judged
        on the wall clock; in lockstep nothing is late, however long the
        machine takes, and several robots in one lab run the same every time.
        """
        return self._robot_clock

    def _latency(self, ns: int) -> None:
        if len(self.latencies_ns) < 200_000:
            self.latencies_ns.append(ns)

    def _status(self, status: RobotStatus) -> None:
        self.truth = status

    # -- the cycle ----------------------------------------------------------------------

    async def _answer_in_hand(self) -> None:
        """Let the runtime answer the Measures in hand before reading on (one cycle at most).

        The poller reads ahead; the client would otherwise answer the Measures in
        hand with an empty Actions the moment the next read starts.
        """
        if self._in_hand is None or self.parameters is None:
            return
        self._answered.clear()
        got = asyncio.ensure_future(self._answered.wait())
        # In lockstep the simulator waits for this answer: so may we, short of a lost link.
        wait_s = (
            self.config.lost_after_s
            if self._robot_clock is not None
            else self.parameters.cycle_time / 1000.0
        )
        tick = asyncio.ensure_future(self.clock.sleep(wait_s))
        try:
            await asyncio.wait({got, tick}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            got.cancel()
            tick.cancel()
        if self._in_hand is not None:
            self.late_answers += 1  # the client answers it (motors unchanged)
            self._in_hand = None

    async def _next(self) -> Measures:
        client = self.client
        if client is None or self._state is LinkState.CLOSED:
            raise LinkLost("the CiberRato connection is closed")
        await self._answer_in_hand()
        try:
            return await client.newest_measures()
        except ClientLinkLost as exc:
            self._state = LinkState.LOST
            raise LinkLost(str(exc)) from None

    async def read_observation(self) -> Observation:
        m = await self._next()
        while not self._started:
            if m.start_button or m.time > 0:
                self._started = True
                self._detail = ""
                break
            assert self.client is not None
            self.client.send_actions(Actions(0.0, 0.0))  # nothing moves before Start anyway
            self.client.start_again_if_due()  # a Start the simulator was not ready for
            m = await self._next()
        self._in_hand = self._last = m
        if self._robot_clock is not None:
            self._robot_clock.set(max(self._robot_clock.now(), m.time * self._cycle_s))
        if m.collision and not self._colliding:
            self.collisions += 1
        self._colliding = bool(m.collision)
        unit = self.unit_m
        ranges = tuple(
            _distance_m(m.ir[i] if i < len(m.ir) else None, unit)
            for i in range(len(self.robot.ir_sensors))
        )
        on_target = m.ground is not None and m.ground >= 0
        self.bad_messages += m.bad_messages
        status = StatusBits.ARMED if self._armed else 0
        if self._estopped:
            status |= StatusBits.ESTOP
        return Observation(
            m.time * self._cycle_s,
            ranges,
            (on_target,),
            None,
            None if m.compass is None else math.radians(m.compass),
            int(status),
            (self._robot_clock or self.clock).now(),
            0,
            bool(m.collision),
            m,  # the Measures itself: the dashboard's raw view reads its ``ir`` in order
            None if self._command_from is None else self._command_from * self._cycle_s,
            m.messages,
            self._return_credited(m, on_target),
        )

    def indicate(self, indicators: Indicators) -> None:
        self._wanted = indicators

    def _return_credited(self, m: Measures, on_target: bool) -> bool:
        """Whether the simulator has accepted the return: the ReturningLed this connection gave
        on the target shows taken.  From then on the score counts only the distance left
        home (a ReturningLed given on the target again would only restart that count), so the
        agent may go home from wherever it stands.  Latched here, as the Measures is read:
        a Measures left unanswered (the runtime late) never reaches ``_leds_now``, and the
        robot may be off the target by the next one."""
        if self._returned_at is not None and on_target and m.leds.returning:
            self._return_taken = True
        return self._return_taken

    def _leds_now(self) -> Indicators:
        """The LEDs this cycle: each signal given once, where and when the simulator credits it.

        The simulator reads the LEDs every cycle and penalises VisitingLed left on
        off the target, so each one is a pulse: VisitingLed the first cycle the
        target sensor fires, ReturningLed a later cycle still on the target (not
        together: then the return is not credited), EndLed once home.  Each of the first
        two is given again every cycle on the target until the simulator's Leds show it
        taken: the timer applies only the newest Actions of a tick, so a pulse answered
        late is overwritten by the next answer's Off.  ReturningLed waits for the visit to
        show: given before the simulator counted the visit, it ends the robot's run where
        it stands (the simulator sets it FINISHED and it never moves again).
        """
        m = self._last
        on_target = m is not None and m.ground is not None and m.ground >= 0
        visiting = returning = end = False
        if m is not None:
            if self._visited_at is not None and m.leds.visiting:
                self._visit_taken = True
            self._return_credited(m, on_target)  # latches _return_taken
            if not self._visit_taken:
                if on_target:
                    visiting = True
                    if self._visited_at is None:
                        self._visited_at = m.time
            elif not self._return_taken and on_target and m.time > self._visited_at:
                returning = True
                if self._returned_at is None:
                    self._returned_at = m.time
            if self._wanted.end and self._ended_at is None:
                end, self._ended_at = True, m.time
            elif self._ended_at is not None:
                end = True  # home: the run is over, the signal may stay
        return Indicators(visiting, returning, end)

    async def send_motors(self, left: int, right: int, ttl_ms: int = 200) -> None:
        client = self.client
        if client is None or self._state is LinkState.CLOSED:
            raise LinkLost("the CiberRato connection is closed")
        if not self._armed or self._estopped:
            left = right = 0
        scale = self.robot.command_max / FULL_SPEED
        leds = self._leds_now()
        actions = Actions(
            left * scale,
            right * scale,
            visiting_led=leds.visiting,
            returning_led=leds.returning,
            end_led=leds.end,
        )
        if self._in_hand is None:
            client.send_out_of_cycle(actions)  # a stop between cycles (halt, e-stop), or late
            if self._last is not None:
                self._command_from = self._drives_from(self._last, client)
            return
        self._command_from = self._drives_from(self._in_hand, client)
        self._in_hand = None
        if self._wanted.say:  # one Say per cycle, with the answer (the agent's words, checked)
            actions = replace(actions, say=self._wanted.say)
        client.send_actions(actions)
        self._answered.set()

    def _drives_from(self, answered: Measures, client: CiberRatoClient) -> int:
        """The first cycle an Actions sent now drives: the simulator's timer takes the newest
        Actions at each tick, so an answer sent k cycles after its Measures arrived drives
        from k cycles later than a prompt one (a lockstep simulator waits for it)."""
        prompt = answered.time + 1
        if self._robot_clock is not None or self.parameters is None or not answered.received_ns:
            return prompt
        cycle_ns = self.parameters.cycle_time * 1_000_000
        late = (time.perf_counter_ns() - answered.received_ns) // cycle_ns if cycle_ns > 0 else 0
        newest = client.last_time if client.last_time is not None else answered.time
        return max(prompt + int(late), newest + 1)

    async def command(self, command: Command) -> CommandResult:
        if command is Command.ARM:
            if self._estopped:
                return CommandResult.REFUSED
            self._armed = True
        elif command is Command.DISARM:
            self._armed = False
        elif command is Command.ESTOP:
            self._estopped = True
            self._armed = False
            if self.client is not None:
                self.client.send_out_of_cycle(Actions(0.0, 0.0))
        elif command is Command.CLEAR_ESTOP:
            self._estopped = False
        return CommandResult.DONE  # RESET_ODOMETRY: there is none to reset

    def status(self) -> LinkStatus:
        client = self.client
        detail = self._detail
        if not detail and self._last is not None and self.parameters is not None:
            detail = f"cycle {self._last.time} of {self.parameters.sim_time}"
        return LinkStatus(
            kind=SourceKind.CIBERRATO,
            state=self._state,
            cycle_ms=self.parameters.cycle_time if self.parameters else None,
            counters=(
                {
                    **asdict(client.stats),
                    "late_answers": self.late_answers,
                    "bad_messages": self.bad_messages,
                }
                if client is not None
                else {}
            ),
            detail=detail,
        )

    # -- the competition ------------------------------------------------------------------

    def time_limit_s(self) -> float | None:
        if self.parameters is None:
            return None
        return self.parameters.sim_time * self._cycle_s

    def competition(self) -> CompetitionStatus | None:
        m = self._last
        if m is None or self.parameters is None:
            return None
        score = m.score
        truth = self.truth
        source = score if score is not None else (truth.score if truth is not None else None)
        return CompetitionStatus(
            time=m.time,
            sim_time=self.parameters.sim_time,
            score=None if source is None else source.score,
            collisions=self.collisions if source is None else source.collisions,
            arrival_time=None if source is None else source.arrival_time,
            returning_time=None if source is None else source.returning_time,
            # what this run has signalled (the LEDs themselves are one-cycle pulses)
            indicators=Indicators(
                self._visited_at is not None,
                self._returned_at is not None,
                self._ended_at is not None,
            ),
            state=None if truth is None else truth.state.value,
        )


def _distance_m(value: float | None, unit_m: float) -> float:
    """An IR value (≈ 1 / distance in lab units, 0.1 steps, noisy) as metres; inf: nothing."""
    if value is None or not math.isfinite(value) or value <= 0:
        return math.inf  # far from every wall the noise can push a value to 0 or below
    return unit_m / value
