"""The CiberRato wire protocol: one XML document per UDP datagram (docs/ciberrato.md).

Both ends live here: the client builds registrations and ``Actions`` and parses
``Reply``/``Measures``/viewer ``Robot`` messages; the emulator parses what the
client sends and builds what the simulator sends.  Keeping both directions in
one module means the round trip is tested against one spelling of each element.

Every inbound datagram goes through the one CiberRato XML reader
(``pathfinder/ciberrato_xml.py``: no DTD, no entities, no external resources)
after a size cap and the cut at the first NUL the simulator appends.  Anything
unusable raises ``ProtocolError`` so a caller can count the datagram and drop it
instead of crashing a run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any
from xml.sax.saxutils import quoteattr

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from pathfinder.ciberrato_xml import Element, XMLError, number, read, text_attr, whole
from pathfinder.robots.ciberrato import (
    COLLISION_PENALTY,
    COMPASS_NOISE,
    CYCLE_MS,
    GPS_LIN_NOISE,
    IR_SENSOR_COUNT,
    MOTOR_LIMIT,
    MOTORS_NOISE,
    OBSTACLE_NOISE,
)

# Wheel inputs are clamped to ±MOTOR_LIMIT by the simulator; the client clamps too so logs agree.


MAX_DATAGRAM_BYTES = 8192
"""Larger datagrams are refused unread: the biggest real message (a Reply) is about 1 kB."""

ACTION_READ_BYTES = 1023
"""The simulator reads an Actions datagram only up to this many bytes."""

SAY_LIMIT = 100
"""The longest ``Say`` the simulator keeps (characters); a longer one is ignored there."""

HEAR_UNITS = 8.0
"""A robot hears every ``Say`` whose speaker's centre is nearer than this (lab units)."""


def sayable(text: str) -> str:
    """``text`` as a ``Say`` may carry it, or ValueError: printable ASCII, at most
    ``SAY_LIMIT`` characters, nothing that ends its CDATA section."""
    if len(text) > SAY_LIMIT:
        raise ValueError(f"a Say carries at most {SAY_LIMIT} characters, not {len(text)}")
    if not text.isascii() or not text.isprintable() or "]]>" in text:
        raise ValueError(f"a Say carries printable ASCII without ']]>', not {text!r}")
    return text


class ProtocolError(XMLError):
    """A datagram that is not a usable CiberRato message; the text says what is wrong."""


# -- the client's messages ----------------------------------------------------------------


def registration(robot_id: int, name: str, ir_angles: Sequence[float] | None = None) -> bytes:
    """``<Robot Id Name>`` with one ``IRSensor`` child per mount angle (Ids 0…3)."""
    if ir_angles is not None and len(ir_angles) > IR_SENSOR_COUNT:
        raise ValueError(f"the robot has {IR_SENSOR_COUNT} IR sensors, not {len(ir_angles)}")
    children = "".join(
        f'<IRSensor Id="{k}" Angle="{_number(a)}"/>' for k, a in enumerate(ir_angles or ())
    )
    head = f"<Robot Id={quoteattr(str(robot_id))} Name={quoteattr(name)}"
    return (f"{head}>{children}</Robot>" if children else f"{head}/>").encode()


VIEW = b"<View/>"
START = b"<Start/>"
STOP = b"<Stop/>"


def clamp_motor(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"a motor power must be a finite number, not {value!r}")
    return max(-MOTOR_LIMIT, min(MOTOR_LIMIT, value))


