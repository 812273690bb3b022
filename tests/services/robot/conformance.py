"""One conformance checker for every `Robot` implementation (cf. Gymnasium's check_env).

Each check takes a `Harness`: a connected-or-not robot, ways to cut its link, and the simulator
at the far end (whose log and pose are the truth the checks compare with). The checks wait with
bounded loops on observations; none asserts a duration.
"""

from __future__ import annotations

import json
import logging
import math
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import pytest

from services.robot.config import SimConfig
from services.robot.driver.sender import DeviceUnavailableError
from services.robot.interface import (
    ArmCommand,
    BaseCommand,
    DeviceNotConnectedError,
    GripperCommand,
    Robot,
    RobotObservation,
    StopCommand,
)
from services.robot.odometry_check import TOLERANCE_M, DriveResult, drive_straight
from services.robot.protocol.arcos import Cmd
from services.robot.sim.controller import SimPioneer

GRIPPER_STATES = {"open", "closed", "moving", "unknown"}
# Arm commands the driver sends only to a robot whose ARMINFO described an arm.
ARM_BRING_UP = {Cmd.ARM_POWER, Cmd.ARM_SPEED, Cmd.ARM_AUTOPARK, Cmd.ARM_GRIPPARK, Cmd.ARM_POS}


@dataclass
class Harness:
    """A robot under test, its speed limits, its link's faults and the simulator behind it.

    `drop_link` cuts the link once; `unplug` keeps every reconnect failing until `replug`;
    `swap` plugs another simulated robot into the same port (None where it cannot).
    `sim()` is the simulator now at the far end, guarded by `sim_lock()`.
    """

    robot: Robot
    drop_link: Callable[[], None]
    max_speed_mps: float
    max_omega_radps: float
    sim: Callable[[], SimPioneer]
    sim_lock: Callable[[], threading.RLock]
    unplug: Callable[[], None]
    replug: Callable[[], None]
    swap: Callable[[SimConfig], None] | None = None


def wait_for(
    robot: Robot,
    pred: Callable[[RobotObservation], bool],
    *,
    timeout_secs: float = 5.0,
    heartbeat: bool = False,
) -> RobotObservation:
    """Poll observations until `pred` holds; fail with the last one after the bound."""
    end = time.monotonic() + timeout_secs
    obs = robot.get_observation()
    while not pred(obs):
        if time.monotonic() > end:
            pytest.fail(f"condition not reached within {timeout_secs} s; last observation {obs}")
        if heartbeat and robot.is_connected:
            robot.heartbeat()
        time.sleep(0.01)
        obs = robot.get_observation()
    return obs


def check_connect_disconnect(h: Harness) -> None:
    r = h.robot
    assert not r.is_connected
    with pytest.raises(DeviceNotConnectedError, match=r"connect\(\)"):
        r.send_action(StopCommand())
    r.connect()
    r.connect()
    assert r.is_connected
    r.disconnect()
    r.disconnect()
    assert not r.is_connected and not r.get_observation().connected
    r.connect()
    assert r.is_connected
    r.disconnect()


