"""The camera and recording paths with a consumer that stalls: bounded, counted, and it goes on.

Vision's frame loop, a ``robot/camera`` subscriber and the recorder's writer are made to block
while many more publications come; nothing queues beyond its bound, the drops are counted
(``health/vision``, the recording's stats), the robot is not held back, and each consumer goes
on once released.
"""

from __future__ import annotations

import json
import threading
from typing import Any

import msgspec
import zenoh

from services import record as record_module
from services.record import record, summary
from services.robot.config import PioneerConfig, RobotServiceConfig, SimConfig
from services.robot.node import run as run_robot
from services.vision import node as vision_node
from services.vision.config import VisionServiceConfig
from services.vision.node import run as run_vision
from services.vision.robot_camera import BadFrameError, LatestFrame
from shared import inbox as inbox_module
from shared import keys
from shared.messages import CameraFrame
from tests.fakes.services import services
from tests.fakes.stall import Arrivals, Stall, buffer_stats
from tests.fakes.zenoh_client import wait_for_match


def test_vision_takes_the_newest_frame_after_its_frame_loop_stalled(
    router_endpoint, client, monkeypatch
):
    stall = Stall()

    def decode_frame(payload: bytes) -> Any:
        stall(payload)
        raise BadFrameError("not decoded in this test")  # the loop skips it and goes on

    monkeypatch.setattr(vision_node, "decode_frame", decode_frame)
    offers = Arrivals(LatestFrame.offer)
    monkeypatch.setattr(LatestFrame, "offer", lambda self, payload: offers(self, payload))
    cfg = VisionServiceConfig(source="zenoh:", schema_timeout_secs=0.1)
    publisher = client.declare_publisher(
        keys.ROBOT_CAMERA, congestion_control=zenoh.CongestionControl.BLOCK
    )
    with services(router_endpoint, client) as started:
        started.start(run_vision, cfg, name="vision")
        try:
            assert wait_for_match(publisher)
            publisher.put(b'{"frame": 0}')
            assert stall.entered.wait(10)
            for i in range(1, 31):
                publisher.put(json.dumps({"frame": i}).encode())
            assert offers.wait(31, within_secs=20)
            stats = buffer_stats(client, "vision", keys.ROBOT_CAMERA)
            assert (stats["capacity"], stats["queued"], stats["high_water"]) == (1, 1, 1)
            assert stats["dropped"] == 29 and stats["drops"] == "oldest"
            stall.release()
            assert stall.wait_for(lambda items: len(items) == 2, within_secs=10)
        finally:
            stall.release()
            publisher.undeclare()
    assert stall.items == [b'{"frame": 0}', b'{"frame": 30}']


def test_a_stalled_camera_subscriber_never_holds_the_robot_back(
    router_endpoint, client, new_client
):
    """``robot/camera`` is best effort: the robot's streams go on while a subscriber is stuck."""
    stall = Stall()
    stuck = new_client()  # its callback thread is the one held
    camera_sub = stuck.declare_subscriber(keys.ROBOT_CAMERA, lambda s: stall(_seq(s)))
    states = Arrivals(lambda _sample: None)
    state_sub = client.declare_subscriber(keys.ROBOT_STATE, states)
    cfg = RobotServiceConfig(robot=PioneerConfig(robot_type="sim", sim=SimConfig()))
    try:
        with services(router_endpoint, client) as started:
            started.start(run_robot, cfg, name="robot")
            assert stall.entered.wait(30), "no robot/camera frame came"
            held_from = states.count
            # 40 states at 20 Hz: two seconds, some 20 frames, while the subscriber is stuck.
            assert states.wait(held_from + 40, within_secs=30)
            latest = _latest_camera_seq(client)
            stall.release()
            assert stall.wait_for(lambda seqs: seqs[-1] >= latest, within_secs=30)
    finally:
        stall.release()
        camera_sub.undeclare()
        state_sub.undeclare()
    assert stall.items == sorted(stall.items), "frames in order, none repeated"


def _seq(sample: zenoh.Sample) -> int:
    return msgspec.json.decode(sample.payload.to_bytes(), type=CameraFrame).seq


def _latest_camera_seq(session: zenoh.Session) -> int:
    """The seq of the next robot/camera frame a free subscriber gets."""
    got = threading.Event()
    seqs: list[int] = []
    sub = session.declare_subscriber(keys.ROBOT_CAMERA, lambda s: (seqs.append(_seq(s)), got.set()))
    try:
        assert got.wait(10), "robot/camera stopped while a subscriber was stuck"
    finally:
        sub.undeclare()
    return seqs[0]


def test_the_recorder_keeps_an_unbroken_start_and_counts_what_its_writer_missed(
    router_endpoint, client, tmp_path, monkeypatch
):
    stall = Stall()
    write = record_module._LineWriter.write
    monkeypatch.setattr(
        record_module._LineWriter, "write", lambda self, received: (stall(0), write(self, received))
    )
    original = inbox_module.Inbox.offer
    offers = Arrivals(original)
    monkeypatch.setattr(inbox_module.Inbox, "offer", lambda self, item: offers(self, item))
    path, stop, stats = tmp_path / "rec.jsonl", threading.Event(), []
    recorder = threading.Thread(
        target=lambda: stats.append(
            record(path, connect=[router_endpoint], key_exprs=["test/rec"], stop=stop,
                   duration_secs=60, queue_lines=16)
        ),
    )  # fmt: skip
    recorder.start()
    publisher = client.declare_publisher(
        "test/rec", congestion_control=zenoh.CongestionControl.BLOCK
    )
    try:
        assert wait_for_match(publisher)
        publisher.put(b'{"n": 0}')
        assert stall.entered.wait(10)
        for n in range(1, 101):
            publisher.put(json.dumps({"n": n}).encode())
        assert offers.wait(101, within_secs=20)
        stall.release()
    finally:
        stall.release()
        stop.set()
        recorder.join(30)
        publisher.undeclare()
    assert stats and (stats[0].lines, stats[0].dropped) == (17, 84)
    kept = [json.loads(line)["payload"]["n"] for line in path.read_text().splitlines()]
    assert kept == list(range(17)), "the newest refused: the kept lines run on from the start"
    assert "84 dropped" in summary(stats[0], "recorded")