@dataclass(frozen=True, slots=True)
class Actions:
    """One ``Actions`` datagram; ``None`` leaves an attribute out (the simulator keeps its value).

    Motor powers are clamped to ±``MOTOR_LIMIT`` on construction, so what is
    logged is what the simulator will apply.
    """

    left: float | None = None
    right: float | None = None
    visiting_led: bool | None = None
    returning_led: bool | None = None
    end_led: bool | None = None
    say: str | None = None  # what robots within HEAR_UNITS hear next cycle (``sayable``)
    # The lockstep emulator's ``Cycle`` of the Measures this answers (our own attribute, sent
    # only to a simulator that said ``Lockstep="On"``): an answer that left after the next
    # Measures was sent is then not taken for the answer to that one.
    cycle: int | None = None

    def __post_init__(self) -> None:
        if self.say is not None:
            sayable(self.say)
        if self.left is not None:
            object.__setattr__(self, "left", clamp_motor(self.left))
        if self.right is not None:
            object.__setattr__(self, "right", clamp_motor(self.right))

    def encode(self) -> bytes:
        parts = ["<Actions"]
        if self.left is not None:
            parts.append(f' LeftMotor="{_number(self.left)}"')
        if self.right is not None:
            parts.append(f' RightMotor="{_number(self.right)}"')
        for attr, value in (
            ("VisitingLed", self.visiting_led),
            ("ReturningLed", self.returning_led),
            ("EndLed", self.end_led),
        ):
            if value is not None:
                parts.append(f' {attr}="{_on_off(value)}"')
        if self.cycle is not None:
            parts.append(f' Cycle="{self.cycle}"')
        if self.say:
            parts.append(f"><Say><![CDATA[{self.say}]]></Say></Actions>")
        else:
            parts.append("/>")
        return "".join(parts).encode()


# -- the simulator's messages -----------------------------------------------------------


def _on(value: object) -> bool:
    text = str(value).strip().lower()
    if text in ("on", "true", "yes", "1"):
        return True
    if text in ("off", "false", "no", "0"):
        return False
    raise ValueError(f"expected On/Off, not {value!r}")


class SimParameters(BaseModel):
    """The ``Parameters`` of an Ok reply: the simulator's effective settings.

    Field names are the wire attribute names in snake case; attributes this
    client does not use are kept in ``model_extra`` rather than dropped.
    """

    model_config = ConfigDict(extra="allow", frozen=True, populate_by_name=True)

    sim_time: int = Field(1800, alias="SimTime", description="run length in cycles")
    cycle_time: int = Field(CYCLE_MS, alias="CycleTime", description="timer period, ms")
    compass_noise: float = Field(COMPASS_NOISE, alias="CompassNoise", description="σ, degrees")
    beacon_noise: float = Field(2.0, alias="BeaconNoise")
    obstacle_noise: float = Field(
        OBSTACLE_NOISE, alias="ObstacleNoise", description="σ added to 1/d"
    )
    motors_noise: float = Field(MOTORS_NOISE, alias="MotorsNoise", description="σ, percent")
    key_time: int = Field(1350, alias="KeyTime")
    gps: bool = Field(False, alias="GPS")
    gps_lin_noise: float = Field(GPS_LIN_NOISE, alias="GPSLinNoise")
    beacon_sensor: bool = Field(False, alias="BeaconSensor")
    compass_sensor: bool = Field(True, alias="CompassSensor")
    score_sensor: bool = Field(False, alias="ScoreSensor")
    n_beacons: int = Field(1, alias="NBeacons")
    n_requests_per_cycle: int = Field(0, alias="NRequestsPerCycle")
    collision_wall_penalty: float = Field(COLLISION_PENALTY, alias="CollisionWallPenalty")
    collision_robot_penalty: float = Field(COLLISION_PENALTY, alias="CollisionRobotPenalty")
    lab: str | None = Field(None, alias="Lab")
    grid: str | None = Field(None, alias="Grid")
    lockstep: bool = Field(
        False,
        alias="Lockstep",
        description="our emulator's own attribute (the real simulator never sends it): the "
        "next cycle waits for every robot's answer, so a client may take its time",
    )

    @field_validator(
        "gps", "beacon_sensor", "compass_sensor", "score_sensor", "lockstep", mode="before"
    )
    @classmethod
    def _switch(cls, value: object) -> bool:
        return value if isinstance(value, bool) else _on(value)


class ReplyStatus(StrEnum):
    OK = "Ok"
    REFUSED = "Refused"


@dataclass(frozen=True, slots=True)
class Reply:
    status: ReplyStatus
    parameters: SimParameters | None = None


@dataclass(frozen=True, slots=True)
class Leds:
    end: bool = False
    returning: bool = False
    visiting: bool = False


