"""Frames of link protocol v1: ``COBS(type · seq · payload · crc16) · 0x00``.

Pure functions and one streaming decoder, no I/O, so the same code runs in the
runtime, in the emulated firmware and in tests that feed it hostile bytes.

How the decoder counts (the protocol leaves the duplicate case to us):

* a segment over ``MAX_SEGMENT`` bytes is dropped with everything up to the
  next delimiter — ``oversize`` once per dropped run; never more than
  ``MAX_SEGMENT`` bytes are buffered;
* COBS that does not decode — ``framing``; a CRC mismatch — ``crc``; a type
  not in the table — ``unknown``; a known type with another payload length, or
  a body too short to hold type, seq and CRC — ``length``;
* an accepted frame — ``rx_ok``; a jump in ``seq`` — ``lost`` by the number of
  frames skipped, modulo 256 (255 → 0 is no gap);
* a frame byte-identical to the previous accepted one (same seq, same body) is
  a duplicate — dropped, counted in ``duplicate``, neither ``rx_ok`` nor
  ``lost``.  The same seq with a *different* body is accepted and counts no gap.
"""

from __future__ import annotations

import binascii
from dataclasses import dataclass, fields

from cobs import cobs

from pathfinder.link.wire_messages import MESSAGE_TYPES, Message

DELIMITER = 0x00
MAX_SEGMENT = 64
"""Longest encoded segment a receiver accepts (the longest real frame is 36 bytes)."""
CRC_INIT = 0xFFFF
_HEADER = 2  # type, seq
_TRAILER = 2  # crc16 LE


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE; ``crc16(b"123456789") == 0x29B1``."""
    return binascii.crc_hqx(data, CRC_INIT)


def encode_body(msg: Message, seq: int, *, check: bool = True) -> bytes:
    """``type · seq · payload · crc`` before COBS.

    ``check=False`` skips the range checks, so tests can send what a buggy PC would.
    """
    if not 0 <= seq <= 0xFF:
        raise ValueError(f"seq must be in 0…255, not {seq}")
    if check:
        msg.check()
    head = bytes((msg.TYPE, seq)) + msg.pack()
    return head + crc16(head).to_bytes(2, "little")


def encode(msg: Message, seq: int, *, check: bool = True) -> bytes:
    """One complete frame on the wire, delimiter included."""
    return cobs.encode(encode_body(msg, seq, check=check)) + b"\x00"


@dataclass(slots=True)
class DecoderCounters:
    rx_ok: int = 0
    oversize: int = 0
    framing: int = 0
    crc: int = 0
    length: int = 0
    unknown: int = 0
    lost: int = 0
    duplicate: int = 0

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class Decoder:
    """Turns a byte stream cut in arbitrary chunks into messages, counting every drop."""

    def __init__(self) -> None:
        self.counters = DecoderCounters()
        self.last_seq: int | None = None
        self._last_body: bytes | None = None
        self._segment = bytearray()
        self._discarding = False

    def reset_sequence(self) -> None:
        """Forget the last seq: the next frame starts a new session and counts no gap."""
        self.last_seq = None
        self._last_body = None

    def feed(self, data: bytes) -> list[Message]:
        out: list[Message] = []
        start = 0
        while (end := data.find(DELIMITER, start)) >= 0:
            self._collect(data[start:end])
            self._finish_segment(out)
            start = end + 1
        self._collect(data[start:])
        return out

    def _collect(self, chunk: bytes) -> None:
        if self._discarding or not chunk:
            return
        if len(self._segment) + len(chunk) > MAX_SEGMENT:
            self._segment.clear()
            self._discarding = True
            self.counters.oversize += 1
            return
        self._segment += chunk

    def _finish_segment(self, out: list[Message]) -> None:
        if self._discarding:
            self._discarding = False
            return
        if not self._segment:
            return
        segment = bytes(self._segment)
        self._segment.clear()
        msg = self._decode_segment(segment)
        if msg is not None:
            out.append(msg)

    def _decode_segment(self, segment: bytes) -> Message | None:
        c = self.counters
        try:
            body = cobs.decode(segment)
        except cobs.DecodeError:
            c.framing += 1
            return None
        if len(body) < _HEADER + _TRAILER:
            c.length += 1
            return None
        if crc16(body[:-_TRAILER]) != int.from_bytes(body[-_TRAILER:], "little"):
            c.crc += 1
            return None
        cls = MESSAGE_TYPES.get(body[0])
        if cls is None:
            c.unknown += 1
            return None
        payload = body[_HEADER:-_TRAILER]
        if len(payload) != cls.payload_size():
            c.length += 1
            return None
        seq = body[1]
        if seq == self.last_seq and body == self._last_body:
            c.duplicate += 1
            return None
        if self.last_seq is not None:
            c.lost += (seq - self.last_seq - 1) % 256 if seq != self.last_seq else 0
        self.last_seq = seq
        self._last_body = body
        c.rx_ok += 1
        return cls.unpack(payload)  # type: ignore[return-value]
