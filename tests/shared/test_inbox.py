"""Bounded inboxes and Rerun logging: a stalled consumer never makes anything grow or wait."""

from __future__ import annotations

import threading
from typing import Any

import pytest
import rerun as rr
import zenoh

from shared.codec import encode
from shared.inbox import Inbox, subscribe, subscribe_typed
from shared.messages import Target
from shared.rerun_queue import BoundedRecording
from shared.runtime import ServiceRuntime
from tests.fakes.rrd import recording_entities
from tests.fakes.stall import Arrivals, Stall, buffer_stats
from tests.fakes.zenoh_client import wait_for_match, wait_for_tokens


@pytest.mark.parametrize("drops", ["oldest", "newest"])
def test_a_stalled_consumer_keeps_the_inbox_at_its_capacity_and_counts_the_rest(drops):
    stall = Stall()
    inbox: Inbox[int] = Inbox("test", stall, capacity=4, drops=drops)
    try:
        assert inbox.offer(0)
        assert stall.entered.wait(10)
        accepted = [inbox.offer(i) for i in range(1, 101)]
        stats = inbox.stats()
        assert (stats.queued, stats.high_water, stats.dropped) == (4, 4, 96)
        # Refusing the newest says so; dropping the oldest always takes the one offered.
        assert accepted == ([True] * 100 if drops == "oldest" else [True] * 4 + [False] * 96)
        stall.release()
        assert stall.wait_for(lambda items: len(items) == 5, within_secs=10)
        assert inbox.wait_idle(timeout_secs=10)
    finally:
        stall.release()
        inbox.close()
    kept = [97, 98, 99, 100] if drops == "oldest" else [1, 2, 3, 4]
    assert stall.items == [0, *kept]
    assert inbox.stats().queued == 0 and inbox.handled == 5


def test_a_failing_item_is_logged_and_the_consumer_goes_on():
    seen: list[int] = []

    def consume(item: int) -> None:
        if item == 1:
            raise ValueError("bad item")
        seen.append(item)

    inbox: Inbox[int] = Inbox("test", consume, capacity=8, drops="oldest")
    for i in range(3):
        inbox.offer(i)
    assert inbox.wait_idle(timeout_secs=10)
    inbox.close()
    assert seen == [0, 2] and inbox.failed == 1
    assert not inbox.offer(3), "a closed inbox takes nothing"


def test_close_does_not_wait_for_a_stalled_consumer():
    stall = Stall()
    inbox: Inbox[int] = Inbox("test", stall, capacity=2, drops="oldest")
    inbox.offer(0)
    inbox.offer(1)
    assert stall.entered.wait(10)
    closed = threading.Event()
    closer = threading.Thread(target=lambda: (inbox.close(), closed.set()))
    closer.start()
    assert closed.wait(10), "close waited for the stalled consumer"
    stall.release()
    closer.join(10)
    assert stall.items == [0]


def test_a_stalled_subscriber_drops_on_its_inbox_while_the_session_answers(client, new_client):
    """Zenoh's thread is never held: the stalled session still answers queries."""
    service = new_client()
    stall = Stall()
    runtime = ServiceRuntime(service, "toy")
    sub = subscribe_typed(
        service, "toy/targets", stall, message_type=Target, capacity=8, drops="oldest"
    )
    offers = sub.inbox.offer = Arrivals(sub.inbox.offer)
    runtime.watch_buffer(sub.stats)
    runtime.start()
    publisher = client.declare_publisher(
        "toy/targets", congestion_control=zenoh.CongestionControl.BLOCK
    )
    try:
        assert "toy" in wait_for_tokens(client, ["toy"], within_secs=10)
        assert wait_for_match(publisher)
        publisher.put(encode(Target(t=0.0, seq=0, pose=[0.0] * 6, confidence=1.0)))
        assert stall.entered.wait(10)
        for i in range(1, 201):
            publisher.put(encode(Target(t=float(i), seq=i, pose=[0.0] * 6, confidence=1.0)))
        assert offers.wait(201, within_secs=20)
        # The stalled consumer's inbox is full and drops; its health reply still comes.
        stats = buffer_stats(client, "toy", "toy/targets")
        assert (stats["capacity"], stats["queued"], stats["high_water"]) == (8, 8, 8)
        assert stats["dropped"] == 192 and stats["drops"] == "oldest"
        stall.release()
        assert stall.wait_for(lambda items: len(items) == 9, within_secs=10)
        assert [t.seq for t in stall.items] == [0, *range(193, 201)]
    finally:
        stall.release()
        publisher.undeclare()
        sub.undeclare()
        runtime.close()