@dataclass(frozen=True, slots=True)
class Score:
    """The simulator's scoring state (``<Score>`` in Measures, or a viewer ``<Robot>``)."""

    score: float
    arrival_time: int
    returning_time: int
    collisions: int
    collision: bool
    visited_mask: int


@dataclass(frozen=True, slots=True)
class Measures:
    """One cycle's ``Measures``; a sensor the simulator did not send is ``None``.

    ``received_ns`` is the ``time.perf_counter_ns`` stamp the client took on
    arrival (0 when parsed elsewhere), so latency is measured from the wire.
    """

    time: int
    collision: bool | None
    compass: float | None
    ground: int | None
    ir: tuple[float | None, float | None, float | None, float | None]
    line: str | None
    leds: Leds
    start_button: bool
    stop_button: bool
    gps: tuple[float, float] | None = None
    beacon: float | None = None
    score: Score | None = None
    messages: tuple[tuple[int, str], ...] = ()  # (speaker's Id, its Say) heard this cycle
    received_ns: int = 0
    bad_messages: int = 0  # <Message> elements dropped: no usable From, or an over-long text
    cycle: int | None = None  # a lockstep emulator's own cycle count, echoed in the answer


class RobotState(StrEnum):
    STOPPED = "Stopped"
    RUNNING = "Running"
    WAITING = "Waiting"
    RETURNING = "Returning"
    FINISHED = "Finished"
    REMOVED = "Removed"


@dataclass(frozen=True, slots=True)
class RobotStatus:
    """A viewer's per-cycle ``<Robot>`` message: the truth the simulator scores by."""

    robot_id: int
    name: str
    time: int
    score: Score
    state: RobotState
    x: float
    y: float
    dir_deg: float


# -- the emulator's view of client messages ---------------------------------------------


@dataclass(frozen=True, slots=True)
class RobotRegistration:
    """``robot_id`` 0 means "first free position" (Id absent, 0 or not a number)."""

    robot_id: int
    name: str
    ir_angles: dict[int, float] = field(default_factory=dict)
    beacon: bool = False


@dataclass(frozen=True, slots=True)
class ViewerRegistration:
    panel: bool = False


@dataclass(frozen=True, slots=True)
class ActionRequest:
    """A parsed ``Actions``; ``None`` = attribute absent, so the last value stays."""

    left: float | None = None
    right: float | None = None
    visiting_led: bool | None = None
    returning_led: bool | None = None
    end_led: bool | None = None
    say: str | None = None
    cycle: int | None = None  # the Measures it answers (``Actions.cycle``); None: not said


class ViewerCommand(StrEnum):
    START = "Start"
    STOP = "Stop"
    LAB_REQ = "LabReq"
    GRID_REQ = "GridReq"
    RESET = "Reset"


# -- parsing ----------------------------------------------------------------------------


def _root(data: bytes, limit: int = MAX_DATAGRAM_BYTES) -> Element:
    if len(data) > limit:
        raise ProtocolError(f"datagram of {len(data)} bytes exceeds the {limit}-byte cap")
    cut = data.find(b"\x00")
    if cut >= 0:
        data = data[:cut]
    if not data.strip():
        raise ProtocolError("empty datagram")
    return read(data, "datagram", ProtocolError)


def _int(element: Element, name: str) -> int:
    return whole(element, name, signed=True)


def _switch(element: Element, name: str, on: str = "On", off: str = "Off") -> bool:
    raw = text_attr(element, name)
    if raw == on:
        return True
    if raw == off:
        return False
    raise ProtocolError(f"<{element.tag} {name}={raw!r}>: expected {on} or {off}")


def _yes_no(element: Element, name: str) -> bool | None:
    raw = element.get(name)
    if raw is None:
        return None
    if raw in ("Yes", "True"):
        return True
    if raw in ("No", "False"):
        return False
    raise ProtocolError(f"<{element.tag} {name}={raw!r}>: expected Yes or No")


def parse_message(data: bytes) -> Reply | Measures | RobotStatus:
    """Any message the simulator sends a robot or a viewer, by its root element."""
    root = _root(data)
    if root.tag == "Measures":
        return _measures(root)
    if root.tag == "Reply":
        return _reply(root)
    if root.tag == "Robot":
        return _robot_status(root)
    raise ProtocolError(f"unexpected message <{root.tag}>")


