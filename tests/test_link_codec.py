"""Link protocol v1 framing, pure: what a receiver accepts, drops and counts."""

from __future__ import annotations

import random

import pytest
from cobs import cobs
from link_support import raw_frame

from pathfinder.link.codec import MAX_SEGMENT, Decoder, crc16, encode, encode_body
from pathfinder.link.wire_messages import (
    MESSAGE_TYPES,
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Motors,
    Sensors,
)
from pathfinder.robots.mr32 import SensorFrame

SAMPLES: list[Message] = [
    Hello(1),
    Motors(-100, 100, 200),
    CommandMsg(7, 3),
    HelloAck(1, 0x0102, 0xDEADBEEF, 40),
    Sensors(123456, 1023, 0, 512, 0b10101, -450, 900, -3142, -12345, 67890, 0b11111, 112),
    CommandAck(7, 1),
    LinkStats(1, 2, 3, 4, 5, 6),
]


def feed_all(data: bytes, decoder: Decoder | None = None) -> list[Message]:
    return (decoder or Decoder()).feed(data)


def test_crc_is_ccitt_false_with_the_documented_check_value() -> None:
    assert crc16(b"123456789") == 0x29B1


def test_payload_sizes_match_the_protocol_table() -> None:
    sizes = {hex(t): cls.payload_size() for t, cls in MESSAGE_TYPES.items()}
    assert sizes == {
        "0x1": 1, "0x2": 4, "0x3": 2, "0x81": 8, "0x82": 31, "0x83": 2, "0x84": 12,
    }  # fmt: skip


def test_documented_example_frame() -> None:
    # The MOTORS example in docs/robot-link-v1.md, byte for byte.
    body = encode_body(Motors(50, -50, 200), seq=7)
    assert body.hex(" ") == "02 07 32 ce c8 00 0e 81"
    assert encode(Motors(50, -50, 200), seq=7).hex(" ") == "06 02 07 32 ce c8 03 0e 81 00"


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: type(m).__name__)
def test_every_message_round_trips(msg: Message) -> None:
    frame = encode(msg, seq=200)
    assert frame.endswith(b"\x00") and frame.count(0) == 1
    assert feed_all(frame) == [msg]


def test_sensors_convert_to_and_from_the_runtime_frame() -> None:
    msg = SAMPLES[4]
    assert isinstance(msg, Sensors)
    frame = msg.to_frame(received_s=2.5, boot_id=9)
    assert isinstance(frame, SensorFrame)
    assert (frame.t_ms, frame.theta_mrad, frame.received_s, frame.boot_id) == (
        123456,
        -3142,
        2.5,
        9,
    )
    assert Sensors.from_frame(frame) == msg


