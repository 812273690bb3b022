"""Driver behaviour beyond the conformance checker: what reaches the wire and when."""

from __future__ import annotations

import logging
import math
import socket
import threading
from collections.abc import Callable
from dataclasses import replace

import pytest

from services.robot.driver.pioneer import PioneerRobot
from services.robot.driver.sender import NotSentError
from services.robot.interface import (
    ArmCommand,
    ArmModeCommand,
    DeviceNotConnectedError,
    GripperCommand,
    HeadingCommand,
    MoveCommand,
    StopCommand,
    WheelsCommand,
)
from services.robot.protocol.arcos import Cmd, DecodedCommand, split_two_byte
from services.robot.sim.in_process import SimRobot
from services.robot.sim.launch import start_simulator
from tests.services.robot.conformance import wait_for
from tests.services.robot.conftest import FAST_SIM, fast_config


def logged(robot: SimRobot, since: int = 0) -> list[DecodedCommand]:
    with robot.sim_lock:
        return [c for _, c in list(robot.sim.log)[since:]]


def wait_logged(
    robot: SimRobot, pred: Callable[[list[DecodedCommand]], bool]
) -> list[DecodedCommand]:
    got: list[DecodedCommand] = []

    def check(_obs: object) -> bool:
        nonlocal got
        got = logged(robot)
        return pred(got)

    wait_for(robot, check)
    return got


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_connecting_to_nothing_fails_and_says_where():
    url = f"socket://127.0.0.1:{free_port()}"
    robot = PioneerRobot(fast_config(), url=url)
    with pytest.raises(ConnectionError, match=url):
        robot.connect()
    assert not robot.is_connected
    with pytest.raises(DeviceNotConnectedError, match=r"PioneerRobot.connect\(\)"):
        robot.heartbeat()


def test_only_joints_that_changed_are_sent():
    with SimRobot(fast_config(robot_type="sim")) as robot:
        wait_for(robot, lambda o: o.arm_ready)
        start = len(logged(robot))
        q = (0.1, 0.2, -0.3, 0.0, 0.4)
        robot.send_action(ArmCommand(q))
        robot.send_action(ArmCommand(q))
        robot.send_action(ArmCommand((0.1, 0.2, -0.3, 0.0, -0.4)))
        pos = [
            split_two_byte(c.value or 0)[0] for c in logged(robot, start) if c.cmd == Cmd.ARM_POS
        ]
        assert pos == [1, 2, 3, 4, 5, 5]


def test_arm_moves_wait_for_the_servos_to_settle_and_are_answered_once_sent():
    cfg = fast_config(robot_type="sim", arm_power_settle_secs=0.4)
    with SimRobot(cfg) as robot:
        assert not robot.get_observation().arm_ready
        sent = robot.send_action(ArmCommand((0.2, 0.0, 0.0, 0.0, 0.0)))
        # The answer waited for the move to go out, after the servos settled.
        assert robot.get_observation().arm_ready
        with robot.sim_lock:
            log = list(robot.sim.log)
        power_at = next(t for t, c in log if c.cmd == Cmd.ARM_POWER and c.value == 1)
        first_pos = next(t for t, c in log if c.cmd == Cmd.ARM_POS)
        assert first_pos >= power_at + robot.sim.cfg.arm_power_settle_secs
        wait_for(robot, lambda o: o.joints_rad == sent.joints_rad and not any(o.joints_moving))


def test_a_held_move_that_a_stop_cancels_is_not_answered_as_sent():
    with SimRobot(fast_config(robot_type="sim", arm_power_settle_secs=1.0)) as robot:
        outcome: list[object] = []
        calling = threading.Event()

        def move() -> None:
            calling.set()
            try:
                outcome.append(robot.send_action(ArmCommand((0.2, 0.0, 0.0, 0.0, 0.0))))
            except NotSentError as exc:
                outcome.append(exc)

        thread = threading.Thread(target=move)
        thread.start()
        calling.wait(5.0)
        robot.send_action(StopCommand())
        thread.join(5.0)
        assert len(outcome) == 1 and isinstance(outcome[0], NotSentError), outcome
        assert "a stop cancelled it" in str(outcome[0])
        assert Cmd.ARM_POS not in [c.cmd for c in logged(robot)]


def test_a_robot_naming_an_unknown_model_gets_the_fallback_and_a_warning(caplog):
    caplog.set_level(logging.INFO, logger="services.robot.driver.arcos_robot")
    server = start_simulator(replace(FAST_SIM, robot_subclass="p9zz"))
    robot = PioneerRobot(fast_config(), url=server.url)
    try:
        robot.connect()
        obs = robot.get_observation()
        assert (obs.robot_subclass, obs.robot_model, obs.model_source) == (
            "p9zz",
            "p2dx",
            "fallback",
        )
    finally:
        robot.close()
        server.close()
    said = {r.levelname: r.getMessage() for r in caplog.records}
    assert "model p2dx (fallback; the robot says p9zz), arm: yes, arm gripper: yes" in said["INFO"]
    assert "names 'p9zz', which is not in the model table" in said["WARNING"]


