"""The serial link unplugged while the robot moves, and plugged in again: safe stop, resync.

The cable is modelled by the simulator's server going deaf and mute (``go_silent``: every byte
either way is lost) over a pty, as a USB-serial cable pulled out, or a TCP link; the robot keeps
running meanwhile, so the simulator's state is the truth of what the robot did on its own.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest

from services.robot.driver.pioneer import PioneerRobot
from services.robot.interface import ArmCommand, BaseCommand, DeviceNotConnectedError
from services.robot.protocol.arcos import SYNC0, SYNC1, SYNC2, Cmd
from services.robot.sim.launch import start_simulator
from services.robot.sim.server import SimulatorServer
from tests.services.robot.conformance import wait_for
from tests.services.robot.conftest import FAST_SIM, fast_config

# What moves the robot; the keep-alive, settings and stops do not.
MOTION = {
    Cmd.VEL, Cmd.RVEL, Cmd.VEL2, Cmd.HEAD, Cmd.DHEAD, Cmd.MOVE, Cmd.ROTATE, Cmd.ARM_POS,
    Cmd.ARM_HOME, Cmd.ARM_PARK, Cmd.GRIPPER,
}  # fmt: skip
# Longer than the robot's own watchdog (2 s, it stops the base) and the driver's link timeout.
UNPLUGGED_SECS = 3.0


def truth(server: SimulatorServer, read: Callable[[SimulatorServer], float]) -> float:
    with server.lock:
        return read(server)


def speed_mmps(server: SimulatorServer) -> float:
    return truth(server, lambda s: float(s.sim.base.v))


def commands_after(server: SimulatorServer, t_sim: float) -> list[int]:
    with server.lock:
        return [c.cmd for t, c in server.sim.log if t > t_sim]


@pytest.fixture(params=["pty", "tcp"])
def link(request: pytest.FixtureRequest) -> Iterator[tuple[SimulatorServer, PioneerRobot]]:
    server = start_simulator(FAST_SIM, transport=request.param)
    robot = PioneerRobot(fast_config(sync_timeout_secs=0.6, arm_speed_ms=30), url=server.url)
    try:
        yield server, robot
    finally:
        robot.close()
        server.close()


def test_an_unplugged_link_stops_the_robot_and_the_replugged_one_resyncs_replaying_nothing(link):
    server, robot = link
    robot.connect()
    wait_for(robot, lambda o: o.arm_ready)
    robot.send_action(BaseCommand(0.2, 0.0))
    wait_for(robot, lambda o: o.v_mps > 0.15, heartbeat=True)
    robot.send_action(ArmCommand((1.4, 0.0, 0.0, 0.0, 0.0)))
    wait_for(robot, lambda o: o.joints_moving[0], heartbeat=True)

    unplugged = server.now_secs()
    server.go_silent(UNPLUGGED_SECS)
    # The commander goes on as long as the driver takes its calls: those bytes are lost too.
    deadline = time.monotonic() + UNPLUGGED_SECS
    while robot.get_observation().connected and time.monotonic() < deadline:
        try:
            robot.heartbeat()
            robot.send_action(BaseCommand(0.2, 0.0))
        except DeviceNotConnectedError:
            break
        time.sleep(0.05)
    assert not robot.get_observation().connected
    # No byte reaches the robot, so it stops its base by itself (its own watchdog, 2 s).
    while speed_mmps(server) != 0.0:
        assert server.now_secs() < unplugged + UNPLUGGED_SECS, "the base ran on, unplugged"
        time.sleep(0.01)

    back = wait_for(robot, lambda o: o.connected and o.reconnects == 1, timeout_secs=10.0)
    sent = commands_after(server, unplugged)
    # A whole SYNC0, SYNC1, SYNC2 handshake and OPEN again, after the link came back.
    handshake = [SYNC0, SYNC1, SYNC2, Cmd.OPEN]
    assert any(sent[i : i + 4] == handshake for i in range(len(sent))), sent
    # The robot stays still: the observation after the resync says so, and so does the truth.
    wait_for(robot, lambda o: o.t_state is not None and o.t_state > back.t)
    time.sleep(0.3)  # a quiet while: a command kept from before the cut would come now
    assert robot.get_observation().v_mps == 0.0 and speed_mmps(server) == 0.0
    # Nothing sent before the cut (the base's speed, the arm's target) was sent again after the
    # resync (a command the driver sent just before the silence began may arrive before it).
    resync = next(i for i in range(len(sent)) if sent[i : i + 4] == handshake)
    since = commands_after(server, unplugged)[resync:]
    assert [Cmd(c).name for c in since if c in MOTION] == []

    robot.send_action(BaseCommand(0.1, 0.0))
    wait_for(robot, lambda o: o.v_mps > 0.05, heartbeat=True)
