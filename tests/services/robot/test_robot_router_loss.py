"""The robot service loses its Zenoh router: the robot stops, and nothing from before moves it.

The router is a process of its own (`services.router.RouterProcess`), killed with SIGKILL as a
crash would and started again on the same endpoint. The robot service is the real node in this
process, driving the simulator over TCP, whose state and command log are the truth.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import msgspec
import pytest
import zenoh

from services.robot.config import RobotServiceConfig
from services.robot.node import run
from services.robot.node_router import CommandGate, RouterWatch
from services.robot.protocol.arcos import Cmd
from services.robot.sim.launch import start_simulator
from services.robot.sim.server import SimulatorServer
from services.router import RouterProcess
from services.supervisor import free_endpoint
from shared import keys
from shared.codec import RequestError
from shared.messages import RobotHealth
from shared.session import client_config, open_session
from tests.fakes.zenoh_client import ask, wait_for_tokens
from tests.services.robot.conftest import FAST_SIM, fast_config

# What moves the robot; the keep-alive, settings and the stop do not.
MOTION = {
    Cmd.VEL, Cmd.RVEL, Cmd.VEL2, Cmd.HEAD, Cmd.DHEAD, Cmd.MOVE, Cmd.ROTATE, Cmd.ARM_POS,
    Cmd.ARM_HOME, Cmd.ARM_PARK, Cmd.GRIPPER,
}  # fmt: skip
FAR_JOINT_RAD = 1.4  # joint 1's target: about 3 s of travel at 30 ms a tick


def wait_until(pred: Callable[[], bool], within_secs: float, what: str) -> None:
    """Poll ``pred`` (no event tells when the simulator's state changes) until the deadline."""
    deadline = time.monotonic() + within_secs
    while not pred():
        assert time.monotonic() < deadline, f"{what} not within {within_secs} s"
        time.sleep(0.01)


@dataclass
class Rig:
    router: RouterProcess
    server: SimulatorServer
    client: zenoh.Session

    def commands_since(self, t_sim: float) -> list[tuple[float, int]]:
        with self.server.lock:
            return [(t, c.cmd) for t, c in self.server.sim.log if t > t_sim]

    def sent_since(self, t_sim: float) -> list[int]:
        return [c for _, c in self.commands_since(t_sim)]

    def base_speed(self) -> float:
        with self.server.lock:
            return float(self.server.sim.base.v)

    def joint1(self) -> tuple[int, int]:
        """(ticks, target ticks) of the arm's joint 1."""
        with self.server.lock:
            return self.server.sim.arm.ticks[0], self.server.sim.arm.target[0]

    def health(self) -> RobotHealth:
        return msgspec.convert(ask(self.client, keys.health("robot")), RobotHealth)


@pytest.fixture
def rig() -> Iterator[Rig]:
    endpoint = free_endpoint()
    router = RouterProcess([endpoint])
    router.start()
    server = start_simulator(FAST_SIM)
    cfg = RobotServiceConfig(robot=fast_config(port_url=server.url, arm_speed_ms=30))
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(
        target=run,
        args=(cfg, client_config([endpoint], timeout_secs=10)),
        kwargs={"stop": stop, "ready": ready},
        daemon=True,
    )
    try:
        with open_session(client_config([endpoint], timeout_secs=10)) as client:
            thread.start()
            assert ready.wait(30)
            assert "robot" in wait_for_tokens(client, ["robot"], within_secs=10)
            yield Rig(router, server, client)
    finally:
        stop.set()
        thread.join(10)
        router.stop()
        server.close()


def test_the_robot_stops_when_its_router_dies_and_acts_on_nothing_from_before(rig):
    wait_until(lambda: rig.health().connected, 20, "the robot connected")
    wait_until(lambda: bool(rig.server.sim.arm.power), 10, "the arm powered")
    # The base driven and the arm sent far, as a commander does just before the router dies.
    for _ in range(10):
        ask(rig.client, keys.ROBOT_CMD_BASE, {"v_mps": 0.2})
        if rig.base_speed() > 150:
            break
        time.sleep(0.1)
    ask(rig.client, keys.ROBOT_CMD_ARM, {"joints_rad": [FAR_JOINT_RAD, 0.0, 0.0, 0.0, 0.0]})
    wait_until(lambda: rig.joint1()[0] != rig.joint1()[1], 5, "joint 1 moving")
    assert rig.base_speed() > 150
    killed_sim = rig.server.now_secs()
    rig.router.kill()

    # The stop comes at once, long before the base command watchdog (1 s here) could.
    wait_until(lambda: rig.base_speed() == 0.0, 0.5, "the base stopped after the router died")
    wait_until(lambda: Cmd.ARM_STOP in rig.sent_since(killed_sim), 0.5, "the arm held")
    assert Cmd.E_STOP in rig.sent_since(killed_sim)
    # The arm is held where it was, short of the target asked before the loss.
    ticks, target = rig.joint1()
    assert ticks == target
    held = ticks
    # Commands asked during the outage reach nobody and are not kept for later.
    replies = rig.client.get(keys.ROBOT_CMD_BASE, payload=b'{"v_mps": 0.2}', timeout=0.5)
    assert [r for r in replies if r.ok is not None] == []

    time.sleep(1.0)  # an outage: the router is away for a while
    rig.router.start()
    assert "robot" in wait_for_tokens(rig.client, ["robot"], within_secs=10)
    health = rig.health()
    assert (health.router_losses, health.connected) == (1, True)
    assert health.router_outage_secs >= 1.0
    # Nothing moved the robot since the stop (an arm command's last joints may still have been
    # on the wire when the router died): no command from before the loss was replayed.
    stopped_at = next(t for t, c in rig.commands_since(killed_sim) if c == Cmd.E_STOP)
    moved = [Cmd(c).name for _, c in rig.commands_since(stopped_at) if c in MOTION]
    assert moved == []
    assert rig.base_speed() == 0.0 and rig.joint1() == (held, held)

    # A new command is taken again.
    ask(rig.client, keys.ROBOT_CMD_BASE, {"v_mps": 0.1})
    wait_until(lambda: rig.base_speed() > 50, 5, "the base driven after the router came back")
    ask(rig.client, keys.ROBOT_CMD_STOP, {})


class FakeInfo:
    """The part of ``session.info`` the watch uses: router transports opened and closed."""

    def __init__(self) -> None:
        self.routers: list[str] = ["r1"]
        self.on_event: Callable[[object], None] = lambda _e: None

    def routers_zid(self) -> list[str]:
        return list(self.routers)

    def declare_transport_events_listener(self, handler, *, history):
        self.on_event = handler
        return self

    def undeclare(self) -> None:
        pass

    def router_event(self, kind: zenoh.SampleKind, zid: str) -> None:
        transport = type("T", (), {"whatami": zenoh.WhatAmI.ROUTER, "zid": zid})()
        self.on_event(type("E", (), {"kind": kind, "transport": transport})())


class GateRig:
    """A gate and its watch on a fake session; one slow command that runs until released."""

    def __init__(self) -> None:
        self.info = FakeInfo()
        self.gate = CommandGate()
        self.stops: list[str] = []
        self.release, self.entered = threading.Event(), threading.Event()
        self.stopped = threading.Condition()
        session = type("S", (), {"info": self.info})()
        self.watch = RouterWatch(session, self.gate, self._stop_robot)  # type: ignore[arg-type]

    def _stop_robot(self) -> None:
        with self.stopped:
            self.stops.append("done" if self.release.is_set() else "running")
            self.stopped.notify_all()

    def slow_command(self, _request: object) -> str:
        self.entered.set()
        self.release.wait(5)
        return "sent"

    def start_slow_command(self) -> threading.Thread:
        command = threading.Thread(target=self.gate.wrap(self.slow_command), args=(None,))
        command.start()
        assert self.entered.wait(5)
        return command

    def router_lost(self) -> None:
        self.info.routers = []
        self.info.router_event(zenoh.SampleKind.DELETE, "r1")

    def router_back(self) -> None:
        self.info.routers = ["r2"]
        self.info.router_event(zenoh.SampleKind.PUT, "r2")

    def wait_stops(self, want: list[str]) -> None:
        with self.stopped:
            assert self.stopped.wait_for(lambda: self.stops == want, 5), self.stops


@pytest.fixture
def gate_rig() -> Iterator[GateRig]:
    made = GateRig()
    made.watch.start()
    try:
        yield made
    finally:
        made.release.set()
        made.watch.close()


def test_a_command_running_when_the_router_goes_is_followed_by_a_second_stop(gate_rig):
    rig = gate_rig
    command = rig.start_slow_command()
    rig.router_lost()
    rig.wait_stops(["running"])
    with pytest.raises(RequestError, match="lost its Zenoh router"):
        rig.gate.wrap(rig.slow_command)(None)
    rig.release.set()
    command.join(5)
    rig.wait_stops(["running", "done"])
    rig.router_back()
    assert rig.gate.wrap(lambda _r: "taken")(None) == "taken"
    assert rig.watch.losses == 1 and rig.watch.last_outage_secs > 0


def _refused(_request: object) -> str:
    raise RequestError("bad_request", "joint 1 is not a number")


@pytest.mark.parametrize(
    ("after", "takes_charge", "stops_wanted"),
    [
        # A base or arm command taken since the router came back: its sender is in charge.
        (lambda _r: "new target", True, ["running"]),
        # A gripper command (a stop does not touch the gripper) or a refused one takes no
        # charge: the late command from before the loss is stopped again.
        (lambda _r: "gripper closed", False, ["running", "done"]),
        (_refused, True, ["running", "done"]),
    ],
    ids=["arm", "gripper", "refused"],
)
def test_the_second_stop_spares_only_a_command_taken_after_the_router_came_back(
    gate_rig, caplog, after, takes_charge, stops_wanted
):
    rig = gate_rig
    caplog.set_level("INFO", logger="services.robot.node_router")
    old = rig.start_slow_command()
    rig.router_lost()
    rig.wait_stops(["running"])
    # The router is back before the old command finished, and a commander sends a new one.
    rig.router_back()
    with contextlib.suppress(RequestError):
        rig.gate.wrap(after, takes_charge=takes_charge)(None)
    rig.release.set()
    old.join(5)

    def decided() -> bool:
        return "finished after a newer one" in caplog.text or len(rig.stops) > 1

    wait_until(decided, 5, "the watch's decision")
    assert rig.stops == stops_wanted
