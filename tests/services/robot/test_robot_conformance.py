"""The conformance checker over SimRobot, PioneerRobot over TCP and over a pty, and every model."""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
from dataclasses import replace
from typing import Literal

import pytest

from services.robot.config import PioneerConfig, SimConfig
from services.robot.driver.pioneer import PioneerRobot
from services.robot.protocol.models import MODELS
from services.robot.sim.controller import SimPioneer
from services.robot.sim.in_process import SimRobot
from services.robot.sim.launch import start_simulator
from services.robot.sim.server import SimulatorServer
from tests.services.robot.conformance import (
    CHECKS,
    Harness,
    check_failed_reconnects_are_logged,
    check_odometry,
    check_reconnect_to_another_robot,
)
from tests.services.robot.conftest import FAST_SIM, fast_config

Kind = Literal["sim", "tcp", "pty"]


class SimPort:
    """The simulator at the far end of a PioneerRobot's link; unplugged and plugged in again
    on the same TCP port, or another robot swapped in."""

    def __init__(self, cfg: SimConfig, transport: Literal["tcp", "pty"]) -> None:
        self.cfg = cfg
        self.server = start_simulator(cfg, transport=transport)
        self.url = self.server.url

    def sim(self) -> SimPioneer:
        return self.server.sim

    def lock(self) -> threading.RLock:
        return self.server.lock

    def unplug(self) -> None:
        self.server.close()

    def replug(self) -> None:
        self.server = start_simulator(self.cfg, port=self.server.port)

    def swap(self, cfg: SimConfig) -> None:
        self.server.swap_robot(cfg)

    def close(self) -> None:
        self.server.close()


def _harness(kind: Kind, cfg: PioneerConfig, sim: SimConfig = FAST_SIM) -> Iterator[Harness]:
    limits = {"max_speed_mps": cfg.max_speed_mps, "max_omega_radps": cfg.max_omega_radps}
    if kind == "sim":
        robot = SimRobot(cfg, sim=sim)
        yield Harness(
            robot,
            lambda: robot.drop_link(0.3),
            sim=lambda: robot.sim,
            sim_lock=lambda: robot.sim_lock,
            unplug=lambda: robot.drop_link(math.inf),
            replug=lambda: robot.drop_link(0.0),
            **limits,
        )
        robot.close()
        return
    port = SimPort(sim, kind)
    pioneer = PioneerRobot(cfg, url=port.url)

    def drop(server: SimulatorServer = port.server) -> None:
        server.drop_link(mid_packet=True, silence_secs=2.5)

    try:
        yield Harness(
            pioneer,
            drop,
            sim=port.sim,
            sim_lock=port.lock,
            unplug=port.unplug,
            replug=port.replug,
            swap=port.swap,
            **limits,
        )
    finally:
        pioneer.close()
        port.close()


@pytest.fixture(params=["sim", "tcp", "pty"])
def harness(request: pytest.FixtureRequest) -> Iterator[Harness]:
    kind: Kind = request.param
    yield from _harness(kind, fast_config(robot_type="sim" if kind == "sim" else "pioneer"))


@pytest.mark.parametrize("check", sorted(CHECKS))
def test_conformance(harness: Harness, check: str) -> None:
    CHECKS[check](harness)


@pytest.mark.parametrize("kind", ["tcp", pytest.param("pty", marks=pytest.mark.slow)])
def test_a_reconnect_to_another_robot_shows_that_robot_and_nothing_of_the_last(kind: Kind):
    # Servos that settle for 1 s keep a move held long enough to swap the robot under it.
    cfg = fast_config(gripper="paddle", arm_power_settle_secs=1.0)
    bare = replace(FAST_SIM, model="p2de", has_arm=False, has_gripper=False)
    bare = replace(bare, paddle_travel_secs=0.3)
    for h in _harness(kind, cfg, bare):
        check_reconnect_to_another_robot(h)


@pytest.mark.parametrize("kind", ["sim", "tcp"])
def test_failed_reconnect_attempts_are_logged(kind: Kind):
    for h in _harness(kind, fast_config(robot_type="sim" if kind == "sim" else "pioneer")):
        check_failed_reconnects_are_logged(h)


# p2de and p2dx drive in the reconnect test; the whole checker on every model is slow.
@pytest.mark.slow
@pytest.mark.parametrize("check", [*sorted(CHECKS), "odometry"])
@pytest.mark.parametrize("model", sorted(MODELS))
def test_conformance_on_every_model(model: str, check: str):
    for h in _harness("tcp", fast_config(), replace(FAST_SIM, model=model)):
        (check_odometry if check == "odometry" else CHECKS[check])(h)