def test_idle_driver_pulses_inside_the_robot_watchdog():
    with SimRobot(fast_config(robot_type="sim")) as robot:
        start = len(logged(robot))
        wait_logged(robot, lambda log: Cmd.PULSE in [c.cmd for c in log[start:]])
        assert not robot.sim.watchdog_tripped


def test_disconnect_stops_disables_and_closes():
    robot = SimRobot(fast_config(robot_type="sim"))
    robot.connect()
    robot.disconnect()
    tail = [c.cmd for c in logged(robot)[-3:]]
    assert tail == [Cmd.STOP, Cmd.ENABLE, Cmd.CLOSE]
    assert logged(robot)[-2].value == 0 and not robot.sim.is_open


def test_stop_reaches_the_robot_and_stops_the_arm():
    with SimRobot(fast_config(robot_type="sim")) as robot:
        wait_for(robot, lambda o: o.arm_ready)
        robot.send_action(ArmCommand((1.0, 1.0, 1.0, 1.0, 1.0)))
        wait_for(robot, lambda o: any(o.joints_moving))
        robot.send_action(StopCommand(emergency=True))
        wait_for(robot, lambda o: not any(o.joints_moving))
        cmds = [c.cmd for c in logged(robot)]
        assert Cmd.E_STOP in cmds and Cmd.ARM_STOP in cmds


def test_heading_move_and_wheel_commands_drive_the_base():
    with SimRobot(fast_config(robot_type="sim")) as robot:
        robot.send_action(HeadingCommand(math.pi / 4))
        wait_for(
            robot,
            lambda o: abs(o.theta_rad - math.pi / 4) < 0.02 and abs(o.omega_radps) < 0.01,
            heartbeat=True,
        )
        robot.send_action(MoveCommand(0.2))
        start = robot.get_observation()
        wait_for(
            robot,
            lambda o: (
                abs(math.hypot(o.x_m - start.x_m, o.y_m - start.y_m) - 0.2) < 0.01
                and abs(o.v_mps) < 1e-3
            ),
            heartbeat=True,
        )
        sent = robot.send_action(WheelsCommand(0.1, 0.3))
        wait_for(
            robot,
            lambda o, s=sent: (
                abs(o.left_mps - s.left_mps) < 0.01 and abs(o.right_mps - s.right_mps) < 0.01
            ),
            heartbeat=True,
        )
        robot.send_action(StopCommand())


def test_paddle_gripper_mode_uses_the_gripper_command():
    sim = replace(FAST_SIM, paddle_travel_secs=0.3)
    with SimRobot(fast_config(robot_type="sim", gripper="paddle", sim=sim)) as robot:
        assert robot.send_action(GripperCommand(0.1)) == GripperCommand(0.0)
        wait_for(robot, lambda o: o.gripper_state == "closed" and o.gripper_open_fraction == 0.0)
        assert robot.send_action(GripperCommand(0.9)) == GripperCommand(1.0)
        wait_for(robot, lambda o: o.gripper_state == "open")
        assert [c.value for c in logged(robot) if c.cmd == Cmd.GRIPPER] == [2, 1]


def test_arm_gripper_mode_moves_the_fingers():
    with SimRobot(fast_config(robot_type="sim", arm_speed_ms=3)) as robot:
        wait_for(robot, lambda o: o.arm_ready)
        sent = robot.send_action(GripperCommand(0.0))
        assert sent == GripperCommand(0.0)
        wait_for(robot, lambda o: o.gripper_state == "closed" and o.gripper_open_fraction == 0.0)


def test_arm_modes_park_power_home_and_init():
    with SimRobot(fast_config(robot_type="sim")) as robot:
        start = wait_for(robot, lambda o: o.arm_ready)
        home = list(start.arm_ticks)
        # Small moves away from home keep the (slow, safe-speed) homing short.
        nudged = (start.joints_rad[0] + 0.2, *start.joints_rad[1:])
        robot.send_action(ArmCommand(nudged))
        wait_for(robot, lambda o: o.arm_ticks[0] != home[0] and not any(o.joints_moving))
        robot.send_action(ArmModeCommand("park"))
        wait_for(robot, lambda o: not o.arm_power and list(o.arm_ticks) == home)
        robot.send_action(ArmModeCommand("power_on"))
        wait_for(robot, lambda o: o.arm_ready)
        robot.send_action(ArmCommand(nudged))
        wait_for(robot, lambda o: o.arm_ticks[0] != home[0] and not any(o.joints_moving))
        robot.send_action(ArmModeCommand("home"))
        wait_for(robot, lambda o: list(o.arm_ticks) == home)
        robot.send_action(ArmModeCommand("init"))
        wait_for(robot, lambda o: o.arm_ready and o.arm_connected)
        cmds = [c.cmd for c in logged(robot)]
        assert {Cmd.ARM_PARK, Cmd.ARM_HOME, Cmd.ARM_INIT} <= set(cmds)
        with pytest.raises(ValueError, match="arm mode"):
            robot.send_action(ArmModeCommand("limp"))  # type: ignore[arg-type]