def check_observation(h: Harness) -> None:
    r = h.robot
    r.connect()
    obs = wait_for(r, lambda o: o.t_state is not None and o.arm_ready)
    assert obs.connected and obs.motors_enabled and obs.arm_connected and obs.arm_power
    assert abs(obs.t - time.time()) < 60 and obs.t_state is not None and obs.t_state <= obs.t
    assert len(obs.joints_rad) == 5 and len(obs.joints_moving) == 5 and len(obs.arm_ticks) == 6
    for q, (lo, hi) in zip(obs.joints_rad, r.joint_limits_rad(), strict=True):
        assert math.isfinite(q) and lo - 0.05 <= q <= hi + 0.05
    assert 10.0 <= obs.battery_v <= 16.0
    assert -math.pi <= obs.theta_rad < math.pi
    assert 0.0 <= obs.gripper_open_fraction <= 1.0 and obs.gripper_state in GRIPPER_STATES
    assert all(s is None or 0.0 <= s <= 10.0 for s in obs.sonar_m)
    assert obs.robot_name and obs.robot_subclass
    json.dumps(obs.to_dict())
    # Units: a commanded 0.2 m/s and 0.5 rad/s show up as such (not mm/s, not deg/s).
    r.send_action(BaseCommand(0.2, 0.5))
    moving = wait_for(
        r, lambda o: abs(o.v_mps - 0.2) < 0.02 and abs(o.omega_radps - 0.5) < 0.05, heartbeat=True
    )
    assert abs(moving.left_mps + moving.right_mps - 0.4) < 0.05
    r.send_action(StopCommand())
    wait_for(r, lambda o: abs(o.v_mps) < 1e-3 and abs(o.omega_radps) < 1e-3)
    # Joints: the observation reports, in radians, the angles send_action said it sent.
    sent = r.send_action(ArmCommand((0.2, 0.3, -0.2, 0.1, 0.3)))
    assert isinstance(sent, ArmCommand)
    done = wait_for(r, lambda o: not any(o.joints_moving) and o.joints_rad == sent.joints_rad)
    assert all(
        abs(a - b) < 0.02 for a, b in zip(done.joints_rad, (0.2, 0.3, -0.2, 0.1, 0.3), strict=True)
    )
    r.disconnect()


def check_clamping(h: Harness) -> None:
    r = h.robot
    r.connect()
    wait_for(r, lambda o: o.arm_ready)
    limits = r.joint_limits_rad()
    sent = r.send_action(ArmCommand((10.0, -10.0, 10.0, -10.0, 10.0)))
    assert isinstance(sent, ArmCommand)
    for q, (lo, hi), want in zip(sent.joints_rad, limits, (1, 0, 1, 0, 1), strict=True):
        assert lo <= q <= hi
        assert abs(q - (hi if want else lo)) < 0.03
    base = r.send_action(BaseCommand(10.0, -10.0))
    assert isinstance(base, BaseCommand)
    assert 0 < base.v_mps <= h.max_speed_mps and abs(base.v_mps - h.max_speed_mps) < 1e-3
    assert -h.max_omega_radps <= base.omega_radps < 0
    fast = wait_for(r, lambda o: o.v_mps > 0.1, heartbeat=True)
    assert fast.v_mps <= h.max_speed_mps + 1e-3
    grip = r.send_action(GripperCommand(7.0))
    assert isinstance(grip, GripperCommand) and grip.open_fraction == 1.0
    with pytest.raises(ValueError):
        r.send_action(ArmCommand((math.nan,) * 5))
    with pytest.raises(ValueError):
        r.send_action(ArmCommand((0.0, 0.0)))
    r.send_action(StopCommand())
    r.disconnect()


def check_watchdog(h: Harness) -> None:
    r = h.robot
    r.connect()
    r.send_action(BaseCommand(0.2, 0.0))
    trips = r.get_observation().base_watchdog_trips
    # With heartbeats the base keeps moving for over twice the watchdog time (fast_config: 1 s).
    end = time.monotonic() + 2.2
    while time.monotonic() < end:
        r.heartbeat()
        time.sleep(0.05)
    obs = r.get_observation()
    assert obs.base_watchdog_trips == trips and obs.v_mps > 0.1
    # Without them it stops by itself.
    wait_for(r, lambda o: o.base_watchdog_trips == trips + 1)
    wait_for(r, lambda o: abs(o.v_mps) < 1e-3)
    r.disconnect()


