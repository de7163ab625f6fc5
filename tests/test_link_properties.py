"""Property tests of the link codec: round trips, chunking independence, hostile input."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from pathfinder.link.codec import MAX_SEGMENT, Decoder, encode
from pathfinder.link.wire_messages import (
    CommandAck,
    CommandMsg,
    Hello,
    HelloAck,
    LinkStats,
    Message,
    Motors,
    Sensors,
)

u8, u16, u32 = (st.integers(0, 2**n - 1) for n in (8, 16, 32))
i32 = st.integers(-(2**31), 2**31 - 1)
adc = st.integers(0, 1023)

messages: st.SearchStrategy[Message] = st.one_of(
    st.builds(Hello, u8),
    st.builds(Motors, st.integers(-100, 100), st.integers(-100, 100), st.integers(1, 1000)),
    st.builds(CommandMsg, u8, u8),
    st.builds(HelloAck, u8, u16, u32, u8),
    st.builds(
        Sensors,
        u32,
        adc,
        adc,
        adc,
        st.integers(0, 31),
        i32,
        i32,
        st.integers(-3142, 3142),
        i32,
        i32,
        st.integers(0, 31),
        u8,
    ),
    st.builds(CommandAck, u8, st.integers(0, 2)),
    st.builds(LinkStats, u16, u16, u16, u16, u16, u16),
)


@given(messages, u8)
def test_encode_then_decode_is_identity(msg: Message, seq: int) -> None:
    frame = encode(msg, seq)
    assert frame[-1] == 0 and 0 not in frame[:-1]
    assert Decoder().feed(frame) == [msg]


@given(st.lists(messages, max_size=30), st.lists(st.integers(0, 2000), max_size=40))
def test_any_chunking_gives_the_same_messages(msgs: list[Message], cuts: list[int]) -> None:
    stream = b"".join(encode(m, i % 256) for i, m in enumerate(msgs))
    points = sorted({min(c, len(stream)) for c in cuts} | {0, len(stream)})
    d = Decoder()
    out = [m for a, b in itertools.pairwise(points) for m in d.feed(stream[a:b])]
    assert out == msgs
    assert d.counters.rx_ok == len(msgs) and d.counters.lost == 0


@settings(max_examples=300)
@given(st.lists(st.binary(max_size=200), max_size=20))
def test_arbitrary_bytes_never_raise_and_memory_stays_bounded(chunks: list[bytes]) -> None:
    d = Decoder()
    for chunk in chunks:
        d.feed(chunk)
        assert len(d._segment) <= MAX_SEGMENT


@given(st.binary(max_size=300), messages)
def test_a_delimiter_then_a_frame_always_gets_through_after_garbage(
    garbage: bytes, msg: Message
) -> None:
    d = Decoder()
    d.feed(garbage)
    out = d.feed(b"\x00" + encode(msg, 9))
    assert out[-1:] == [msg]
