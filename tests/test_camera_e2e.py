"""robot/camera end to end over a real Zenoh router: simulator -> robot service -> vision service.

The robot service renders its simulated camera and publishes robot/camera; the vision service
watches ``zenoh:`` and publishes percept/objects, compared here with the simulator's truth.
Malformed robot/camera payloads from another publisher are skipped by vision.
"""

from __future__ import annotations

import logging
import math
import threading

import msgspec
import pytest

from services.robot.config import PioneerConfig, RobotServiceConfig, SimConfig, WorldConfig
from services.robot.node import run as run_robot
from services.robot.sim.world import World
from services.vision.config import VisionServiceConfig
from services.vision.node import run as run_vision
from shared import keys
from shared.messages import CameraFrame, Objects
from shared.session import client_config
from tests.fakes.zenoh_client import wait_for_match, wait_for_tokens

# The cylinder moved into the camera's view (the default puts it just outside, at 32.7 deg).
WORLD = WorldConfig(cylinder_xy_m=(1.6, 0.3))


class Inbox:
    """Messages of one key, decoded; waiters wake on each."""

    def __init__(self, session, key, message_type):
        self.items: list = []
        self._cond = threading.Condition()
        self._type = message_type
        self._sub = session.declare_subscriber(key, self._on)

    def _on(self, sample):
        item = msgspec.json.decode(sample.payload.to_bytes(), type=self._type)
        with self._cond:
            self.items.append(item)
            self._cond.notify_all()

    def wait_for(self, predicate, within_secs):
        with self._cond:
            ok = self._cond.wait_for(lambda: any(predicate(i) for i in self.items), within_secs)
            assert ok, f"nothing matched within {within_secs} s; got {len(self.items)}"
            return next(i for i in self.items if predicate(i))

    def close(self):
        self._sub.undeclare()


def _start(target, cfg, router_endpoint, **kwargs):
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(
        target=target,
        args=(cfg, client_config([router_endpoint], timeout_secs=5)),
        kwargs={"stop": stop, "ready": ready, **kwargs},
        daemon=True,
    )
    thread.start()
    assert ready.wait(30)
    return stop, thread


@pytest.fixture
def vision(router_endpoint, client):
    cfg = VisionServiceConfig(source="zenoh:", schema_timeout_secs=0.1)
    stop, thread = _start(run_vision, cfg, router_endpoint)
    assert "vision" in wait_for_tokens(client, ["vision"], within_secs=10)
    yield
    stop.set()
    thread.join(10)


def test_vision_sees_the_simulated_camera_as_the_simulator_does(router_endpoint, client, vision):
    del vision
    frames = Inbox(client, keys.ROBOT_CAMERA, CameraFrame)
    objects = Inbox(client, keys.PERCEPT_OBJECTS, Objects)
    robot_cfg = RobotServiceConfig(
        robot=PioneerConfig(robot_type="sim", sim=SimConfig(world=WORLD, arm_power_settle_secs=0.2))
    )
    stop, thread = _start(run_robot, robot_cfg, router_endpoint)
    try:
        both = objects.wait_for(lambda m: len(m.objects) == 2, within_secs=30)
        frame = frames.wait_for(lambda f: f.t == both.t, within_secs=5)
    finally:
        stop.set()
        thread.join(10)
        frames.close()
        objects.close()
    assert (frame.width_px, frame.height_px) == (640, 480)
    # The robot stands still at its start pose: the truth is the start pose's view.
    truth = {v.name: v for v in World(WORLD).camera_view((0.0, 0.0, 0.0))}
    for seen in both.objects:
        view = truth[seen.name]
        assert view.visible
        assert abs(seen.bearing_rad - view.bearing_rad) <= math.radians(1.0)
        along_ray_m = view.distance_m / math.cos(view.elevation_rad)
        assert seen.distance_m == pytest.approx(along_ray_m, rel=0.05)
        assert seen.position_robot_m is not None
        assert seen.position_robot_m[0] > WORLD.camera_xyz_m[0]


class SkipCounter(logging.Handler):
    """Counts vision's "skipping a ... payload" warnings."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.count = 0
        self.cond = threading.Condition()

    def emit(self, record):
        if "skipping a" in record.getMessage():
            with self.cond:
                self.count += 1
                self.cond.notify_all()

    def wait_for(self, count, within_secs):
        with self.cond:
            return self.cond.wait_for(lambda: self.count >= count, within_secs)


def test_malformed_camera_payloads_are_skipped(client, vision):
    del vision
    counter = SkipCounter()
    logging.getLogger("services.vision.node").addHandler(counter)
    objects = Inbox(client, keys.PERCEPT_OBJECTS, Objects)
    publisher = client.declare_publisher(keys.ROBOT_CAMERA)
    try:
        assert wait_for_match(publisher)
        bad = [
            b"",
            b"not json",
            b'{"t": 1.0, "seq": 0}',
            msgspec.json.encode(
                {
                    "t": 1.0,
                    "seq": 0,
                    "width_px": 8,
                    "height_px": 8,
                    "encoding": "jpeg",
                    "image": "aGVsbG8=",
                    "camera_xyz_m": [0, 0, 0],
                    "horizontal_fov_rad": 1.0,
                }
            ),
        ]
        for i, payload in enumerate(bad, start=1):
            publisher.put(payload)
            # Each one is taken and refused before the next is sent (the newest would win).
            assert counter.wait_for(i, within_secs=10), f"payload {i} was not refused"
        good = _good_frame(t=1234.5)
        publisher.put(good)
        seen = objects.wait_for(lambda m: m.t == 1234.5, within_secs=10)
        assert {o.name for o in seen.objects} == {"fridge_handle"}
    finally:
        publisher.undeclare()
        objects.close()
        logging.getLogger("services.vision.node").removeHandler(counter)


def _good_frame(*, t: float) -> bytes:
    from services.camera_check import frame_payload
    from shared.codec import decode, encode

    world = World(WorldConfig())
    message = decode(frame_payload(world, (0.0, 0.0, 0.0), size_px=(640, 480), seq=0), CameraFrame)
    return encode(msgspec.structs.replace(message, t=t))


def test_vision_watches_the_robot_camera_once_a_demonstration_ended(router_endpoint, client):
    # What the demo does: the demonstration first, then the robot's camera to act on it.
    cfg = VisionServiceConfig(
        source="demo",
        demo_frames=30,
        loop=False,
        then_source="zenoh:",
        max_fps=200.0,
        schema_timeout_secs=0.1,
    )
    objects = Inbox(client, keys.PERCEPT_OBJECTS, Objects)
    publisher = client.declare_publisher(keys.ROBOT_CAMERA)
    stop, thread = _start(run_vision, cfg, router_endpoint)
    try:
        assert wait_for_match(publisher)
        objects.wait_for(lambda o: o.seq >= 29, within_secs=30)  # the demonstration's frames
        for i in range(200):  # bounded: until vision has switched and answers a robot frame
            publisher.put(_good_frame(t=1_800_000_000.0 + i))
            try:
                seen = objects.wait_for(
                    lambda o: any(x.position_robot_m is not None for x in o.objects), 0.2
                )
                break
            except AssertionError:
                continue
        else:
            raise AssertionError("vision never took robot/camera after the demonstration")
        assert seen.t >= 1_800_000_000.0
    finally:
        stop.set()
        thread.join(10)
        publisher.undeclare()
        objects.close()
