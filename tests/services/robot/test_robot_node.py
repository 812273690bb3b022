"""The robot service over a real Zenoh router, driving the simulator through the real driver."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

import msgspec
import pytest

from services.robot.config import PioneerConfig, RobotServiceConfig, SimConfig
from services.robot.node import run
from shared import keys
from shared.messages import RobotHealth, RobotState
from shared.session import client_config
from tests.conftest import free_port
from tests.fakes.zenoh_client import ask, ask_raw, wait_for_tokens

TICK_RAD = math.pi / 2 / 127  # the simulator's ARMINFO: 127 ticks per 90 degrees (invented)


class StateWatch:
    """Collects robot/state and wakes waiters on every message."""

    def __init__(self, session):
        self.states: list[RobotState] = []
        self._cond = threading.Condition()
        self._sub = session.declare_subscriber(keys.ROBOT_STATE, self._on)

    def _on(self, sample):
        state = msgspec.json.decode(sample.payload.to_bytes(), type=RobotState)
        with self._cond:
            self.states.append(state)
            self._cond.notify_all()

    def wait(self, predicate: Callable[[RobotState], bool], within_secs: float) -> RobotState:
        with self._cond:
            ok = self._cond.wait_for(
                lambda: bool(self.states) and predicate(self.states[-1]), timeout=within_secs
            )
            assert ok, f"state never satisfied the condition; last: {self.states[-1:]}"
            return self.states[-1]

    def close(self):
        self._sub.undeclare()


@pytest.fixture
def robot_service(router_endpoint, client):
    started = []

    def start(cfg: RobotServiceConfig | None = None) -> StateWatch:
        stop, ready = threading.Event(), threading.Event()
        watch = StateWatch(client)
        thread = threading.Thread(
            target=run,
            args=(cfg or RobotServiceConfig(), client_config([router_endpoint], timeout_secs=5)),
            kwargs={"stop": stop, "ready": ready},
            daemon=True,
        )
        thread.start()
        assert ready.wait(30)
        assert "robot" in wait_for_tokens(client, ["robot"], within_secs=10)
        started.append((stop, thread, watch))
        return watch

    yield start
    for stop, thread, watch in started:
        watch.close()
        stop.set()
        thread.join(10)


def robot_health(client) -> RobotHealth:
    return msgspec.convert(ask(client, keys.health("robot")), RobotHealth)


def test_a_joint_command_converges_in_robot_state(robot_service, client):
    watch = robot_service()
    watch.wait(lambda s: s.connected, 20)
    health = robot_health(client)
    assert (health.service, health.connected, health.model, health.model_source) == (
        "robot",
        True,
        "p2dx",
        "robot",
    )
    assert (health.has_arm, health.gripper, health.has_gripper) == (True, "arm", True)
    target = [0.3, 0.2, -0.25, 0.1, 0.4]
    sent = ask(client, keys.ROBOT_CMD_ARM, {"joints_rad": target})
    assert sent["clamped"] is False
    assert sent["joints_rad"] == pytest.approx(target, abs=TICK_RAD)

    def arrived(state: RobotState) -> bool:
        return all(abs(a - b) <= TICK_RAD for a, b in zip(state.joints_rad, target, strict=True))

    state = watch.wait(arrived, 30)
    assert state.arm_power is True
    seqs = [s.seq for s in watch.states]
    assert seqs == sorted(seqs)


def test_out_of_range_commands_come_back_clamped(robot_service, client):
    watch = robot_service()
    watch.wait(lambda s: s.connected, 20)
    arm = ask(client, keys.ROBOT_CMD_ARM, {"joints_rad": [3.0, 0.0, 0.0, 0.0, -9.0]})
    assert arm["clamped"] is True
    assert arm["joints_rad"][0] == pytest.approx(math.pi / 2, abs=TICK_RAD)
    # Joint 5 also stops at its ARMINFO tick range: -9 rad lands where the lowest tick is.
    lowest = ask(client, keys.ROBOT_CMD_ARM, {"joints_rad": [0.0, 0.0, 0.0, 0.0, -math.pi / 2]})
    assert arm["joints_rad"][4] == lowest["joints_rad"][4] >= -math.pi / 2
    base = ask(client, keys.ROBOT_CMD_BASE, {"v_mps": 5.0, "omega_radps": -9.0})
    assert base["clamped"] is True
    limits = PioneerConfig()
    assert abs(base["v_mps"]) <= limits.max_speed_mps + 1e-9
    assert abs(base["omega_radps"]) <= limits.max_omega_radps + 1e-9
    assert ask(client, keys.ROBOT_CMD_STOP)["stopped"] is True
    assert ask(client, keys.ROBOT_CMD_GRIPPER, {"action": "open"})["opening"] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("key", "payload", "needle"),
    [
        (keys.ROBOT_CMD_ARM, {"joints_rad": [0, 0, 0]}, "$.joints_rad"),
        (keys.ROBOT_CMD_ARM, b'{"joints_rad": [0, 0, NaN, 0, 0]}', "NaN"),
        (keys.ROBOT_CMD_BASE, {"v_mps": "fast"}, "$.v_mps"),
        (keys.ROBOT_CMD_GRIPPER, {"opening": 2}, "$.opening"),
        (keys.ROBOT_CMD_STOP, {"now": True}, "now"),
    ],
)
def test_bad_commands_never_reach_the_robot(robot_service, client, key, payload, needle):
    watch = robot_service()
    # Settled first: the arm's first packets after connecting may still change its joints.
    before = watch.wait(lambda s: s.connected and s.arm_power and not any(s.joints_moving), 20)
    before = watch.wait(lambda s: s.last_packet_t > before.last_packet_t, 5)
    kind, body = ask_raw(client, key, payload)
    assert (kind, body["error"]) == ("err", "bad_request")
    assert needle in body["message"]
    after = watch.wait(lambda s: s.seq > before.seq + 2, 5)
    assert after.joints_rad == before.joints_rad


def test_without_a_robot_state_says_disconnected_and_commands_are_unreachable(
    robot_service, client
):
    absent = f"socket://127.0.0.1:{free_port()}"
    watch = robot_service(RobotServiceConfig(robot=PioneerConfig(port_url=absent)))
    state = watch.wait(lambda s: s.seq >= 2, 10)
    assert state.connected is False
    kind, body = ask_raw(client, keys.ROBOT_CMD_ARM, {"joints_rad": [0, 0, 0, 0, 0]})
    assert (kind, body["error"]) == ("err", "unreachable")
    assert ask(client, "health/robot")["service"] == "robot"


def test_a_robot_without_arm_and_gripper_refuses_them_and_health_says_what_it_is(
    robot_service, client
):
    bare = SimConfig(model="p2de", has_arm=False, has_gripper=False, arm_power_settle_secs=0.2)
    watch = robot_service(RobotServiceConfig(robot=PioneerConfig(gripper="paddle", sim=bare)))
    watch.wait(lambda s: s.connected, 20)
    health = robot_health(client)
    assert (health.robot_subclass, health.model, health.model_source) == ("p2de", "p2de", "robot")
    assert (health.has_arm, health.gripper, health.has_gripper) == (False, "paddle", False)
    kind, body = ask_raw(client, keys.ROBOT_CMD_GRIPPER, {"action": "close"})
    assert (kind, body["error"]) == ("err", "unreachable") and "CONFIGpac" in body["message"]
    kind, body = ask_raw(client, keys.ROBOT_CMD_ARM, {"joints_rad": [0.1, 0, 0, 0, 0]})
    assert (kind, body["error"]) == ("err", "unreachable") and "ARMINFO" in body["message"]


def test_a_wildcard_query_commands_nothing(robot_service, client):
    watch = robot_service()
    watch.wait(lambda s: s.connected, within_secs=10)
    for wildcard in ("robot/cmd/*", "robot/**"):
        kind, body = ask_raw(client, wildcard, {"v_mps": 0.3})
        assert kind == "err" and "by its own key" in body["message"], (wildcard, body)
    assert ask_raw(client, keys.ROBOT_CMD_BASE, {"v_mps": 0.0})[0] == "ok"
    assert watch.wait(lambda s: s.connected, within_secs=5).v_mps == 0.0
    health = robot_health(client)
    assert health.errors >= 2