@pytest.mark.parametrize(
    ("msg", "words"),
    [
        (Motors(101, 0, 200), "Motors.left must be in -100…100, not 101"),
        (Motors(0, -101, 200), "Motors.right"),
        (Motors(0, 0, 0), "Motors.ttl_ms must be in 1…1000, not 0"),
        (Motors(0, 0, 1001), "Motors.ttl_ms"),
        (CommandMsg(256, 1), "CommandMsg.cmd_id must be in 0…255"),
        (Sensors(0, 1024, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0), "Sensors.ir_left"),
        (Motors(1.5, 0, 200), "Motors.left must be an int"),  # type: ignore[arg-type]
    ],
)
def test_encode_refuses_out_of_range_values_with_a_clear_message(msg: Message, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        encode(msg, 0)


def test_encode_refuses_a_bad_seq() -> None:
    with pytest.raises(ValueError, match="seq must be in 0…255, not 256"):
        encode(Hello(), 256)


def test_decoding_keeps_out_of_range_motors_for_the_robot_to_clamp() -> None:
    assert feed_all(encode(Motors(127, -128, 5000), 0, check=False)) == [Motors(127, -128, 5000)]


# -- 1, 2, 3: garbage, zero-heavy payloads, bad CRC ---------------------------------


def test_joining_mid_stream_drops_only_the_partial_frame() -> None:
    a, b = encode(SAMPLES[4], 1), encode(SAMPLES[4], 2)
    d = Decoder()
    assert d.feed(a[11:] + b) == [SAMPLES[4]]  # the tail of a frame, then a whole one
    assert d.counters.rx_ok == 1 and d.counters.framing + d.counters.crc + d.counters.length == 1


def test_garbage_without_a_delimiter_costs_the_next_frame_only() -> None:
    d = Decoder()
    garbage = bytes(random.Random(1).randrange(1, 256) for _ in range(20))
    frames = [encode(Hello(), s) for s in range(3)]
    assert d.feed(garbage + b"".join(frames)) == [Hello(), Hello()]
    assert d.counters.rx_ok == 2


@pytest.mark.parametrize(
    "msg",
    [
        Sensors(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),  # a body that is almost all 0x00
        Sensors(0xFFFF_FFFF, 1023, 1023, 1023, 31, -1, -1, -1, -1, -1, 31, 255),
        LinkStats(0, 0x0100, 0, 0x00FF, 0, 0),
        HelloAck(1, 0, 0, 0),
    ],
)
def test_zero_and_delimiter_heavy_bodies_survive(msg: Message) -> None:
    for seq in (0, 1, 255):
        frame = encode(msg, seq)
        assert frame.count(0) == 1
        assert feed_all(b"\x00\x00" + frame + b"\x00") == [msg]


def test_the_longest_real_frame_fits_the_segment_limit() -> None:
    zeros = [cls(*([0] * len(cls.__slots__))) for cls in MESSAGE_TYPES.values()]
    longest = max(len(encode(m, 0, check=False)) for m in zeros)  # type: ignore[arg-type]
    assert longest - 1 <= MAX_SEGMENT


def test_a_bad_crc_is_dropped_and_counted() -> None:
    body = bytearray(encode_body(SAMPLES[1], 3))
    body[-1] ^= 0x40
    d = Decoder()
    assert d.feed(cobs.encode(bytes(body)) + b"\x00" + encode(SAMPLES[1], 4)) == [SAMPLES[1]]
    assert (d.counters.crc, d.counters.rx_ok) == (1, 1)


def test_a_body_whose_last_byte_is_zero() -> None:
    # Find a frame whose CRC high byte (the last byte of the body) is 0x00.
    msg, seq = next(
        (m, s)
        for m in (Motors(left, 0, 100) for left in range(-100, 101))
        for s in range(256)
        if encode_body(m, s)[-1] == 0
    )
    assert feed_all(encode(msg, seq)) == [msg]


# -- 4: oversize --------------------------------------------------------------------


def test_an_oversize_segment_is_dropped_with_bounded_memory() -> None:
    d = Decoder()
    flood = bytes(range(1, 256)) * 400  # 100 kB, no delimiter
    for i in range(0, len(flood), 997):
        assert d.feed(flood[i : i + 997]) == []
        assert len(d._segment) <= MAX_SEGMENT
    assert d.feed(b"\x00" + encode(Hello(), 1)) == [Hello()]
    assert d.counters.oversize == 1
    assert (d.counters.framing, d.counters.crc) == (0, 0)


def test_segments_of_exactly_the_limit_are_decoded_and_one_more_byte_is_oversize() -> None:
    d = Decoder()
    d.feed(b"\x01" * MAX_SEGMENT + b"\x00")
    assert d.counters.oversize == 0 and d.counters.crc == 1  # decoded: 63 zeros, bad CRC
    d.feed(b"\x01" * (MAX_SEGMENT + 1) + b"\x00")
    assert d.counters.oversize == 1 and d.counters.crc == 1


# -- 5: bit flips -------------------------------------------------------------------


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: type(m).__name__)
def test_no_single_bit_flip_is_accepted(msg: Message) -> None:
    frame = encode(msg, 77)
    for bit in range(len(frame) * 8):
        bad = bytearray(frame)
        bad[bit // 8] ^= 1 << (bit % 8)
        assert feed_all(b"\x00" + bad + b"\x00") == [], f"flip of bit {bit} accepted"


def test_no_two_bit_flip_in_a_sample_is_accepted() -> None:
    rng = random.Random(5)
    for msg in (SAMPLES[1], SAMPLES[4]):
        frame = encode(msg, 12)
        n = len(frame) * 8
        for _ in range(3000):
            a, b = rng.sample(range(n), 2)
            bad = bytearray(frame)
            bad[a // 8] ^= 1 << (a % 8)
            bad[b // 8] ^= 1 << (b % 8)
            assert feed_all(b"\x00" + bad + b"\x00") == [], f"flips {a}, {b} accepted"


# -- 6: dropped, inserted, duplicated bytes; truncation -----------------------------


def test_damaged_frames_never_get_through_and_the_next_one_does() -> None:
    frame = encode(SAMPLES[4], 1)
    good = encode(SAMPLES[3], 2)
    for i in range(len(frame) - 1):
        dropped = frame[:i] + frame[i + 1 :]
        inserted = frame[:i] + bytes([0x5A]) + frame[i:]
        doubled = frame[:i] + frame[i : i + 1] + frame[i:]
        for bad in (dropped, inserted, doubled):
            assert feed_all(bad + good) == [SAMPLES[3]], f"damage at byte {i}"


def test_a_truncated_frame_then_a_good_one() -> None:
    d = Decoder()
    assert d.feed(encode(SAMPLES[4], 1)[:20] + b"\x00" + encode(SAMPLES[4], 2)) == [SAMPLES[4]]
    assert d.counters.rx_ok == 1


# -- 7: unknown type, wrong length --------------------------------------------------


def test_unknown_types_and_wrong_lengths_are_counted_apart() -> None:
    d = Decoder()
    data = (
        raw_frame(0x42, 0, b"\x01\x02")  # unknown type, good CRC
        + raw_frame(0x02, 1, b"\x01\x02\x03")  # MOTORS one byte short
        + raw_frame(0x82, 2, bytes(32))  # SENSORS one byte long
        + b"\x02\x01\x00"  # a body too short to hold type, seq and CRC
        + encode(Hello(), 3)
    )
    assert d.feed(data) == [Hello()]
    c = d.counters
    assert (c.unknown, c.length, c.rx_ok, c.crc, c.framing) == (1, 3, 1, 0, 0)


def test_broken_cobs_counts_as_framing() -> None:
    d = Decoder()
    d.feed(b"\x09\x01\x02\x00")  # the code byte promises 8 bytes, 2 follow
    assert d.counters.framing == 1


# -- 8: sequence numbers ------------------------------------------------------------


def test_gaps_wrap_and_duplicates_are_counted() -> None:
    d = Decoder()
    seqs = [250, 251, 253, 254, 255, 0, 1, 5]  # gaps: 252 and 2, 3, 4
    out = d.feed(b"".join(encode(Hello(), s) for s in seqs))
    assert len(out) == len(seqs) and d.counters.lost == 4
    dup = encode(Motors(1, 2, 3), 6)
    assert d.feed(dup + dup) == [Motors(1, 2, 3)]
    assert (d.counters.duplicate, d.counters.lost) == (1, 4)
    # The same seq with another body is a new frame, not a gap and not a duplicate.
    assert d.feed(encode(Motors(9, 9, 9), 6)) == [Motors(9, 9, 9)]
    assert (d.counters.duplicate, d.counters.lost, d.counters.rx_ok) == (1, 4, 10)


def test_a_new_session_starts_without_a_gap() -> None:
    d = Decoder()
    d.feed(encode(Hello(), 10))
    d.reset_sequence()
    d.feed(encode(Hello(), 200))
    assert d.counters.lost == 0


# -- 12: chunking -------------------------------------------------------------------


def test_byte_by_byte_and_one_huge_burst_give_the_same_messages() -> None:
    stream = b"".join(encode(SAMPLES[i % len(SAMPLES)], i % 256) for i in range(2000))
    expected = [SAMPLES[i % len(SAMPLES)] for i in range(2000)]
    d = Decoder()
    one_by_one = [m for i in range(len(stream)) for m in d.feed(stream[i : i + 1])]
    assert one_by_one == expected
    assert feed_all(stream) == expected
