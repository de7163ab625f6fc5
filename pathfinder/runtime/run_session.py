"""One run, from a fresh robot connection to home: the actors under one TaskGroup.

The data path reads in one direction — robot → poller → filter → arbiter →
slewer → robot — with the mapper and the telemetry hub listening.  The one
TaskGroup owns every actor: when the agent is done, or any actor fails, or
the link is lost, the group is cancelled as a whole and the motors are set
to zero before anything else happens.
"""

from __future__ import annotations

import asyncio
import contextlib
import time

from pathfinder.agent.motion import SlewLimiter
from pathfinder.agent.sensor_filters import SensorFilter
from pathfinder.agent.step import Agent
from pathfinder.clock import Clock
from pathfinder.connection import (
    Command,
    CommandResult,
    CompetitionStatus,
    LinkLost,
    LinkState,
    RobotConnection,
    RobotConnectionError,
)
from pathfinder.results import Outcome
from pathfinder.runtime.arbiter import ArbiterActor
from pathfinder.runtime.filter import FilterActor
from pathfinder.runtime.mailbox import Mailbox
from pathfinder.runtime.mapper import MapperActor
from pathfinder.runtime.poller import SensorPoller
from pathfinder.runtime.run_config import RunConfig
from pathfinder.runtime.slewer import MotorSlewer
from pathfinder.runtime.source import RobotSource
from pathfinder.telemetry.hub import TelemetryHub
from pathfinder.telemetry.messages import (
    LinkMessage,
    competition_message,
    log_message,
    robot_message,
)

_LINK_POLL_S = 0.25  # how soon a change of link state reaches the viewers
_LINK_EVERY = 4  # polls: counters once a second


class _RunComplete(Exception):
    """Raised inside the task group to end it once the agent is done."""