def parse_reply(data: bytes) -> Reply:
    message = parse_message(data)
    if not isinstance(message, Reply):
        raise ProtocolError(f"expected a <Reply>, got {type(message).__name__}")
    return message


def parse_measures(data: bytes) -> Measures:
    message = parse_message(data)
    if not isinstance(message, Measures):
        raise ProtocolError(f"expected <Measures>, got {type(message).__name__}")
    return message


def _reply(root: Element) -> Reply:
    raw = text_attr(root, "Status")
    try:
        status = ReplyStatus(raw)
    except ValueError:
        raise ProtocolError(f"<Reply Status={raw!r}>: expected Ok or Refused") from None
    element = root.find("Parameters")
    if status is ReplyStatus.REFUSED or element is None:
        if status is ReplyStatus.OK:
            raise ProtocolError("<Reply Status='Ok'> without <Parameters>")
        return Reply(status)
    try:
        parameters = SimParameters.model_validate(dict(element.attrib))
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ProtocolError(f"<Parameters {where}>: {first['msg']}") from None
    return Reply(status, parameters)


def _score(element: Element) -> Score:
    return Score(
        score=number(element, "Score"),
        arrival_time=_int(element, "ArrivalTime"),
        returning_time=_int(element, "ReturningTime"),
        collisions=_int(element, "Collisions"),
        collision=_yes_no(element, "Collision") or False,
        visited_mask=_int(element, "VisitedMask"),
    )


def _measures(root: Element) -> Measures:
    time = _int(root, "Time")
    sensors = root.find("Sensors")
    if sensors is None:
        raise ProtocolError("<Measures> without <Sensors>")
    ir: list[float | None] = [None] * IR_SENSOR_COUNT
    line = gps = beacon = score = None
    messages: list[tuple[int, str]] = []
    bad_messages = 0
    for child in sensors:
        if child.tag == "IRSensor":
            k = _int(child, "Id")
            if not 0 <= k < IR_SENSOR_COUNT:
                raise ProtocolError(f"<IRSensor Id={k}>: Ids are 0…{IR_SENSOR_COUNT - 1}")
            ir[k] = number(child, "Value")
        elif child.tag == "LineSensor":
            line = text_attr(child, "Value")
            if len(line) != 7 or set(line) - {"0", "1"}:
                raise ProtocolError(f"<LineSensor Value={line!r}>: expected 7 of 0/1")
        elif child.tag == "GPS":
            gps = (number(child, "X"), number(child, "Y"))
        elif child.tag == "BeaconSensor":
            raw = text_attr(child, "Value")
            beacon = math.nan if raw == "NotVisible" else number(child, "Value")
        elif child.tag == "Score":
            score = _score(child)
        elif child.tag == "Message":
            # What another robot says is not ours to vouch for: a bad one costs only itself.
            speaker = child.get("From", "")
            text = child.text or ""
            if speaker.isdigit() and len(text) <= SAY_LIMIT:
                messages.append((int(speaker), text))
            else:
                bad_messages += 1
    collision = _yes_no(sensors, "Collision")
    compass = None if sensors.get("Compass") is None else number(sensors, "Compass")
    ground = None if sensors.get("Ground") is None else _int(sensors, "Ground")
    leds_el = root.find("Leds")
    buttons = root.find("Buttons")
    if leds_el is None or buttons is None:
        raise ProtocolError("<Measures> without <Leds> or <Buttons>")
    leds = Leds(
        end=_switch(leds_el, "EndLed"),
        returning=_switch(leds_el, "ReturningLed"),
        visiting=_switch(leds_el, "VisitingLed"),
    )
    return Measures(
        time=time,
        collision=collision,
        compass=compass,
        ground=ground,
        ir=(ir[0], ir[1], ir[2], ir[3]),
        line=line,
        leds=leds,
        start_button=_switch(buttons, "Start"),
        stop_button=_switch(buttons, "Stop"),
        gps=gps,
        beacon=beacon,
        score=score,
        messages=tuple(messages),
        bad_messages=bad_messages,
        cycle=None if root.get("Cycle") is None else whole(root, "Cycle"),
    )


