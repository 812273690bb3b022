"""Ticks <-> radians with the ARMINFO calibration, and SIP odometry across the 15-bit wrap."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.config import RobotParams
from services.robot.protocol.armpac import JointInfo
from services.robot.protocol.packets import Sip
from services.robot.protocol.units import (
    JointCalibration,
    Odometry,
    aria_degrees,
    diff15,
    gripper_open_fraction,
    gripper_ticks,
    signed15,
    sip_velocities,
)

JOINT = JointInfo(speed=30, home=60, min=30, center=127, max=225, ticks_per_90=104)


def test_player_convention_signs():
    # docs/arcos.md §6.2: theta1 = +(t - c) k, theta2..5 = -(t - c) k.
    up = JointCalibration(JOINT, sign=1)
    down = JointCalibration(JOINT, sign=-1)
    assert math.isclose(up.ticks_to_rad(127 + 104), math.pi / 2)
    assert math.isclose(down.ticks_to_rad(127 + 104), -math.pi / 2)


def test_aria_degrees_flip_joints_1_to_3():
    assert aria_degrees(127 + 52, JOINT, 1) == -45
    assert aria_degrees(127 + 52, JOINT, 4) == 45


@settings(max_examples=200)
@given(ticks=st.integers(30, 225), sign=st.sampled_from([1, -1]), offset=st.floats(-0.3, 0.3))
def test_ticks_round_trip_exactly(ticks, sign, offset):
    cal = JointCalibration(JOINT, sign, offset)
    assert cal.rad_to_ticks(cal.ticks_to_rad(ticks)) == ticks


@settings(max_examples=200)
@given(angle=st.floats(-4.0, 4.0), sign=st.sampled_from([1, -1]))
def test_any_angle_maps_inside_the_tick_limits(angle, sign):
    cal = JointCalibration(JOINT, sign)
    t = cal.rad_to_ticks(angle)
    assert JOINT.min <= t <= JOINT.max
    lo, hi = cal.limits_rad()
    if lo <= angle <= hi:
        assert abs(cal.ticks_to_rad(t) - angle) <= cal.rad_per_tick / 2 + 1e-12


def test_gripper_fraction_spans_min_to_max():
    g = JointInfo(20, 220, 40, 127, 220, 127)
    assert gripper_open_fraction(40, g) == 0.0 and gripper_open_fraction(220, g) == 1.0
    assert gripper_ticks(2.0, g) == 220 and gripper_ticks(-1.0, g) == 40
    assert gripper_ticks(0.5, g) == 130


def test_15_bit_helpers():
    assert signed15(32700) == -68  # the SIP vector's y
    assert diff15(5, 0x7FFB) == 10
    assert diff15(0x7FFB, 5) == -10


def _sip(x: int, y: int, th: int = 0, left: int = 0, right: int = 0, rot: int | None = None) -> Sip:
    return Sip(0x32, x, y, th, left, right, 120, 0, th, 1, 0, (), 0, 0, 0, 0, 0, rot_vel_raw=rot)


def test_odometry_is_continuous_across_the_roll_over():
    p = RobotParams()
    odo = Odometry(p)
    xs = []
    for raw in (0x7FF0, 0x7FFF, 0x000A, 0x0020):
        xs.append(odo.update(_sip(raw, 0))[0])
    steps = [round((b - a) * 1000 / p.dist_conv_mm) for a, b in zip(xs, xs[1:], strict=False)]
    assert steps == [15, 11, 22]
    assert math.isclose(xs[0], signed15(0x7FF0) * p.dist_conv_mm / 1000)


def test_heading_is_wrapped_and_converted():
    odo = Odometry(RobotParams())
    assert math.isclose(odo.update(_sip(0, 0, th=1024))[2], math.pi / 2)
    assert math.isclose(odo.update(_sip(0, 0, th=-2048))[2], -math.pi)


def test_velocities_prefer_rotvel_and_fall_back_to_wheel_difference():
    p = RobotParams()
    v, w, left, right = sip_velocities(_sip(0, 0, left=100, right=300), p)
    assert (v, left, right) == (0.2, 0.1, 0.3)
    assert math.isclose(w, 100 * p.diff_conv)
    assert math.isclose(sip_velocities(_sip(0, 0, rot=-900), p)[1], math.radians(-90))