def test_a_malformed_sample_is_skipped_and_the_next_one_handled(client, new_client):
    service = new_client()
    raw: list[Any] = []
    typed: list[Target] = []
    sub = subscribe(service, "toy/raw", raw.append, capacity=4, drops="newest")
    typed_sub = subscribe_typed(
        service, "toy/raw", typed.append, message_type=Target, capacity=4, drops="newest"
    )
    offers = typed_sub.inbox.offer = Arrivals(typed_sub.inbox.offer)
    # The two subscribers get each sample on their own; wait for both, not the typed one only.
    raw_offers = sub.inbox.offer = Arrivals(sub.inbox.offer)
    publisher = client.declare_publisher("toy/raw")
    try:
        assert wait_for_match(publisher)
        publisher.put(b"not json")
        publisher.put(encode(Target(t=1.0, seq=1, pose=[0.0] * 6, confidence=1.0)))
        assert offers.wait(2, within_secs=10)
        assert raw_offers.wait(2, within_secs=10)
        assert typed_sub.inbox.wait_idle(timeout_secs=10)
        assert sub.inbox.wait_idle(timeout_secs=10)
    finally:
        publisher.undeclare()
        sub.undeclare()
        typed_sub.undeclare()
    assert [t.seq for t in typed] == [1]
    assert raw[0].payload == b"not json" and raw[0].key == "toy/raw"


class StalledStream:
    """A recording stream whose first log call blocks, as the SDK's does once its quota is full."""

    def __init__(self) -> None:
        self.stall = Stall()
        self.times: dict[str, Any] = {}
        self.flushed = 0

    def set_time(self, timeline: str, **when: Any) -> None:
        self.times[timeline] = when

    def reset_time(self) -> None:
        self.times = {}

    def log(self, entity_path: str, entity: Any, *extra: Any, **options: Any) -> None:
        self.stall((entity_path, entity, dict(self.times), options))

    def flush(self) -> None:
        self.flushed += 1


def test_rerun_logging_never_waits_for_a_stalled_sdk():
    stream = StalledStream()
    rec = BoundedRecording(stream, capacity=16)
    try:
        rec.set_time("frame", sequence=0)
        rec.log("camera/image", "frame 0")
        assert stream.stall.entered.wait(10)
        # The producer goes on at once: every call below returns without the SDK.
        for i in range(1, 101):
            rec.set_time("frame", sequence=i)
            rec.log("camera/image", f"frame {i}", static=i % 2 == 0)
        stats = rec.stats()
        assert (stats.capacity, stats.queued, stats.dropped) == (16, 16, 84)
        assert stats.drops == "oldest"
        stream.stall.release()
        assert rec.flush(timeout_secs=10) and stream.flushed == 1
    finally:
        stream.stall.release()
        rec.close()
    got = stream.stall.items
    assert [entity for _, entity, _, _ in got] == [f"frame {i}" for i in (0, *range(85, 101))]
    # Each call is logged at the time its producer had set, whatever thread the SDK runs on.
    assert all(t == {"frame": {"sequence": int(e.split()[1])}} for _, e, t, _ in got)
    assert got[-1][3] == {"static": True, "strict": None}


def test_rerun_logging_reaches_a_real_recording(tmp_path):
    path = tmp_path / "test.rrd"
    stream = rr.RecordingStream("imitate-test", recording_id="inbox-test", make_default=False)
    stream.save(path)
    rec = BoundedRecording(stream)
    rec.set_time("time", timestamp=1.0)
    rec.log("library/events", rr.TextLog("learnt a"))
    rec.set_time("frame", sequence=3)
    rec.log("camera/image/markers", rr.Points2D([(1.0, 2.0)]))
    assert rec.flush(timeout_secs=10)
    rec.close()
    stream.disconnect()  # ends the file (its footer)
    ids, entities = recording_entities(path)
    assert ids == {"inbox-test"}
    assert {"/library/events", "/camera/image/markers"} <= entities
