"""Each service's subscription with a consumer that stalls: bounded, counted, and it goes on.

The real node runs against a real router; its consumer (the schema's solver, the library's
segmenter, the planner's state generator) is made to block on its first item while the test
publishes many more. The service's buffer then holds at most its capacity, ``health/<service>``
reports what was dropped, and once released the consumer goes on with the newest items.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
import zenoh

from services.library.config import LibraryConfig
from services.library.handlers import LibraryHandlers
from services.library.node import SEGMENT_QUEUE_TARGETS
from services.library.node import run as run_library
from services.planner.config import PlannerConfig
from services.planner.node import run as run_planner
from services.planner.node_states import SnapshotLoop
from services.planner.percepts import PerceptBuffer
from services.schema.config import SchemaConfig
from services.schema.follow import Follower
from services.schema.node import FOLLOW_QUEUE_TARGETS
from services.schema.node import run as run_schema
from shared import inbox as inbox_module
from shared import keys
from shared.codec import encode
from shared.messages import ObjectPercept, Objects, Target
from tests.fakes.services import Services, services
from tests.fakes.stall import Arrivals, Stall, buffer_stats
from tests.fakes.zenoh_client import wait_for_match


@pytest.fixture
def started(router_endpoint: str, client: zenoh.Session) -> Iterator[Services]:
    with services(router_endpoint, client) as running:
        yield running


@pytest.fixture
def target_offers(monkeypatch: pytest.MonkeyPatch) -> Arrivals:
    """Counts the ``percept/target`` samples that reached a service's inbox."""
    original = inbox_module.Inbox.offer
    arrivals = Arrivals(original)

    def offer(self: inbox_module.Inbox[Any], item: Any) -> bool:
        return bool(
            arrivals(self, item) if self.name == keys.PERCEPT_TARGET else original(self, item)
        )

    monkeypatch.setattr(inbox_module.Inbox, "offer", offer)
    return arrivals


def _target(i: int) -> bytes:
    pose = [0.2 + 0.001 * i, 0.0, 0.1, 0.0, 0.0, 0.0]
    return encode(Target(t=1000.0 + 0.01 * i, seq=i, pose=pose, confidence=1.0))


def _publish_targets(client: zenoh.Session, stall: Stall, offers: Arrivals, count: int) -> None:
    """One target, the consumer stalls on it, then ``count`` more, all in the inbox's hands."""
    publisher = client.declare_publisher(
        keys.PERCEPT_TARGET, congestion_control=zenoh.CongestionControl.BLOCK
    )
    try:
        assert wait_for_match(publisher)
        publisher.put(_target(0))
        assert stall.entered.wait(10), "the consumer never got the first target"
        for i in range(1, count + 1):
            publisher.put(_target(i))
        assert offers.wait(count + 1, within_secs=30), f"{offers.count} of {count + 1} came"
    finally:
        publisher.undeclare()


def test_schema_follows_the_newest_targets_after_its_solver_stalled(
    started, client, monkeypatch, target_offers
):
    stall = Stall()
    monkeypatch.setattr(Follower, "offer", lambda _self, pose, t_secs=None, **_: stall(pose))
    started.start(run_schema, SchemaConfig(), name="schema")
    try:
        _publish_targets(client, stall, target_offers, 50)
        stats = buffer_stats(client, "schema", keys.PERCEPT_TARGET)
        capacity = FOLLOW_QUEUE_TARGETS
        assert (stats["capacity"], stats["queued"], stats["high_water"]) == (capacity,) * 3
        assert stats["dropped"] == 50 - capacity and stats["drops"] == "oldest"
        stall.release()
        assert stall.wait_for(lambda items: len(items) == capacity + 1, within_secs=10)
    finally:
        stall.release()
    solved = [round((pose[0] - 0.2) / 0.001) for pose in stall.items]
    assert solved == [0, *range(51 - capacity, 51)]
    assert buffer_stats(client, "schema", keys.PERCEPT_TARGET)["queued"] == 0


def test_library_keeps_the_recent_samples_after_its_segmenter_stalled(
    started, client, monkeypatch, target_offers
):
    stall = Stall()
    monkeypatch.setattr(LibraryHandlers, "observe", lambda _self, pose, t_secs: stall(t_secs))
    started.start(run_library, LibraryConfig(), name="library")
    extra = 100
    count = SEGMENT_QUEUE_TARGETS + extra
    try:
        _publish_targets(client, stall, target_offers, count)
        stats = buffer_stats(client, "library", keys.PERCEPT_TARGET)
        assert (stats["queued"], stats["high_water"]) == (SEGMENT_QUEUE_TARGETS,) * 2
        assert stats["dropped"] == extra and stats["drops"] == "oldest"
        # The service answers while its segmenter is stalled.
        assert buffer_stats(client, "library", keys.PERCEPT_TARGET)["dropped"] == extra
        stall.release()
        assert stall.wait_for(lambda items: len(items) == SEGMENT_QUEUE_TARGETS + 1, within_secs=30)
    finally:
        stall.release()
    seen = [round((t - 1000.0) / 0.01) for t in stall.items]
    assert seen == [0, *range(extra + 1, count + 1)], "in order, the oldest dropped"


def test_planner_takes_the_newest_objects_after_its_state_generator_stalled(
    started, client, monkeypatch
):
    stall = Stall()
    monkeypatch.setattr(SnapshotLoop, "_tick", lambda _self, latest: stall(latest.objects))
    arrivals = Arrivals(PerceptBuffer.objects)
    monkeypatch.setattr(PerceptBuffer, "objects", lambda self, m: arrivals(self, m))
    started.start(run_planner, PlannerConfig(), name="planner")
    publisher = client.declare_publisher(
        keys.PERCEPT_OBJECTS, congestion_control=zenoh.CongestionControl.BLOCK
    )
    handle = ObjectPercept(
        name="fridge_handle", u_px=195.0, v_px=200.0, area_px=40.0, bearing_rad=0.0,
        distance_m=None, visible=True,
    )  # fmt: skip
    try:
        assert wait_for_match(publisher)
        publisher.put(encode(Objects(t=1000.0, seq=0, objects=[handle])))
        assert stall.entered.wait(10)
        for i in range(1, 21):
            publisher.put(encode(Objects(t=1000.0 + 0.05 * i, seq=i, objects=[handle])))
        assert arrivals.wait(21, within_secs=20)
        stats = buffer_stats(client, "planner", keys.PERCEPT_OBJECTS)
        assert (stats["capacity"], stats["queued"], stats["high_water"]) == (1, 1, 1)
        assert stats["dropped"] == 19 and stats["drops"] == "oldest"
        stall.release()
        assert stall.wait_for(lambda items: len(items) == 2, within_secs=10)
    finally:
        stall.release()
        publisher.undeclare()
    assert [o.seq for o in stall.items] == [0, 20]
