"""Link faults between the driver and the simulator: the driver recovers, nothing unsafe is sent."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

import pytest
import serial

from services.robot.config import INVENTED_ARM_JOINTS, PioneerConfig, SimConfig, SimFaults
from services.robot.driver.pioneer import PioneerRobot
from services.robot.interface import ArmCommand, BaseCommand, StopCommand
from services.robot.protocol.arcos import Cmd, PacketType, command, split_two_byte
from services.robot.protocol.receiver import PacketReceiver
from services.robot.sim.launch import start_simulator
from services.robot.sim.server import SimulatorServer
from tests.services.robot.conformance import wait_for
from tests.services.robot.conftest import FAST_SIM, fast_config

MOTION = {Cmd.VEL, Cmd.RVEL, Cmd.VEL2, Cmd.HEAD, Cmd.DHEAD, Cmd.MOVE, Cmd.ARM_POS}


def unsafe_commands(
    server: SimulatorServer, cfg: PioneerConfig, *, quiet_after: float | None = None
) -> list[str]:
    """Commands in the simulator's log outside the limits, or motion sent after `quiet_after`."""
    bad = []
    with server.lock:
        log = list(server.sim.log)
    for t, c in log:
        v = c.value or 0
        if c.cmd == Cmd.VEL and abs(v) > cfg.max_speed_mps * 1000:
            bad.append(f"VEL {v}")
        if c.cmd == Cmd.RVEL and abs(v) > math.degrees(cfg.max_omega_radps):
            bad.append(f"RVEL {v}")
        if c.cmd == Cmd.ARM_POS:
            joint, ticks = split_two_byte(v)
            info = INVENTED_ARM_JOINTS[joint - 1]
            if not info.min <= ticks <= info.max:
                bad.append(f"ARM_POS {joint} {ticks}")
        if quiet_after is not None and t > quiet_after and c.cmd in MOTION:
            bad.append(f"{Cmd(c.cmd).name} {v} after the fault")
    return bad


def serve(sim: SimConfig) -> Iterator[tuple[SimulatorServer, PioneerRobot, PioneerConfig]]:
    server = start_simulator(sim)
    cfg = fast_config(sync_timeout_secs=0.6)
    robot = PioneerRobot(cfg, url=server.url)
    try:
        yield server, robot, cfg
    finally:
        robot.close()
        server.close()


def drive_and_stop(robot: PioneerRobot) -> None:
    robot.send_action(BaseCommand(0.2, 0.0))
    wait_for(robot, lambda o: abs(o.v_mps - 0.2) < 0.02, heartbeat=True)
    robot.send_action(StopCommand())
    wait_for(robot, lambda o: abs(o.v_mps) < 1e-3)


@pytest.mark.parametrize(
    "faults",
    # Periods are coprime with the 3 replies of a SYNC sequence, so some sequence gets through.
    [SimFaults(garbage_every_n=2), SimFaults(corrupt_every_n=5), SimFaults(truncate_every_n=4)],
    ids=["garbage", "bad_checksum", "truncated"],
)
def test_corrupted_stream_is_survived(faults):
    for server, robot, cfg in serve(replace(FAST_SIM, faults=faults)):
        robot.connect()
        drive_and_stop(robot)
        start = wait_for(robot, lambda o: o.arm_ready)
        target = tuple(q + 0.1 for q in start.joints_rad)
        sent = robot.send_action(ArmCommand(target))
        wait_for(robot, lambda o, s=sent: o.joints_rad == s.joints_rad and not any(o.joints_moving))
        assert sum(server.faults.injected.values()) > 0
        if faults.garbage_every_n == 0:
            assert robot.get_observation().rx_bad_packets > 0
        assert robot.get_observation().connected
        assert unsafe_commands(server, cfg) == []


def test_link_dropping_mid_packet_reconnects_without_resuming_motion():
    for server, robot, cfg in serve(FAST_SIM):
        robot.connect()
        robot.send_action(BaseCommand(0.2, 0.0))
        wait_for(robot, lambda o: o.v_mps > 0.1, heartbeat=True)
        fault_at = server.now_secs()
        # Silent for longer than the 1 s link timeout, so that the pty link is seen lost too.
        server.drop_link(mid_packet=True, silence_secs=2.5)
        wait_for(robot, lambda o: not o.connected)
        wait_for(robot, lambda o: o.connected, timeout_secs=10.0)
        wait_for(robot, lambda o: abs(o.v_mps) < 1e-3)
        assert server.connections >= 2
        assert unsafe_commands(server, cfg, quiet_after=fault_at) == []
        drive_and_stop(robot)


def test_reset_notice_makes_the_driver_start_a_new_session():
    for server, robot, cfg in serve(FAST_SIM):
        robot.connect()
        wait_for(robot, lambda o: o.arm_ready)
        robot.send_action(BaseCommand(0.1, 0.0))
        wait_for(robot, lambda o: o.v_mps > 0.05, heartbeat=True)
        fault_at = server.now_secs()
        server.inject_reset()
        wait_for(robot, lambda o: not o.connected, heartbeat=True)
        wait_for(robot, lambda o: o.connected and o.reconnects == 1, timeout_secs=10.0)
        # Motors and arm are brought up again after the reset, and nothing moves meanwhile.
        wait_for(robot, lambda o: o.motors_enabled and o.arm_ready and abs(o.v_mps) < 1e-3)
        assert unsafe_commands(server, cfg, quiet_after=fault_at) == []


def test_a_slow_robot_is_still_driven():
    for server, robot, cfg in serve(replace(FAST_SIM, reply_delay_secs=0.25)):
        robot.connect()
        drive_and_stop(robot)
        assert unsafe_commands(server, cfg) == []


def crashed_client(url: str) -> None:
    """A client that opens a session and dies without CLOSE, leaving the robot open."""
    port = serial.serial_for_url(url, timeout=0.5)
    try:
        for step in (Cmd.PULSE, Cmd.OPEN, Cmd.CLOSE, Cmd.OPEN):
            port.write(command(step))
        rx, got = PacketReceiver(), []
        for _ in range(100):
            got += rx.feed(port.read(64))
            if any(body[0] == PacketType.SIP_STOPPED for body in got):
                return
        pytest.fail(f"the crashed client never saw a SIP: {got}")
    finally:
        port.close()


def test_a_stale_session_is_closed_and_reopened():
    for server, robot, _cfg in serve(FAST_SIM):
        crashed_client(server.url)
        with server.lock:
            assert server.sim.is_open
            before = len(server.sim.log)
        robot.connect()
        with server.lock:
            sent = [c.cmd for _, c in list(server.sim.log)[before:]]
        # SYNC0 got SIPs instead of an echo, so CLOSE, then a full SYNC0/1/2 and OPEN.
        assert sent[:6] == [Cmd.PULSE, Cmd.CLOSE, Cmd.PULSE, Cmd.OPEN, Cmd.CLOSE, Cmd.OPEN]
        drive_and_stop(robot)
