"""The simulated world's truth for tests and demos: read in-process, never published on Zenoh."""

from __future__ import annotations

import threading

import msgspec

from services.robot.config import PioneerConfig, RobotServiceConfig, SimConfig, WorldConfig
from services.robot.node import run
from services.robot.sim.fault_config import FaultConfig
from services.robot.sim.in_process import SimRobot
from services.robot.sim.truth import SimTruth
from shared import keys
from shared.session import client_config
from tests.fakes.zenoh_client import wait_for_tokens

LOCKED = SimConfig(
    arm_power_settle_secs=0.2, world=WorldConfig(faults=FaultConfig(door_locked=True))
)


def test_truth_reads_the_robot_while_attached_and_keeps_the_last_view():
    truth = SimTruth()
    assert truth.world() is None and truth.door_angle_rad() is None
    robot = SimRobot(PioneerConfig(robot_type="sim"))
    truth.attach(robot)
    robot.sim.world.door_angle_rad = 0.5  # as if the door had been pulled open
    assert truth.door_angle_rad() == 0.5
    truth.detach()
    robot.sim.world.door_angle_rad = 0.7  # after detaching, the robot is no longer read
    assert truth.door_angle_rad() == 0.5


def test_an_in_process_run_hands_its_truth_to_the_test_and_none_of_it_to_zenoh(
    router_endpoint, client
):
    published: dict[str, bytes] = {}
    arrived = threading.Condition()

    def on_sample(sample):
        with arrived:
            published[str(sample.key_expr)] = sample.payload.to_bytes()
            arrived.notify_all()

    def connected() -> bool:
        raw = published.get(keys.ROBOT_STATE)
        return raw is not None and msgspec.json.decode(raw)["connected"]

    sub = client.declare_subscriber("**", on_sample)
    truth, stop, ready = SimTruth(), threading.Event(), threading.Event()
    cfg = RobotServiceConfig(robot=PioneerConfig(robot_type="sim", sim=LOCKED))
    thread = threading.Thread(
        target=run,
        args=(cfg, client_config([router_endpoint], timeout_secs=5)),
        kwargs={"stop": stop, "ready": ready, "truth": truth},
        daemon=True,
    )
    thread.start()
    try:
        assert ready.wait(30)
        assert "robot" in wait_for_tokens(client, ["robot"], within_secs=10)
        with arrived:
            assert arrived.wait_for(connected, timeout=20), "robot/state never said connected"
    finally:
        stop.set()
        thread.join(10)
        sub.undeclare()
    view = truth.world()
    assert view is not None and view[0].cfg.faults.door_locked
    assert truth.door_angle_rad() == 0.0
    # Only what a real robot has goes on the wire: no door angle, no object positions.
    assert set(published) <= {keys.ROBOT_STATE, keys.ROBOT_CAMERA}
    state = msgspec.json.decode(published[keys.ROBOT_STATE])
    assert not any(word in name for name in state for word in ("door", "handle", "cylinder"))
