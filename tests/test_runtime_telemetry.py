import asyncio

import pytest

from pathfinder.runtime.mailbox import Mailbox
from pathfinder.telemetry.hub import TelemetryHub


def test_a_slow_subscriber_loses_the_oldest_and_is_told():
    hub = TelemetryHub()
    slow = hub.subscribe(maxsize=3)
    for i in range(10):
        hub.publish({"type": "tick", "n": i})  # never blocks, whoever listens
    assert slow.pending() == 3 and slow.dropped == 7
    assert slow.get_nowait() == {"type": "skipped", "count": 7}
    assert [slow.get_nowait()["n"] for _ in range(3)] == [7, 8, 9]
    assert slow.get_nowait() is None


def test_subscribers_are_independent_and_can_filter():
    hub = TelemetryHub()
    maps = hub.subscribe(types={"map"})
    everything = hub.subscribe()
    hub.publish({"type": "tick"})
    hub.publish({"type": "map"})
    assert maps.get_nowait() == {"type": "map"} and maps.get_nowait() is None
    assert everything.pending() == 2
    maps.close()
    assert hub.subscriber_count == 1


async def test_async_iteration_ends_when_closed():
    hub = TelemetryHub()
    sub = hub.subscribe()

    async def reader():
        return [m["n"] async for m in sub]

    task = asyncio.create_task(reader())
    await asyncio.sleep(0)
    hub.publish({"type": "x", "n": 1})
    await asyncio.sleep(0)
    sub.close()
    assert await task == [1]


async def test_mailbox_keeps_the_newest_and_wakes_its_reader():
    box: Mailbox[int] = Mailbox(2, "test")
    for i in range(5):
        box.put(i)
    assert box.dropped == 3 and len(box) == 2
    assert await box.get() == 3
    assert await box.get() == 4
    getter = asyncio.create_task(box.get())
    await asyncio.sleep(0)
    assert not getter.done()
    box.put(9)
    assert await getter == 9


async def test_mailbox_has_one_reader():
    box: Mailbox[int] = Mailbox(1, "solo")
    first = asyncio.create_task(box.get())
    await asyncio.sleep(0)
    with pytest.raises(RuntimeError, match="second reader"):
        await box.get()
    first.cancel()
