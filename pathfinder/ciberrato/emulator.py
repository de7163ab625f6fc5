"""A CiberRato-compatible simulator of our own, so tests and CI need no GPL binary.

It speaks the protocol of the real simulator (UDP, one XML document per
datagram, a socket per client whose port is the reply's source port) and runs
the CiberRato robot's published models (``physics``) and default scoring
(``scoring``) on any lab our maze reader loads.  It is written from the
protocol description in docs/ciberrato.md, not from the simulator's code.

A cycle does what the real one does, in the same order: actions that arrived
since the last cycle are already applied (the last value of each attribute
wins), then, if running, Time += 1, motors, moves, collisions, sensors and
scores; then Measures to every robot (with what every robot within ``HEAR_UNITS``
said since the last cycle, its own words included) and one ``<Robot>`` status per robot to
every viewer; Start/Stop and the end of the run take effect last.

Two clocks drive it: every ``cycle_ms`` on a ``Clock`` (the real simulator's
timer), or ``lockstep``, where a cycle runs as soon as every robot has
answered the last Measures (or after ``lockstep_idle_s`` without answers),
so a whole run takes as long as its round trips.  Lockstep waits for every
robot that has not signalled home (EndLed) and whose port is still open, and
it says so in its Reply (``Lockstep="On"``, our own attribute) so that the
client judges lateness on the simulator's Time, not the wall clock: several
robots in one lab then run the same every time, however loaded the machine.
With ``robots`` set, or in lockstep, the noise is drawn from the seed from the
Start on, and robots are moved in Id order, so how long registering took changes nothing.
A registration or a viewer command runs a cycle at once only when no robot
owes an answer, so that no robot is left a Measures behind for the rest of
the run.

Sockets are what a stranger can make it spend: a refusal is answered from the
main port (no socket), a robot gets its socket before it is stored (if the
socket cannot be made, the registration is refused and nothing is held), and
viewers are capped (``max_viewers``; a new one beyond it replaces the oldest),
dropped once their port is unreachable and expire after ``viewer_ttl_s``
without a datagram.  The sockets of robots and viewers are connected to the
address that registered, so the kernel delivers Actions and Start/Stop only
from it; anything else that arrives is counted (``foreign``) and dropped.

Not emulated: requestable sensors and latencies (PathFinder uses neither),
the beacon sensor, the viewer's LabReq/GridReq/Reset, and the
real simulator's habit of stopping reading a robot's queue at a bad datagram.
"""

from __future__ import annotations

import asyncio
import logging
import math
import random
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import Enum
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import cast

from pathfinder.ciberrato.config import EmulatorConfig
from pathfinder.ciberrato.physics import Body, Lab, Physics, hears
from pathfinder.ciberrato.protocol import (
    HEAR_UNITS,
    IR_SENSOR_COUNT,
    Leds,
    Measures,
    ProtocolError,
    RobotRegistration,
    RobotState,
    RobotStatus,
    SimParameters,
    ViewerCommand,
    encode_measures,
    encode_reply,
    encode_robot_status,
    parse_actions,
    parse_client_message,
    parse_viewer_command,
)
from pathfinder.ciberrato.scoring import LedInputs, Scorer
from pathfinder.ciberrato_xml import read as read_xml
from pathfinder.clock import Clock, MonotonicClock
from pathfinder.limits import MAX_MAZE_FILE_BYTES, TooLarge, read_capped
from pathfinder.maze.lab_xml import number, read_elements, unit_cell
from pathfinder.maze.model import Maze, MazeError
from pathfinder.robots.ciberrato import DEFAULT_IR_ANGLES, UNITS_PER_CELL

Address = tuple[str, int]
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StartPose:
    """A grid ``<Position>``: centre in units and heading in radians."""

    x: float
    y: float
    theta: float


