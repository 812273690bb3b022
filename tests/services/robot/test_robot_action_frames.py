"""No command outside the joint or speed limits ever reaches the wire."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from services.robot.config import INVENTED_ARM_JOINTS, PioneerConfig
from services.robot.driver import action_frames as c
from services.robot.interface import (
    ArmCommand,
    BaseCommand,
    GripperCommand,
    HeadingCommand,
    MoveCommand,
    StopCommand,
    WheelsCommand,
)
from services.robot.protocol.arcos import Cmd, decode_command, signed_byte, split_two_byte, unframe
from services.robot.protocol.models import MODELS
from services.robot.protocol.units import JointCalibration, wheel_base_mm

CFG = PioneerConfig()
CALS = tuple(JointCalibration(INVENTED_ARM_JOINTS[i], CFG.joint_signs[i]) for i in range(5))
LIMITS = c.effective_joint_limits(CFG, CALS)
ANY = st.floats(-1e6, 1e6, allow_nan=False)


def wire_value(frame: bytes) -> tuple[int, int | None]:
    d = decode_command(unframe(frame))
    return d.cmd, d.value


@settings(max_examples=200)
@given(q=st.tuples(ANY, ANY, ANY, ANY, ANY))
def test_arm_ticks_and_returned_angles_stay_inside_the_limits(q):
    sent, ticks = c.clamp_arm(ArmCommand(q), CALS, LIMITS)
    for i, (t, a) in enumerate(zip(ticks, sent.joints_rad, strict=True)):
        lo, hi = LIMITS[i]
        assert INVENTED_ARM_JOINTS[i].min <= t <= INVENTED_ARM_JOINTS[i].max
        assert lo - 1e-12 <= a <= hi + 1e-12
        assert math.isclose(CALS[i].ticks_to_rad(t), a)
        joint, pos = split_two_byte(wire_value(c.arm_pos(i + 1, t).frame)[1] or 0)
        assert (joint, pos) == (i + 1, t)


def test_config_limits_narrow_the_tick_limits():
    assert all(-math.pi / 2 <= lo < hi <= math.pi / 2 for lo, hi in LIMITS)
    sent, _ = c.clamp_arm(ArmCommand((9.0, -9.0, 9.0, -9.0, 9.0)), CALS, LIMITS)
    for a, (lo, hi) in zip(sent.joints_rad, LIMITS, strict=True):
        assert min(abs(a - lo), abs(a - hi)) <= max(cal.rad_per_tick for cal in CALS)


@pytest.mark.parametrize("bad", [(math.nan,) * 5, (0.0, math.inf, 0.0, 0.0, 0.0), (0.0,) * 4])
def test_non_finite_or_short_arm_commands_are_refused(bad):
    with pytest.raises(ValueError):
        c.clamp_arm(ArmCommand(bad), CALS, LIMITS)


@settings(max_examples=200)
@given(v=ANY, w=ANY)
def test_base_velocity_on_the_wire_is_within_limits(v, w):
    sent, frames = c.base_velocity(BaseCommand(v, w), CFG)
    (vel_cmd, vel), (rvel_cmd, rvel) = (wire_value(f.frame) for f in frames)
    assert (vel_cmd, rvel_cmd) == (Cmd.VEL, Cmd.RVEL)
    assert abs(vel or 0) <= CFG.max_speed_mps * 1000
    assert abs(rvel or 0) <= math.degrees(CFG.max_omega_radps)
    assert math.isclose(sent.v_mps, (vel or 0) / 1000)
    assert math.isclose(sent.omega_radps, math.radians(rvel or 0), abs_tol=1e-12)


@settings(max_examples=200)
@given(left=ANY, right=ANY, model=st.sampled_from(sorted(MODELS)))
def test_wheel_speeds_on_the_wire_are_within_speed_and_turn_limits(left, right, model):
    params = MODELS[model]
    sent, (out,) = c.wheels(WheelsCommand(left, right), CFG, params)
    high, low = split_two_byte(wire_value(out.frame)[1] or 0)
    div = params.vel2_divisor_mmps
    lw, rw = signed_byte(high) * div, signed_byte(low) * div
    assert abs(lw) <= CFG.max_speed_mps * 1000 and abs(rw) <= CFG.max_speed_mps * 1000
    assert abs(rw - lw) / wheel_base_mm(params) <= CFG.max_omega_radps + 1e-9
    assert (sent.left_mps, sent.right_mps) == (lw / 1000, rw / 1000)


def test_heading_move_and_gripper_clamps():
    sent, (out,) = c.heading(HeadingCommand(math.radians(270)))
    assert wire_value(out.frame) == (Cmd.HEAD, -90) and math.isclose(sent.theta_rad, -math.pi / 2)
    sent, (out,) = c.heading(HeadingCommand(10.0, relative=True))
    assert wire_value(out.frame) == (Cmd.DHEAD, 180)
    sent_m, (out,) = c.move(MoveCommand(-99.0))
    assert wire_value(out.frame) == (Cmd.MOVE, -5000) and sent_m.distance_m == -5.0
    g, ticks = c.gripper_fingers(GripperCommand(3.0), INVENTED_ARM_JOINTS[5])
    assert g.open_fraction == 1.0 and ticks == INVENTED_ARM_JOINTS[5].max
    g, (out,) = c.gripper_paddles(GripperCommand(0.2))
    assert g.open_fraction == 0.0 and wire_value(out.frame) == (Cmd.GRIPPER, 2)


def test_stop_is_urgent_and_stops_the_arm_too():
    frames = c.stop(StopCommand(emergency=True))
    assert [wire_value(f.frame) for f in frames] == [(Cmd.E_STOP, None), (Cmd.ARM_STOP, 255)]
    assert all(f.urgent for f in frames)
    assert [wire_value(f.frame) for f in c.stop(StopCommand(arm=False))] == [(Cmd.STOP, None)]