class RunSession:
    def __init__(
        self, source: RobotSource, config: RunConfig, clock: Clock, hub: TelemetryHub, run_id: int
    ) -> None:
        self.source = source
        self.config = config
        self.clock = clock
        self.hub = hub
        self.run_id = run_id
        self.link = source.link_config  # MOTORS ttl and staleness: the link's rule
        self.agent = Agent(config, source.arena)
        self.filter = SensorFilter(
            config.filter, config.robot, config.ir, self.agent.origin, config.dead_reckoning
        )
        self.slew = SlewLimiter(config.motion.slew_step)
        rc = config.runtime
        self.readings = Mailbox(rc.queue_size, "readings")
        self.perceptions = Mailbox(rc.queue_size, "perceptions")
        self.requests = Mailbox(rc.queue_size, "motor requests")
        self.offsets = Mailbox(64, "offsets")
        # Dead reckoning: the commands sent reach the filter (only for robots without odometry).
        self.commands: Mailbox[tuple[int, int]] | None = (
            Mailbox(rc.queue_size, "commands sent") if self.filter.reckoner is not None else None
        )
        self.map_events = Mailbox(1, "map events")
        self.connection: RobotConnection | None = None
        self.poller: SensorPoller | None = None
        self.slewer: MotorSlewer | None = None
        self.arbiter: ArbiterActor | None = None
        self.mapper: MapperActor | None = None
        self._link_watch: asyncio.Task[None] | None = None
        self._competition_shown: CompetitionStatus | None = None  # the last one published
        self.wall_time = 0.0
        self.cpu_time = 0.0  # this process's CPU time: a steadier speed measure on a busy machine
        self.outcome: Outcome | None = None

    # -- lifecycle --------------------------------------------------------------

    async def connect(self) -> None:
        """Reach the robot (the handshake) without arming it, so its link shows before start."""
        self.connection = self.source.connect(self.clock)
        self.connection.use_profile(self.config.robot, self.config.ir)
        await self.connection.connect()
        limit = self.connection.time_limit_s()
        if limit is not None:  # the robot's world sets the competition's clock
            self.agent.set_time_limit(limit)
        self._build_actors()
        self._link_watch = asyncio.create_task(self._watch_link(), name="link watch")
        assert self.mapper is not None
        self.hub.publish(robot_message(self.config.robot, self.run_id))  # before any sensors
        self.mapper.publish_now(0.0)

    async def open(self) -> None:
        await self.connect()
        await self._arm()

    async def resume(self) -> None:
        """Start again after a stop or a lost link: re-arm, keep the map.

        A robot that rebooted meanwhile (new boot id) starts its odometry over
        where it stands, so the filter re-bases it on the pose we believed.
        """
        assert self.connection is not None
        status = self.connection.status()
        if status.state is not LinkState.LIVE:
            raise RobotConnectionError(
                f"the link is {status.state.value}; start again once it is live"
            )
        # A loss from while we were not driving: the user has seen it live again.
        self.connection.discard_pending_loss()
        if self.connection.boot_changed:
            self.offsets.drain()  # corrections of the old odometry: the pose already holds them
            self.filter.rebase(self.agent.ctx.pose)
            self.agent.rebase()
            self.connection.clear_boot_changed()
            t = self.arbiter.t if self.arbiter else 0.0
            self.hub.publish(
                log_message(self.run_id, t, "the robot rebooted: odometry re-based", "warning")
            )
        await self._arm()

    async def wait_live(self, timeout_s: float) -> bool:
        """Wait (on the run's clock) until the link is live again; False on timeout."""
        assert self.connection is not None
        deadline = self.clock.now() + timeout_s
        while self.connection.status().state is not LinkState.LIVE:
            if self.clock.now() >= deadline:
                return False
            await self.clock.sleep(_LINK_POLL_S)
        return True

    async def _arm(self) -> None:
        assert self.connection is not None
        result = await self.connection.command(Command.ARM)
        if result is not CommandResult.DONE:
            raise RobotConnectionError(f"the robot refused to arm ({result.name.lower()})")

    def _build_actors(self) -> None:
        assert self.connection is not None
        truth = self.connection.ground_truth()
        on_grid = self.source.true_pose_on_grid
        self.poller = SensorPoller(self.connection, self.readings, self.hub)
        self.slewer = MotorSlewer(
            self.slew,
            self.requests,
            self.connection,
            self.hub,
            self.run_id,
            self.link.motors_ttl_ms,
            self.commands,
        )
        self.arbiter = ArbiterActor(
            self.agent,
            self.perceptions,
            self.requests,
            self.offsets,
            self.map_events,
            self.hub,
            self.connection.robot_clock() or self.clock,  # staleness is judged in robot time
            self.config.runtime,
            self.link.stale_s,
            self.run_id,
            truth_pose=(lambda: on_grid(truth.true_pose)) if truth is not None else None,
        )
        self.filter_actor = FilterActor(
            self.filter,
            self.readings,
            self.offsets,
            self.perceptions,
            self.hub,
            self.run_id,
            tuple(s.name for s in self.config.robot.ir_sensors),
            self.commands,
        )
        self.mapper = MapperActor(
            self.agent,
            self.map_events,
            self.hub,
            self.run_id,
            lambda: self.agent.ctx.perception.t if self.agent.ctx.perception else 0.0,
            self.config.runtime.map_full_every_s,
        )

    async def run(self) -> Outcome:
        """Drive the robot until the agent is done; returns the outcome."""
        assert self.arbiter is not None and self.poller and self.slewer and self.mapper
        self.arbiter.done.clear()
        started, cpu_started = time.perf_counter(), time.process_time()
        try:
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self.poller.run(), name="poller")
                tg.create_task(self.filter_actor.run(), name="filter")
                tg.create_task(self.arbiter.run(), name="arbiter")
                tg.create_task(self.slewer.run(), name="slewer")
                tg.create_task(self.mapper.run(), name="mapper")
                tg.create_task(self._supervise(), name="supervisor")
        except* _RunComplete:
            pass
        except* LinkLost as group:
            raise group.exceptions[0] from None
        except* Exception as group:
            raise group.exceptions[0] from None
        finally:
            self.wall_time += time.perf_counter() - started
            self.cpu_time += time.process_time() - cpu_started
            await self.halt()
        self.outcome = self.arbiter.outcome or Outcome.ERROR
        self.mapper.publish_now(self.arbiter.t)
        self._publish_competition()  # the final score, without waiting for the next watch
        return self.outcome

    async def _supervise(self) -> None:
        assert self.arbiter is not None
        await self.arbiter.done.wait()
        raise _RunComplete

    async def halt(self) -> None:
        """Motors to zero now, skipping the slew limiter; best effort on a dead link."""
        self.slew.reset()
        if self.connection is not None:
            if self.commands is not None:
                self.commands.put((0, 0))
            with contextlib.suppress(Exception):
                await self.connection.send_motors(0, 0, self.link.motors_ttl_ms)

    async def estop(self) -> str:
        """Zero the motors first, then latch the robot's e-stop; say how it went.

        The robot must stop even if the ESTOP command is never acknowledged
        (a flaky cable): then DISARM is tried, and the answer says so.
        """
        await self.halt()
        if self.connection is None:
            return "emergency stop"
        try:
            result = await self.connection.command(Command.ESTOP)
        except Exception as exc:
            result, why = None, str(exc)
        else:
            why = f"the robot answered {result.name.lower()}"
        if result is CommandResult.DONE:
            return "emergency stop"
        await self.halt()
        try:
            disarmed = await self.connection.command(Command.DISARM) is CommandResult.DONE
        except Exception:
            disarmed = False
        message = f"emergency stop NOT confirmed by the robot ({why}); " + (
            "it was disarmed instead" if disarmed else "it did not confirm DISARM either: cut power"
        )
        t = self.arbiter.t if self.arbiter else 0.0
        self.hub.publish(log_message(self.run_id, t, message, "error"))
        return message

    async def clear_estop(self) -> None:
        """Release the robot's e-stop latch (it stays disarmed until the next start)."""
        if self.connection is not None:
            with contextlib.suppress(Exception):
                await self.connection.command(Command.CLEAR_ESTOP)

    async def _watch_link(self) -> None:
        """Publish the link's state on every change and its counters once a second.

        It runs for the session's whole life, not only while a run is driven:
        a link lost while stopped or paused must reach the connection pill too.
        A scoring simulator's status (score, LEDs, cycles) is watched here as
        well, so the control cycle does no work for the competition panel.
        """
        assert self.connection is not None
        last = None
        ticks = 0
        while True:
            if self.hub.subscriber_count:  # nobody listening (a headless run): nothing to do
                status = self.connection.status()
                if status.state is not last or ticks % _LINK_EVERY == 0:
                    last = status.state
                    link: LinkMessage = {
                        "type": "link",
                        "run_id": self.run_id,
                        "status": status.to_json(),
                        # cycles the agent missed (real robots): the page warns while they grow
                        "stale_cycles": self.arbiter.stale_cycles if self.arbiter else 0,
                    }
                    self.hub.publish(link)
                self._publish_competition()
            ticks += 1
            await self.clock.sleep(_LINK_POLL_S)

    def _publish_competition(self) -> None:
        """Publish the simulator's competition status if it changed since the last one shown.

        Nothing is marked shown while nobody listens, so the first viewer to
        subscribe gets the current status at the next poll.
        """
        if self.connection is None or not self.hub.subscriber_count:
            return
        status = self.connection.competition()
        if status is None or status == self._competition_shown:
            return
        self._competition_shown = status
        t = self.arbiter.t if self.arbiter else 0.0
        self.hub.publish(competition_message(self.run_id, t, status))

    async def close(self) -> None:
        task, self._link_watch = self._link_watch, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        if self.connection is not None:
            await self.halt()
            with contextlib.suppress(Exception):
                await self.connection.command(Command.DISARM)
            await self.connection.close()
