"""The planner on the robot over Zenoh never acts on percepts older than its staleness bound.

A fake robot answers ``robot/cmd/*`` and this test plays the robot's ``robot/state`` and the
robot camera's ``percept/objects`` (the handle out of view), both stamped ``age`` ago: once
(age 0) the execution acts on them, Search turning the base; once (age 5 s, beyond
``stale_secs``) it must not, and fails saying it has no fresh snapshot.
"""

from __future__ import annotations

import threading
import time

import msgspec
import pytest
import zenoh

from services.planner.config import ExecutionConfig, PlannerConfig
from services.planner.node import run
from services.robot.node import disconnected_state
from shared import keys
from shared.codec import encode
from shared.messages import ObjectPercept, Objects
from tests.fakes.services import services
from tests.fakes.zenoh_client import ask

REPLIES = {
    keys.ROBOT_CMD_ARM: b'{"joints_rad": [0.0, 1.4, -1.55, 0.0, 1.5], "clamped": false}',
    keys.ROBOT_CMD_BASE: b'{"v_mps": 0.0, "omega_radps": 0.0, "clamped": false}',
    keys.ROBOT_CMD_GRIPPER: b'{"action": "open", "opening": 1.0}',
    keys.ROBOT_CMD_STOP: b'{"stopped": true, "t": 0.0}',
}


class FakeRobot:
    """Answers every robot command and records its key; says the arm is home."""

    def __init__(self, session: zenoh.Session) -> None:
        self.keys: list[str] = []
        self.base = threading.Event()
        self._queryables = [session.declare_queryable(k, self._on) for k in REPLIES]

    def _on(self, query: zenoh.Query) -> None:
        with query:
            key = str(query.key_expr)
            self.keys.append(key)
            query.reply(query.key_expr, REPLIES[key])
            if key == keys.ROBOT_CMD_BASE:
                self.base.set()

    def unplug(self) -> None:
        """Answer nothing more: an execution still running fails at its next command."""
        for queryable in self._queryables:
            queryable.undeclare()
        self._queryables = []


def _play(session: zenoh.Session, age_secs: float, stop: threading.Event) -> None:
    """robot/state and percept/objects at 20 Hz, stamped ``age_secs`` ago."""
    state_pub = session.declare_publisher(keys.ROBOT_STATE)
    objects_pub = session.declare_publisher(keys.PERCEPT_OBJECTS)
    handle = ObjectPercept(
        name="fridge_handle",
        u_px=0,
        v_px=0,
        area_px=0,
        bearing_rad=0,
        distance_m=None,
        visible=False,
    )
    home = list(ExecutionConfig().home_joints_rad)
    seq = 0
    try:
        while not stop.wait(0.05):
            t = time.time() - age_secs
            state = msgspec.structs.replace(
                disconnected_state(seq), t=t, connected=True, joints_rad=home, last_packet_t=t
            )
            state_pub.put(encode(state))
            objects_pub.put(encode(Objects(t=t, seq=seq, objects=[handle], camera_on_robot=True)))
            seq += 1
    finally:
        state_pub.undeclare()
        objects_pub.undeclare()


@pytest.mark.parametrize("age_secs", [0.0, 5.0], ids=["fresh", "stale"])
def test_percepts_older_than_the_bound_are_never_acted_on(
    router_endpoint, client, new_client, age_secs
):
    assert age_secs == 0.0 or age_secs > PlannerConfig().execution.stale_secs
    robot = FakeRobot(new_client())
    stop = threading.Event()
    player = threading.Thread(target=_play, args=(new_client(), age_secs, stop), daemon=True)
    player.start()
    try:
        with services(router_endpoint, client) as started:
            started.start(run, PlannerConfig(), name="planner")
            replies: list[dict[str, object]] = []
            asking = threading.Thread(
                target=lambda: replies.append(
                    ask(client, keys.ACTIONS_EXECUTE, {"name": "open_door"}, timeout_secs=30)
                ),
                daemon=True,
            )
            asking.start()
            if age_secs == 0.0:
                # Fresh percepts: Search turns the base to look for the handle.
                assert robot.base.wait(15), robot.keys
                robot.unplug()
                asking.join(30)
            else:
                asking.join(30)
                assert replies, "actions/execute did not answer"
                assert replies[0]["success"] is False
                assert "no fresh environment-robot snapshot" in str(replies[0]["reason"])
                # Only the home pose (from no percept) and the stop reached the robot.
                assert set(robot.keys) == {keys.ROBOT_CMD_ARM, keys.ROBOT_CMD_STOP}, robot.keys
                assert robot.keys.count(keys.ROBOT_CMD_ARM) == 1
    finally:
        stop.set()
        player.join(5)
        robot.unplug()