def start_poses(maze: Maze, grid: Traversable | None) -> list[StartPose]:
    """Every ``<Position>`` of a grid file (robot Id k starts at the k-th), else the maze's start.

    The maze reader keeps only the first position; the emulator needs them all
    because their count is the number of robots it accepts.  ``grid`` is a
    path or a built-in's resource (``pathfinder.maze.files.resolve_grid``).
    """
    if grid is not None:
        source = str(grid)
        try:
            if isinstance(grid, Path):  # a user's file: capped like every maze reader's
                text = read_capped(grid, MAX_MAZE_FILE_BYTES).decode("utf-8")
            else:
                text = grid.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError, TooLarge) as exc:
            raise MazeError(f"{source}: cannot read the grid file: {exc}") from None
        positions = [e for e in read_elements(text, source) if e.tag == "Position" and e.depth == 1]
        for e in positions:
            unit_cell(e, source, maze.width, maze.height)  # inside the lab, or a clear error
        poses = [
            StartPose(
                number(e, "X", source),
                number(e, "Y", source),
                math.radians(number(e, "Dir", source)),
            )
            for e in positions
        ]
        if poses:
            return poses
    x, y = maze.start
    u = UNITS_PER_CELL
    return [StartPose(u * (x + 0.5), u * (y + 0.5), maze.heading.angle)]


class _Socket(asyncio.DatagramProtocol):
    def __init__(self, owner: Emulator, on_datagram: _Handler, peer: Address | None = None) -> None:
        self.owner = owner
        self.on_datagram = on_datagram
        self.peer = peer  # connected to this address: the kernel filters what arrives
        self.unreachable = False
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        # The selector loop's datagram transport does not subclass DatagramTransport.
        self.transport = cast(asyncio.DatagramTransport, transport)

    def datagram_received(self, data: bytes, addr: Address) -> None:
        if self.peer is not None and addr[:2] != self.peer[:2]:
            self.owner.stats.foreign += 1
            return
        self.on_datagram(data, addr)

    def error_received(self, exc: Exception) -> None:
        self.owner.stats.send_errors += 1
        if isinstance(exc, ConnectionRefusedError):
            self.unreachable = True  # nothing listens there any more
            self.owner._wake_if_answered()  # a lockstep cycle no longer waits for this robot

    def send(self, data: bytes, addr: Address) -> None:
        if self.transport is not None and not self.transport.is_closing():
            self.transport.sendto(data, None if self.peer is not None else addr)

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()


class _Handler:
    def __call__(self, data: bytes, addr: Address) -> None: ...


@dataclass
class Robot:
    """A registered robot: its body, latched inputs, score and the socket it talks on."""

    robot_id: int
    name: str
    ir_angles: list[float]
    body: Body
    scorer: Scorer
    address: Address
    socket: _Socket | None = None
    visiting: bool = False
    returning: bool = False
    end: bool = False
    returning_sent: bool = False
    answered: bool = False
    removed: bool = False
    wall_hit: bool = False
    robot_hit: bool = False
    actions: int = 0
    say: str | None = None  # this cycle's Say (the last one that arrived), relayed next Measures
    measures_cycle: int | None = None  # lockstep: the cycle of the last Measures sent to it
    echoes: bool = False  # its Actions say which Measures they answer (``Cycle``)


@dataclass
class EmulatorStats:
    registrations: int = 0
    refusals: int = 0
    garbage: int = 0
    unsupported: int = 0
    cycles: int = 0
    measures_sent: int = 0
    send_errors: int = 0
    foreign: int = 0
    socket_errors: int = 0
    viewers_dropped: int = 0
    # Lockstep cycles run after ``lockstep_idle_s`` with a robot's answer still owed: each
    # one makes the run depend on the machine's speed, so a repeatability check reads it.
    lockstep_timeouts: int = 0


@dataclass
class Viewer:
    address: Address
    socket: _Socket
    last_heard: float = 0.0


class RunState(Enum):
    """Where the simulation is: what the Start/Stop buttons show and whether Time moves.

    The real simulator's buttons: Start shows from the cycle it is pressed, the
    clock moves from the next one; Stop holds the clock until another Start;
    the end of SimTime is final.
    """

    IDLE = "idle"  # never started: the Stop button shows
    STARTING = "starting"  # Start pressed this cycle: shown, the clock moves next cycle
    RUNNING = "running"
    STOPPED = "stopped"  # a viewer's Stop: the clock holds until another Start
    FINISHED = "finished"  # SimTime reached: nothing moves any more

    @property
    def start_button(self) -> bool:
        return self in (RunState.STARTING, RunState.RUNNING, RunState.STOPPED)

    @property
    def stop_button(self) -> bool:
        return self in (RunState.IDLE, RunState.STOPPED)


