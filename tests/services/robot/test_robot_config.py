"""Configuration defaults are the safe choice and bad values are refused with a reason."""

from __future__ import annotations

import pytest

from services.robot.config import (
    JointLimit,
    PioneerConfig,
    RobotServiceConfig,
    SimConfig,
    SimFaults,
    WorldConfig,
)


def test_defaults_are_safe():
    cfg = RobotServiceConfig()
    assert cfg.state_rate_hz >= 10
    robot = cfg.robot
    assert robot.stop_on_disconnect and robot.watchdog_timeout_secs == 0.5
    assert robot.baud == 9600 and robot.port_url == "sim" and robot.pulse_interval_secs < 2.0
    assert SimConfig().watchdog_secs == 2.0 and SimConfig().sip_cycle_secs == 0.1


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: PioneerConfig(port_url=""), "port_url"),
        (lambda: PioneerConfig(watchdog_timeout_secs=0), "watchdog_timeout_secs"),
        (lambda: PioneerConfig(joint_signs=(1, 1, 1, 1, 2)), "joint_signs"),
        (lambda: PioneerConfig(arm_speed_ms=0), "arm_speed_ms"),
        (lambda: PioneerConfig(robot_type="robot"), "robot_type"),  # type: ignore[arg-type]
        (lambda: PioneerConfig(reconnect_backoff_max_secs=0.01), "backoff"),
        (lambda: JointLimit(1.0, -1.0), "lower"),
        (lambda: SimConfig(physics_step_secs=0.5), "physics_step_secs"),
        (lambda: SimConfig(arm_joints=()), "arm_joints"),
        (lambda: SimFaults(corrupt_every_n=-1), "corrupt_every_n"),
        (lambda: WorldConfig(camera_fov_rad=4.0), "camera_fov_rad"),
        (lambda: RobotServiceConfig(state_rate_hz=2.0), "state_rate_hz"),
    ],
)
def test_bad_values_are_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()