def check_reconnect(h: Harness) -> None:
    r = h.robot
    r.connect()
    r.send_action(BaseCommand(0.1, 0.0))
    wait_for(r, lambda o: o.v_mps > 0.05, heartbeat=True)
    h.drop_link()
    wait_for(r, lambda o: not o.connected, heartbeat=True)
    with pytest.raises(DeviceNotConnectedError, match="reconnect"):
        r.send_action(BaseCommand(0.1, 0.0))
    back = wait_for(r, lambda o: o.connected and o.t_state is not None, timeout_secs=10.0)
    assert back.reconnects >= 1
    # After a drop the base is not driven again until someone asks.
    wait_for(r, lambda o: abs(o.v_mps) < 1e-3 and o.t_state is not None and o.t_state > back.t)
    assert isinstance(r.send_action(BaseCommand(0.0, 0.1)), BaseCommand)
    r.disconnect()


def drive(h: Harness, *, drive_secs: float = 2.0) -> DriveResult:
    """0.2 m/s for 2 s of the robot's clock: the reported distance is what the robot drove."""
    result = drive_straight(h.robot, h.sim, h.sim_lock(), drive_secs=drive_secs)
    with h.sim_lock():
        model = h.sim().cfg.model
    assert result.model == model
    assert abs(result.reported_m - result.expected_m) <= TOLERANCE_M, result
    assert abs(result.reported_m - result.true_m) <= TOLERANCE_M / 2, result
    return result


def check_odometry(h: Harness) -> None:
    h.robot.connect()
    drive(h)
    h.robot.disconnect()