@dataclass
class _Pending:
    start: bool = False
    stop: bool = False
    commands: list[ViewerCommand] = field(default_factory=list)


class Emulator:
    """The simulator: ``await open()`` binds the main port, ``run()`` drives the cycles."""

    def __init__(
        self,
        maze: Maze,
        config: EmulatorConfig | None = None,
        *,
        poses: Sequence[StartPose] | None = None,
        clock: Clock | None = None,
        lab_name: str | None = None,
        grid_name: str | None = None,
    ) -> None:
        self.maze = maze
        self.config = config or EmulatorConfig()
        self.clock = clock or MonotonicClock()
        self.lab = Lab.from_maze(maze)
        self.poses = list(poses) if poses else start_poses(maze, None)
        self.rng = random.Random(self.config.seed)
        self.physics = Physics(
            self.lab,
            self.rng,
            motors_noise=self.config.motors_noise,
            obstacle_noise=self.config.obstacle_noise,
            compass_noise=self.config.compass_noise,
            line_true_prob=self.config.line_sensor_true_prob,
        )
        self.home_cells = maze.distances_from([maze.start])
        self._homes: dict[int, dict] = {}  # each robot's own start: its home distances
        self.gps_offset = (self.rng.uniform(0, 1000), self.rng.uniform(0, 1000))
        self.parameters = SimParameters(
            SimTime=self.config.sim_time,
            CycleTime=round(self.config.cycle_ms),
            CompassNoise=self.config.compass_noise,
            ObstacleNoise=self.config.obstacle_noise,
            MotorsNoise=self.config.motors_noise,
            GPS=self.config.gps,
            GPSLinNoise=self.config.gps_lin_noise,
            ScoreSensor=self.config.score_sensor,
            NBeacons=1,
            CollisionWallPenalty=self.config.collision_wall_penalty,
            CollisionRobotPenalty=self.config.collision_robot_penalty,
            Lab=lab_name,
            Grid=grid_name,
            Lockstep=self.config.lockstep,
        )
        self.robots: dict[int, Robot] = {}
        self.viewers: list[Viewer] = []
        self.stats = EmulatorStats()
        self.time = 0
        self.state = RunState.IDLE
        self._pending = _Pending()
        self._held_start = False  # a Start waiting for ``config.robots`` registrations
        self._main: _Socket | None = None
        self._wake = asyncio.Event()
        self._closed = False
        self._registering: set[asyncio.Task[None]] = set()

    @property
    def running(self) -> bool:
        """Time moves this cycle."""
        return self.state is RunState.RUNNING

    @property
    def finished(self) -> bool:
        return self.state is RunState.FINISHED

    # -- sockets ----------------------------------------------------------------------------

    @property
    def port(self) -> int:
        if self._main is None or self._main.transport is None:
            raise RuntimeError("the emulator is not open")
        return int(self._main.transport.get_extra_info("sockname")[1])

    async def _socket(
        self, handler: _Handler, port: int = 0, peer: Address | None = None
    ) -> _Socket:
        loop = asyncio.get_running_loop()
        _, sock = await loop.create_datagram_endpoint(
            lambda: _Socket(self, handler, peer),
            local_addr=(self.config.host, port),
            remote_addr=peer[:2] if peer is not None else None,
        )
        return sock

    async def _client_socket(self, handler: _Handler, peer: Address) -> _Socket | None:
        """A socket for one client, or None (counted, logged once) when none can be made."""
        try:
            return await self._socket(handler, peer=peer)
        except OSError as exc:  # out of file descriptors, typically
            self.stats.socket_errors += 1
            if self.stats.socket_errors == 1:
                log.error("cannot open a socket for %s: %s (counting the rest)", peer, exc)
            return None

    def _refuse(self, addr: Address) -> None:
        """A refusal goes out of the main port: it costs no socket."""
        self.stats.refusals += 1
        if self._main is not None:
            self._main.send(encode_reply(None), addr)

    async def open(self) -> int:
        """Bind the main port (``config.port``, 0 = any free one); returns the port."""
        self._main = await self._socket(self._on_main, self.config.port)
        return self.port

    def close(self) -> None:
        self._closed = True
        self._wake.set()  # a lockstep loop waiting for answers sees the close at once
        sockets = [self._main, *(r.socket for r in self.robots.values())]
        sockets += [v.socket for v in self.viewers]
        for sock in sockets:
            if sock is not None and sock.transport is not None:
                sock.transport.close()
        self._main = None

    # -- registration -----------------------------------------------------------------------

    def _on_main(self, data: bytes, addr: Address) -> None:
        try:
            message = parse_client_message(data)
        except ProtocolError:
            self.stats.garbage += 1  # the real simulator answers these with silence too
            return
        # The loop keeps only a weak reference to a task: hold it until it is done.
        task = asyncio.get_running_loop().create_task(self._register(message, addr))
        self._registering.add(task)
        task.add_done_callback(self._registering.discard)

    async def _register(self, message: object, addr: Address) -> None:
        if isinstance(message, RobotRegistration):
            if self._free_position(message) is None:
                self._refuse(addr)
                return
            holder: list[Robot] = []

            def on_actions(data: bytes, _addr: Address) -> None:
                if holder:  # a datagram may beat the robot's creation by a loop turn
                    self._on_actions(holder[0], data)

            sock = await self._client_socket(on_actions, addr)
            robot_id = self._free_position(message)  # again: another may have taken it
            if sock is None or robot_id is None or self._closed:
                if sock is not None:
                    sock.close()
                self._refuse(addr)
                return
            angles = [math.radians(a) for a in DEFAULT_IR_ANGLES]
            for k, degrees in message.ir_angles.items():
                if 0 <= k < IR_SENSOR_COUNT:
                    angles[k] = math.radians(degrees)
            pose = self.poses[robot_id - 1]
            robot = Robot(
                robot_id,
                message.name,
                angles,
                Body(pose.x, pose.y, pose.theta),
                Scorer(
                    wall_penalty=self.config.collision_wall_penalty,
                    robot_penalty=self.config.collision_robot_penalty,
                ),
                addr,
                socket=sock,
            )
            holder.append(robot)
            robot.answered = True  # owes nothing: in lockstep its first Measures may go out
            self.robots[robot_id] = robot
            sock.send(encode_reply(self.parameters), addr)
            self.stats.registrations += 1
            if self.config.start_on_register and self.state is RunState.IDLE:
                self._pending.start = True
        else:
            again = next((v for v in self.viewers if v.address == addr), None)
            if again is not None:  # a viewer registering anew keeps its socket
                again.last_heard = self.clock.now()
                again.socket.send(encode_reply(self.parameters), addr)
                return
            holder_v: list[Viewer] = []

            def on_viewer(data: bytes, _addr: Address) -> None:
                if holder_v:
                    self._on_viewer(holder_v[0], data)

            vsock = await self._client_socket(on_viewer, addr)
            if vsock is None or self._closed:
                if vsock is not None:
                    vsock.close()
                self._refuse(addr)
                return
            viewer = Viewer(addr, vsock, self.clock.now())
            holder_v.append(viewer)
            self.viewers.append(viewer)
            while len(self.viewers) > self.config.max_viewers:
                self._drop_viewer(self.viewers[0])  # the oldest makes room
            vsock.send(encode_reply(self.parameters), addr)
        self._wake_if_answered()

    def _drop_viewer(self, viewer: Viewer) -> None:
        self.viewers.remove(viewer)
        viewer.socket.close()
        self.stats.viewers_dropped += 1

    def _expire_viewers(self) -> None:
        """Viewers whose port is unreachable, or silent for ``viewer_ttl_s``, are dropped."""
        oldest = self.clock.now() - self.config.viewer_ttl_s
        for viewer in [v for v in self.viewers if v.socket.unreachable or v.last_heard < oldest]:
            self._drop_viewer(viewer)

    def _wake_if_answered(self) -> None:
        """In lockstep a cycle runs only once no robot owes an answer.

        Running one for a registration or a viewer command while a robot is
        still thinking would leave it a Measures behind for the rest of the run.
        """
        if not self._owed():
            self._wake.set()

    def _owed(self) -> bool:
        """Whether a robot owes an answer to the last Measures (lockstep waits for it)."""
        return any(not r.answered for r in self.robots.values() if self._owes_answers(r))

    @staticmethod
    def _owes_answers(robot: Robot) -> bool:
        """A robot that said it is home (EndLed), or whose port is closed, may stop answering.

        Every other robot is waited for, however long it thinks: that is what
        makes a run of several robots as repeatable as one robot's.
        """
        unreachable = robot.socket is not None and robot.socket.unreachable
        return not robot.removed and not robot.end and not unreachable

    def _free_position(self, message: RobotRegistration) -> int | None:
        if message.beacon:
            return None  # our labs keep their beacon on the target, as PathFinder labs do
        if message.robot_id == 0:
            free = [k for k in range(1, len(self.poses) + 1) if k not in self.robots]
            return free[0] if free else None
        if message.robot_id > len(self.poses) or message.robot_id in self.robots:
            return None
        return message.robot_id

    # -- inbound during the run -------------------------------------------------------------

    def _on_actions(self, robot: Robot, data: bytes) -> None:
        try:
            request = parse_actions(data)
        except ProtocolError:
            self.stats.garbage += 1
            return
        body = robot.body
        if request.left is not None:
            body.in_left = request.left
        if request.right is not None:
            body.in_right = request.right
        if request.visiting_led is not None:
            robot.visiting = request.visiting_led
        if request.returning_led is not None:
            robot.returning = request.returning_led
            robot.returning_sent = robot.returning_sent or request.returning_led
        if request.end_led is not None:
            robot.end = request.end_led
        if request.say is not None:
            robot.say = request.say
        robot.actions += 1
        if self._answers_last_measures(robot, request.cycle):
            robot.answered = True
            self._wake_if_answered()

    @staticmethod
    def _answers_last_measures(robot: Robot, cycle: int | None) -> bool:
        """Whether an Actions is the answer lockstep waits for: to the last Measures sent.

        An answer to an older Measures (sent late, or one the robot read just before
        the next arrived) applies its inputs like any other, but counted as the answer
        to the newer one it would let the next cycle run before the robot has seen that
        Measures, and how far behind it then ran depended on the machine's load.  A
        client that echoes ``Cycle`` says which it answers; its untagged Actions (a stop
        between cycles) answer nothing.  A client that never echoes counts as before.
        """
        if cycle is not None:
            robot.echoes = True
            return cycle == robot.measures_cycle
        return not robot.echoes

    def _on_viewer(self, viewer: Viewer, data: bytes) -> None:
        try:
            command = parse_viewer_command(data)
        except ProtocolError:
            self.stats.garbage += 1
            return
        viewer.last_heard = self.clock.now()
        if command is ViewerCommand.START:
            self._pending.start = True
        elif command is ViewerCommand.STOP:
            self._pending.stop = True
        else:
            self.stats.unsupported += 1
        self._wake_if_answered()

    # -- the cycle --------------------------------------------------------------------------

    def step(self) -> None:
        """One simulator cycle (see the module docstring for the order)."""
        self.stats.cycles += 1
        self._hold_start_for_robots()
        if self._pending.start and self.state in (RunState.IDLE, RunState.STOPPED):
            # Start shows on the buttons in this cycle and moves the clock from the next one.
            if self.state is RunState.IDLE and (
                self.config.robots is not None or self.config.lockstep
            ):
                # However many cycles the robots took to register one after another, or
                # the one robot took to send its Start: before it the cycles come on the
                # timer and each draws its sensors' noise, so a loaded machine (more
                # cycles before the Start) gave one robot's lockstep run other noise.
                self.rng.seed(self.config.seed)
            self.state = RunState.STARTING
        # By Id, not by who registered first: the noise each robot draws is the same every run.
        robots = [self.robots[k] for k in sorted(self.robots) if not self.robots[k].removed]
        if self.running:
            self.time += 1
            # A finished robot (EndLed, or a ReturningLed before the visit counted) never
            # moves again, as in the simulator: the run of a robot that signals its return
            # too early ends where it stands.
            held = [r.scorer.state is RobotState.FINISHED for r in robots]
            flags = self.physics.move([r.body for r in robots], held)
            for robot, (wall, other) in zip(robots, flags, strict=True):
                robot.wall_hit, robot.robot_hit = wall, other
        measures = [self._measure(r, robots) for r in robots]
        speakers = [r for r in robots if r.say]
        if speakers:
            # Said since the last cycle, heard in this one's Measures by every robot near
            # enough (the speaker too), then gone: a Say lasts one cycle.
            measures = [
                replace(m, messages=self._heard(robot, speakers))
                for robot, m in zip(robots, measures, strict=True)
            ]
            for r in speakers:
                r.say = None
        if self.running:
            for robot in robots:
                self._score(robot)
        for robot, m in zip(robots, measures, strict=True):
            if self.config.score_sensor:
                m = _with_score(m, robot)
            robot.answered = False
            robot.returning_sent = False
            if self.config.lockstep:  # the answer names it (``_answers_last_measures``)
                robot.measures_cycle = self.stats.cycles
                m = replace(m, cycle=self.stats.cycles)
            if robot.socket is not None:
                robot.socket.send(encode_measures(m), robot.address)
                self.stats.measures_sent += 1
        if self.viewers:
            self._expire_viewers()
        for viewer in self.viewers:
            for robot in self.robots.values():
                viewer.socket.send(encode_robot_status(self._status(robot)), viewer.address)
        self._state_changes(robots)

    def _hold_start_for_robots(self) -> None:
        """With ``robots`` set, a Start waits until that many robots have registered.

        Several robot processes started together register one after another; the
        first one's Start must not set it off alone.  The Start is kept pending.
        """
        wanted = self.config.robots
        if wanted is None or not self._pending.start or self.state is not RunState.IDLE:
            return
        if len(self.robots) < min(wanted, len(self.poses)):
            self._held_start = True
            self._pending.start = False

    def _release_held_start(self) -> None:
        if self._held_start:
            self._held_start = False
            self._pending.start = True

    def _state_changes(self, robots: list[Robot]) -> None:
        pending, self._pending = self._pending, _Pending()
        self._release_held_start()  # tried again next cycle
        if self.running and self.time >= self.config.sim_time:
            self.state = RunState.FINISHED
            for robot in robots:
                robot.scorer.end_of_time(self._home_distance(robot.body, robot.robot_id))
            return
        if self.finished:
            return
        if pending.stop and self.state is not RunState.IDLE:
            self.state = RunState.STOPPED
        elif self.state is RunState.STARTING:
            self.state = RunState.RUNNING

    def _measure(self, robot: Robot, robots: list[Robot]) -> Measures:
        body = robot.body
        others = [r.body for r in robots if r is not robot]
        ir = [self.physics.ir_value(body, a, others) for a in robot.ir_angles]
        gps = None
        if self.config.gps:
            n = self.config.gps_lin_noise
            gx = body.x + (self.rng.gauss(0, n) if n > 0 else 0.0) + self.gps_offset[0]
            gy = body.y + (self.rng.gauss(0, n) if n > 0 else 0.0) + self.gps_offset[1]
            gps = (round(gx, 1), round(gy, 1))
        return Measures(
            time=self.time,
            collision=robot.wall_hit or robot.robot_hit,
            compass=float(self.physics.compass(body)),
            ground=self.lab.target_index(body.x, body.y),
            ir=(ir[0], ir[1], ir[2], ir[3]),
            line=self.physics.line(body),
            leds=Leds(end=robot.end, returning=robot.returning, visiting=robot.visiting),
            start_button=self.state.start_button,
            stop_button=self.state.stop_button,
            gps=gps,
        )

    @staticmethod
    def _heard(listener: Robot, speakers: list[Robot]) -> tuple[tuple[int, str], ...]:
        return tuple(
            (r.robot_id, r.say)
            for r in speakers
            if r.say and hears(r.body, listener.body, HEAR_UNITS)
        )

    def _score(self, robot: Robot) -> None:
        body = robot.body
        leds = LedInputs(robot.visiting, robot.returning, robot.end, robot.returning_sent)
        robot.scorer.cycle(
            self.time,
            leds,
            on_target=self.lab.target_index(body.x, body.y) >= 0,
            home_distance=self._home_distance(body, robot.robot_id),
            wall_hit=robot.wall_hit,
            robot_hit=robot.robot_hit,
        )

    def _home_distance(self, body: Body, robot_id: int = 1) -> float:
        """Lab units from the body's cell home, along the maze: each robot's own start."""
        cell = (
            min(self.maze.width - 1, max(0, int(body.x // UNITS_PER_CELL))),
            min(self.maze.height - 1, max(0, int(body.y // UNITS_PER_CELL))),
        )
        home = self._home_cells_of(robot_id)
        return float(UNITS_PER_CELL * home.get(cell, len(home)))

    def _home_cells_of(self, robot_id: int) -> dict:
        """Cell → cells to robot ``robot_id``'s start position (robot 1's is the maze's)."""
        known = self._homes.get(robot_id)
        if known is None:
            pose = self.poses[robot_id - 1] if 0 < robot_id <= len(self.poses) else None
            start = (
                self.maze.start
                if pose is None
                else (
                    int(pose.x // UNITS_PER_CELL),
                    int(pose.y // UNITS_PER_CELL),
                )
            )
            known = (
                self.home_cells if start == self.maze.start else self.maze.distances_from([start])
            )
            self._homes[robot_id] = known
        return known

    def _status(self, robot: Robot) -> RobotStatus:
        scorer = robot.scorer
        state = RobotState.STOPPED if self.state.stop_button else scorer.state
        return RobotStatus(
            robot_id=robot.robot_id,
            name=robot.name,
            time=self.time,
            score=scorer.snapshot(),
            state=state,
            x=robot.body.x,
            y=robot.body.y,
            dir_deg=math.degrees(robot.body.theta),
        )

    # -- driving ----------------------------------------------------------------------------

    async def run(self) -> None:
        """Cycle until cancelled."""
        if self.config.lockstep:
            # On 3.11 wait_for can swallow a cancel that arrives as the wait completes;
            # close() ends the loop whatever happened to the cancel.
            while not self._closed:
                # Before the Start nothing moves: cycles come on the timer, so a robot still
                # setting up holds no one up.  From the Start every robot is waited for.
                idle_s = (
                    self.config.cycle_ms / 1000.0
                    if self.state is RunState.IDLE
                    else self.config.lockstep_idle_s
                )
                try:
                    await asyncio.wait_for(self._wake.wait(), idle_s)
                except TimeoutError:
                    if self.state is not RunState.IDLE and self._owed():
                        self.stats.lockstep_timeouts += 1
                if self._closed:
                    return
                self._wake.clear()
                if self.robots or self.viewers:
                    self.step()
        else:
            period = self.config.cycle_ms / 1000.0
            while not self._closed:
                await self.clock.sleep(period)
                if not self._closed:
                    self.step()

    async def serve(self) -> None:
        await self.open()
        try:
            await self.run()
        finally:
            self.close()


def _with_score(m: Measures, robot: Robot) -> Measures:
    return replace(m, score=robot.scorer.snapshot())


# -- parameter files ----------------------------------------------------------------------

_PARAM_FIELDS = {
    "SimTime": "sim_time",
    "CycleTime": "cycle_ms",
    "MotorsNoise": "motors_noise",
    "ObstacleNoise": "obstacle_noise",
    "CompassNoise": "compass_noise",
    "LineSensorTrueProb": "line_sensor_true_prob",
    "GPS": "gps",
    "GPSLinNoise": "gps_lin_noise",
    "ScoreSensor": "score_sensor",
    "CollisionWallPenalty": "collision_wall_penalty",
    "CollisionRobotPenalty": "collision_robot_penalty",
}


def read_param_file(path: Path) -> dict[str, object]:
    """The settings a CiberRato ``<Parameters>`` file gives, as ``EmulatorConfig`` fields."""
    try:
        data = read_capped(path, MAX_MAZE_FILE_BYTES)  # /dev/zero is an error, not a hang
    except (OSError, TooLarge) as exc:
        raise MazeError(f"{path}: cannot read the parameter file: {exc!s}") from None
    root = read_xml(data, f"{path}: the parameter file", MazeError)
    if root.tag != "Parameters":
        raise MazeError(f"{path}: the root element of a parameter file is <Parameters>")
    values: dict[str, object] = {}
    for wire, name in _PARAM_FIELDS.items():
        raw = root.get(wire)
        if raw is not None:
            values[name] = raw.strip()  # pydantic reads On/Off as booleans
    return values