def _robot_status(root: Element) -> RobotStatus:
    position = root.find("Position")
    if position is None:
        raise ProtocolError("<Robot> status without <Position>")
    raw_state = text_attr(root, "State")
    try:
        state = RobotState(raw_state)
    except ValueError:
        raise ProtocolError(f"<Robot State={raw_state!r}>: unknown state") from None
    return RobotStatus(
        robot_id=_int(root, "Id"),
        name=root.get("Name", ""),
        time=_int(root, "Time"),
        score=_score(root),
        state=state,
        x=number(position, "X"),
        y=number(position, "Y"),
        dir_deg=number(position, "Dir"),
    )


def parse_client_message(data: bytes) -> RobotRegistration | ViewerRegistration:
    """A datagram to the simulator's main port (the emulator's side)."""
    root = _root(data, ACTION_READ_BYTES + 1)
    if root.tag in ("Robot", "RobotBeacon"):
        raw = root.get("Id", "0")
        try:
            robot_id = max(0, int(raw))
        except ValueError:
            robot_id = 0
        angles: dict[int, float] = {}
        for child in root:
            if child.tag != "IRSensor":
                raise ProtocolError(f"unexpected <{child.tag}> in a registration")
            angles[_int(child, "Id")] = number(child, "Angle")
        return RobotRegistration(
            robot_id, root.get("Name", ""), angles, beacon=root.tag == "RobotBeacon"
        )
    if root.tag in ("View", "Panel"):
        return ViewerRegistration(panel=root.tag == "Panel")
    raise ProtocolError(f"unexpected registration <{root.tag}>")


def parse_actions(data: bytes) -> ActionRequest:
    """An Actions datagram as the simulator reads it (only its first 1023 bytes)."""
    root = _root(data[:ACTION_READ_BYTES])
    if root.tag not in ("Actions", "SensorRequests", "Say"):
        raise ProtocolError(f"unexpected <{root.tag}> on a robot port")
    say = None
    elements = list(root.iter())[1:] if root.tag == "Actions" else [root]
    for element in elements:
        if element.tag == "Say" and element.text and len(element.text) <= SAY_LIMIT:
            say = element.text
        elif element.tag not in ("Say", "SensorRequests"):
            raise ProtocolError(f"unexpected <{element.tag}> in Actions")
    if root.tag != "Actions":
        return ActionRequest(say=say)

    def motor(name: str) -> float | None:
        return None if root.get(name) is None else clamp_motor(number(root, name))

    def led(name: str) -> bool | None:
        raw = root.get(name)
        return None if raw is None else raw == "On"

    return ActionRequest(
        left=motor("LeftMotor"),
        right=motor("RightMotor"),
        visiting_led=led("VisitingLed"),
        returning_led=led("ReturningLed"),
        end_led=led("EndLed"),
        say=say,
        cycle=None if root.get("Cycle") is None else whole(root, "Cycle"),
    )


def parse_viewer_command(data: bytes) -> ViewerCommand:
    root = _root(data, ACTION_READ_BYTES + 1)
    try:
        return ViewerCommand(root.tag)
    except ValueError:
        raise ProtocolError(f"unknown viewer command <{root.tag}>") from None


# -- the simulator's side: building messages --------------------------------------------


def _number(value: float) -> str:
    """C++ ``ostream`` default formatting (6 significant digits, no trailing zeros)."""
    return f"{value:g}"


def _on_off(value: bool) -> str:
    return "On" if value else "Off"


_PARAMETER_ORDER = (
    ("SimTime", "sim_time"),
    ("CycleTime", "cycle_time"),
    ("CompassNoise", "compass_noise"),
    ("BeaconNoise", "beacon_noise"),
    ("ObstacleNoise", "obstacle_noise"),
    ("MotorsNoise", "motors_noise"),
    ("KeyTime", "key_time"),
    ("GPS", "gps"),
    ("GPSLinNoise", "gps_lin_noise"),
    ("BeaconSensor", "beacon_sensor"),
    ("CompassSensor", "compass_sensor"),
    ("ScoreSensor", "score_sensor"),
    ("NBeacons", "n_beacons"),
    ("NRequestsPerCycle", "n_requests_per_cycle"),
    ("CollisionWallPenalty", "collision_wall_penalty"),
    ("CollisionRobotPenalty", "collision_robot_penalty"),
)