class _Messages(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.lines: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(record.getMessage())


def _failed_attempts(robot: Robot) -> int:
    status = getattr(robot, "link_status", lambda: "")()
    found = re.search(r"failed attempts so far: (\d+)", status)
    return int(found.group(1)) if found else 0


def check_failed_reconnects_are_logged(h: Harness) -> None:
    r = h.robot
    logger, seen = logging.getLogger("services.robot.driver.arcos_robot"), _Messages()
    level = logger.level
    logger.addHandler(seen)
    logger.setLevel(logging.INFO)
    try:
        r.connect()
        h.unplug()
        wait_for(r, lambda _o: _failed_attempts(r) >= 3, timeout_secs=10.0)
        failed = [line for line in seen.lines if "reconnect attempt" in line]
        # The first failure is said at once, with its reason and the wait before the next;
        # the next ones fall inside reconnect_log_interval_secs and are held back.
        assert len(failed) == 1, seen.lines
        assert re.search(r"attempt 1 to .+ failed: .+; next attempt in \d+\.\d+ s", failed[0])
        h.replug()
        # The link is up (connected) a moment before the success is logged: wait for the line.
        wait_for(
            r,
            lambda o: o.connected and any("reconnected after" in x for x in seen.lines),
            timeout_secs=10.0,
        )
        after = [re.search(r"reconnected after (\d+) failed", line) for line in seen.lines]
        assert [int(m.group(1)) >= 3 for m in after if m] == [True], seen.lines
    finally:
        logger.removeHandler(seen)
        logger.setLevel(level)
        r.disconnect()


def _commands(sim: SimPioneer, lock: threading.RLock) -> set[int]:
    with lock:
        return {c.cmd for _, c in sim.log}


def _is_bare_p2de(h: Harness, o: RobotObservation, *, has_gripper: bool | None = False) -> bool:
    """Connected to a p2de without an arm, and nothing else is said (has_gripper None: the
    robot sent no CONFIGpac, so nothing says whether it has a gripper)."""
    return (
        o.connected
        and (o.robot_model, o.model_source, o.robot_subclass) == ("p2de", "robot", "p2de")
        and (o.has_arm, o.has_gripper) == (False, has_gripper)
        and not (o.arm_connected or o.arm_power)
        and o.joints_rad == (0.0,) * 5
        and o.arm_ticks == (0,) * 6
        and o.gripper_state == "unknown"
        and h.robot.joint_limits_rad() == ((-math.pi / 2, math.pi / 2),) * 5
    )


def _refuses_arm(r: Robot) -> None:
    with pytest.raises(DeviceUnavailableError, match="ARMINFO"):
        r.send_action(ArmCommand((0.1, 0.2, -0.2, 0.0, 0.1)))


def _refuses_gripper(r: Robot) -> None:
    with pytest.raises(DeviceUnavailableError, match="CONFIGpac"):
        r.send_action(GripperCommand(0.0))


def _held_move_is_not_answered_as_sent(h: Harness, bare: SimConfig) -> None:
    """An arm move held while the servos settle, then the robot is swapped: it is not sent."""
    r, outcome, calling = h.robot, [], threading.Event()
    full = h.sim()

    def move() -> None:
        calling.set()
        try:
            outcome.append(r.send_action(ArmCommand((0.3, 0.2, -0.2, 0.0, 0.1))))
        except DeviceNotConnectedError as exc:
            outcome.append(exc)

    thread = threading.Thread(target=move)
    thread.start()
    calling.wait(5.0)
    assert h.swap is not None
    h.swap(bare)
    thread.join(10.0)
    assert len(outcome) == 1 and isinstance(outcome[0], DeviceNotConnectedError), outcome
    assert "was not sent" in str(outcome[0])
    assert Cmd.ARM_POS not in _commands(full, h.sim_lock())


def _swapped(h: Harness, cfg: SimConfig) -> RobotObservation:
    """Swap the robot at the far end; the first observation connected to the new one."""
    assert h.swap is not None
    before = h.robot.get_observation().reconnects
    h.swap(cfg)
    return wait_for(h.robot, lambda o: o.connected and o.reconnects > before, timeout_secs=10.0)


def check_reconnect_to_another_robot(h: Harness) -> None:
    """A p2de without arm and gripper, then a p2dx with both, on one port (paddle gripper).

    The arm-less robots answer no arm command, so stale ARMINFO would show; the last p2de
    answers no CONFIG either, so a stale CONFIGpac would.
    """
    r = h.robot
    with h.sim_lock():
        bare = h.sim().cfg
    full = replace(bare, model="p2dx", has_arm=True, has_gripper=True)
    r.connect()
    wait_for(r, lambda o: _is_bare_p2de(h, o))
    _refuses_arm(r)
    _refuses_gripper(r)
    drive(h)
    assert not ARM_BRING_UP & _commands(h.sim(), h.sim_lock())
    o = _swapped(h, full)
    assert (o.robot_model, o.robot_subclass, o.has_arm, o.has_gripper) == (
        "p2dx",
        "p2dx",
        True,
        True,
    )
    wait_for(r, lambda o: o.arm_ready and o.arm_connected)
    sent = r.send_action(ArmCommand((0.2, 0.3, -0.2, 0.1, 0.3)))
    assert isinstance(sent, ArmCommand)
    wait_for(r, lambda o: o.joints_rad == sent.joints_rad and not any(o.joints_moving))
    assert r.send_action(GripperCommand(0.0)) == GripperCommand(0.0)
    wait_for(r, lambda o: o.gripper_state == "closed")
    # Shorter than the p2de's drive (a p2dx's factors are the defaults the other checks use).
    drive(h, drive_secs=0.5)
    # A fresh p2dx: its start-up is under way when the move comes, and it is gone before that
    # ends; the p2de that follows shows nothing of either p2dx.
    assert _swapped(h, full).robot_model == "p2dx"
    _held_move_is_not_answered_as_sent(h, replace(bare, answers_config=False))
    wait_for(r, lambda o: _is_bare_p2de(h, o, has_gripper=None), timeout_secs=10.0)
    _refuses_arm(r)
    assert not ARM_BRING_UP & _commands(h.sim(), h.sim_lock())
    r.disconnect()


CHECKS = {
    "connect_disconnect": check_connect_disconnect,
    "observation": check_observation,
    "clamping": check_clamping,
    "watchdog": check_watchdog,
    "reconnect": check_reconnect,
}


def check_robot(h: Harness) -> None:
    """Run every check in order on one harness."""
    for check in CHECKS.values():
        check(h)