def encode_reply(parameters: SimParameters | None) -> bytes:
    """An Ok reply with ``parameters``, or the refusal when ``None``."""
    if parameters is None:
        return b'<Reply Status="Refused"></Reply>\n\x00'
    attrs: list[str] = []
    for wire, name in _PARAMETER_ORDER:
        value: Any = getattr(parameters, name)
        text = _on_off(value) if isinstance(value, bool) else _number(value)
        attrs.append(f"{wire}={quoteattr(text)}")
    for wire, value in (("Lab", parameters.lab), ("Grid", parameters.grid)):
        if value is not None:
            attrs.append(f"{wire}={quoteattr(value)}")
    if parameters.lockstep:
        attrs.append('Lockstep="On"')
    body = "\n\t\t".join(attrs)
    return f'<Reply Status="Ok">\n\t<Parameters {body}\n/>\n</Reply>\n\x00'.encode()


def encode_score(score: Score, tag: str = "Score") -> str:
    return (
        f'<{tag} Score="{_number(score.score)}" ArrivalTime="{score.arrival_time}" '
        f'ReturningTime="{score.returning_time}" Collisions="{score.collisions}" '
        f'Collision="{score.collision}" VisitedMask="{score.visited_mask}" />'
    )


def encode_measures(m: Measures) -> bytes:
    head = ["Collision=" + ('"Yes"' if m.collision else '"No"')] if m.collision is not None else []
    if m.compass is not None:
        head.append(f'Compass="{_number(m.compass)}"')
    if m.ground is not None:
        head.append(f'Ground="{m.ground}"')
    cycle = "" if m.cycle is None else f' Cycle="{m.cycle}"'
    lines = [f'<Measures Time="{m.time}"{cycle}>', f"\t<Sensors {' '.join(head)}>"]
    for k, value in enumerate(m.ir):
        if value is not None:
            lines.append(f'\t\t<IRSensor Id="{k}" Value="{_number(value)}"/>')
    if m.beacon is not None:
        shown = "NotVisible" if math.isnan(m.beacon) else _number(m.beacon)
        lines.append(f'\t\t<BeaconSensor Id="0" Value="{shown}"/>')
    if m.gps is not None:
        lines.append(f'\t\t<GPS X="{_number(m.gps[0])}" Y="{_number(m.gps[1])}" />')
    if m.line is not None:
        lines.append(f'\t\t<LineSensor Value="{m.line}" />')
    for speaker, text in m.messages:
        lines.append(f'\t\t<Message From="{speaker}"><![CDATA[{text}]]></Message>')
    if m.score is not None:
        lines.append("\t\t" + encode_score(m.score))
    lines.append("\t</Sensors>")
    lines.append(
        f'\t<Leds EndLed="{_on_off(m.leds.end)}" ReturningLed="{_on_off(m.leds.returning)}" '
        f'VisitingLed="{_on_off(m.leds.visiting)}"/>'
    )
    lines.append(f'\t<Buttons Start="{_on_off(m.start_button)}" Stop="{_on_off(m.stop_button)}"/>')
    lines.append("</Measures>\n")
    return "\n".join(lines).encode() + b"\x00"


def encode_robot_status(status: RobotStatus) -> bytes:
    s = status.score
    return (
        f'<Robot Name={quoteattr(status.name)} Id="{status.robot_id}" Time="{status.time}" '
        f'Score="{_number(s.score)}" ArrivalTime="{s.arrival_time}" '
        f'ReturningTime="{s.returning_time}" Collisions="{s.collisions}" '
        f'Collision="{s.collision}" VisitedMask="{s.visited_mask}" State="{status.state}">\n'
        f'\t<Position X="{_number(status.x)}" Y="{_number(status.y)}" '
        f'Dir="{_number(status.dir_deg)}"/>\n</Robot>\n'
    ).encode() + b"\x00"
