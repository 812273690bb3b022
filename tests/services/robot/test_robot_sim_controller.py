"""The simulator core against docs/arcos.md §8, on a simulated clock."""

from __future__ import annotations

import math

from services.robot.config import INVENTED_ARM_JOINTS, SimConfig
from services.robot.protocol.arcos import Cmd, frame, pack_two_byte
from services.robot.protocol.armpac import ArmInfo
from services.robot.protocol.configpac import ConfigPacket
from services.robot.protocol.packets import GripperPacket, ResetNotice, Sip, SyncReply
from tests.services.robot.simclock import Script


def test_sync_answers_then_sips_every_cycle_after_open():
    s = Script()
    assert s.send(0) == [SyncReply(0)]
    assert s.send(1) == [SyncReply(1)]
    assert s.send(2) == [SyncReply(2, "imitate-sim", "Pioneer", "p2dx")]
    s.run(1.0, pulse=False)  # a PULSE here would be a SYNC0 and restart the handshake
    assert s.sips() == []
    s.send(Cmd.OPEN, 1)  # ARIA's form with an int argument
    s.run(1.0)
    times = [t for t, p in s.packets if isinstance(p, Sip)]
    assert len(times) == 10
    assert all(
        math.isclose(b - a, 0.1, abs_tol=1e-6) for a, b in zip(times, times[1:], strict=False)
    )


def test_out_of_step_sync_starts_over():
    s = Script()
    s.send(0)
    assert s.send(2) == []
    assert s.send(0) == [SyncReply(0)]


def test_motors_disabled_until_enable():
    s = Script()
    s.open(enable=False)
    s.send(Cmd.VEL, 300)
    s.run(1.0)
    assert s.sim.base.v == 0 and not s.sips()[-1].motors_enabled
    s.send(Cmd.ENABLE, 1)
    s.send(Cmd.VEL, 300)
    s.run(1.0)
    assert s.sim.base.v > 0 and s.sips()[-1].motors_enabled and s.sips()[-1].moving


def test_acceleration_limit_applies():
    s = Script()
    s.open()
    s.send(Cmd.SETA, 200)
    s.send(Cmd.VEL, 400)
    s.run(0.5)
    assert 90 <= s.sim.base.v <= 100 + 1e-6  # 200 mm/s² for 0.5 s
    s.run(2.0)
    assert s.sim.base.v == 400


def test_setv_caps_the_speed_and_e_stop_ignores_deceleration():
    s = Script()
    s.open()
    s.send(Cmd.SETV, 250)
    s.send(Cmd.VEL, 1000)
    s.run(3.0)
    assert s.sim.base.v == 250
    s.send(Cmd.E_STOP)
    s.run(0.01)
    assert s.sim.base.v == 0


def test_watchdog_at_the_default_two_seconds_stops_and_resumes():
    s = Script()
    assert s.sim.cfg.watchdog_secs == 2.0
    s.open()
    s.send(Cmd.VEL, 200)
    s.run(1.9, pulse=False)
    assert s.sim.base.v == 200
    s.run(1.5, pulse=False)  # 3.4 s without a packet
    assert s.sim.watchdog_tripped and s.sim.base.v == 0
    s.send(Cmd.PULSE)  # any packet: resume to the kept setpoint
    s.run(1.5, pulse=False)
    assert s.sim.base.v == 200


def test_heading_and_relative_heading_converge():
    s = Script()
    s.open()
    s.send(Cmd.HEAD, 90)
    s.run(4.0)
    assert abs(s.sim.base.th_rad - math.pi / 2) < math.radians(1)
    s.send(Cmd.DHEAD, -45)
    s.run(4.0)
    assert abs(s.sim.base.th_rad - math.pi / 4) < math.radians(1)


def test_move_drives_the_distance_and_vel2_splits_the_wheels():
    s = Script()
    s.open()
    s.send(Cmd.MOVE, 500)
    s.run(6.0)
    assert abs(s.sim.base.x_mm - 500) < 5
    s.send(Cmd.VEL2, pack_two_byte(5, 10))  # left 100 mm/s, right 200 mm/s
    s.run(3.0)
    left, right = s.sim.base.wheel_speeds_mmps()
    assert abs(left - 100) < 1 and abs(right - 200) < 1


def test_sip_reports_position_in_dist_conv_units_wrapped_to_15_bits():
    s = Script()
    s.open()
    s.sim.base.x_mm = 30000.0  # 35714 units: past the 15-bit roll-over
    sip = s.sim.sip()
    assert sip.x_raw == round(30000 / 0.84) & 0x7FFF


def test_arm_follows_the_power_rules():
    s = Script(SimConfig(arm_power_settle_secs=2.0))
    s.open()
    s.send(Cmd.ARM_STATUS, 2)
    s.pos(1, 200)
    s.run(0.5)
    assert s.sim.arm.target[0] == INVENTED_ARM_JOINTS[0].home  # ignored: power off
    s.send(Cmd.ARM_POWER, 1)
    s.pos(1, 200)
    s.run(0.5)
    assert s.sim.arm.target[0] == INVENTED_ARM_JOINTS[0].home  # refused while settling
    s.run(2.0)
    assert s.last_arm().power and s.last_arm().connected


def test_joint_steps_one_tick_per_speed_delay_within_limits():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_STATUS, 2)
    s.send(Cmd.ARM_POWER, 1)
    s.send(Cmd.ARM_SPEED, pack_two_byte(1, 20))
    start = s.sim.arm.ticks[0]
    s.pos(1, 255)  # beyond max: clamped
    assert s.sim.arm.target[0] == INVENTED_ARM_JOINTS[0].max
    s.run(1.0)
    assert s.sim.arm.ticks[0] - start == 50  # 1000 ms / 20 ms
    assert s.last_arm().joint_moving(1)
    s.run(5.0)
    assert s.sim.arm.ticks[0] == INVENTED_ARM_JOINTS[0].max and not s.last_arm().joint_moving(1)


def test_home_is_ignored_with_power_off_and_park_switches_power_off():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_POWER, 1)
    s.pos(4, 200)
    s.run(5.0)
    s.send(Cmd.ARM_PARK)
    s.run(5.0)
    assert s.sim.arm.ticks[3] == INVENTED_ARM_JOINTS[3].home and not s.sim.arm.power
    s.pos(4, 200)
    s.send(Cmd.ARM_HOME, 255)
    s.run(1.0)
    assert s.sim.arm.target[3] == INVENTED_ARM_JOINTS[3].home


def test_close_parks_the_arm_and_returns_to_the_wait_state():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_POWER, 1)
    s.pos(2, 150)
    s.run(3.0)
    s.send(Cmd.CLOSE, 1)
    n = len(s.sips())
    s.run(5.0)
    assert len(s.sips()) == n and not s.sim.arm.power
    assert s.sim.arm.ticks[1] == INVENTED_ARM_JOINTS[1].home
    assert s.send(0) == [SyncReply(0)]


def test_autopark_and_grippark_timers():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_POWER, 1)
    s.send(Cmd.ARM_GRIPPARK, 3)
    s.pos(6, INVENTED_ARM_JOINTS[5].min)
    s.send(Cmd.ARM_AUTOPARK, 10)
    s.run(2.0)
    assert s.sim.arm.ticks[5] < INVENTED_ARM_JOINTS[5].home
    s.run(6.0)  # closed for more than 3 s: the fingers open to home
    assert s.sim.arm.target[5] == INVENTED_ARM_JOINTS[5].home
    s.run(10.0)  # idle for more than 10 s: parked
    assert not s.sim.arm.power


def test_init_ignores_arm_commands_for_a_while():
    s = Script(SimConfig(arm_power_settle_secs=0.0))
    s.open()
    s.send(Cmd.ARM_INIT)
    s.send(Cmd.ARM_POWER, 1)
    s.send(Cmd.ARM_INFO)
    s.run(0.2)
    assert not s.sim.arm.power
    assert any(isinstance(p, ArmInfo) for _, p in s.packets)
    s.run(1.0)
    s.send(Cmd.ARM_POWER, 1)
    assert s.sim.arm.power


def test_paddle_gripper_state_bits():
    s = Script(SimConfig(paddle_travel_secs=1.0))
    s.open()
    s.run(0.2)
    assert s.sips()[-1].grip_state == 0x01 | 0x20  # paddles open, lift down
    s.send(Cmd.GRIPREQUEST, 2)
    s.send(Cmd.GRIPPER, 2)
    s.run(0.5)
    assert s.sips()[-1].grip_state & 0x04  # moving
    s.run(1.0)
    state = s.sips()[-1].grip_state
    assert state & 0x02 and not state & 0x01 and not state & 0x04  # closed
    s.send(Cmd.GRIPPER, 4)
    s.run(2.5)
    assert s.sips()[-1].grip_state & 0x10  # lift up
    grippers = [p for _, p in s.packets if isinstance(p, GripperPacket)]
    assert grippers and grippers[-1].grip_state == s.sips()[-1].grip_state


def test_unknown_commands_are_ignored():
    s = Script()
    s.open()
    s.send(Cmd.VEL, 100)
    s.run(1.0)
    before = (s.sim.base.v, s.sim.motors_enabled, s.sim.arm.ticks[:])
    for cmd in (62, 99, 200, Cmd.SAY, Cmd.HOSTBAUD):
        s.send(cmd, 1)
    s.run(0.3)
    assert (s.sim.base.v, s.sim.motors_enabled, s.sim.arm.ticks) == before


def test_syncs_while_open_get_sips_not_echoes_and_config_is_answered():
    s = Script()
    s.open()
    assert s.send(0) == []
    s.send(Cmd.CONFIG)
    s.run(0.2)
    configs = [p for _, p in s.packets if isinstance(p, ConfigPacket)]
    assert configs and configs[0].watchdog_ms == 2000 and configs[0].sip_cycle_ms == 100


def test_reset_sends_0xff_and_forgets_the_session():
    s = Script()
    s.open()
    s.run(0.5)
    assert s.sim.reset(s.t) == ResetNotice(extended=False).encode()
    n = len(s.sips())
    s.run(1.0)
    assert len(s.sips()) == n and not s.sim.motors_enabled


def _bytes_of_a_session(seed: int) -> bytes:
    s = Script(SimConfig(seed=seed))
    s.open()
    s.send(Cmd.ARM_STATUS, 2)
    s.send(Cmd.VEL, 150)
    out = b""
    for _ in range(30):
        s.t += 0.1
        out += b"".join(frame(b) for b in s.sim.advance(s.t))
    return out


def test_deterministic_given_a_seed():
    assert _bytes_of_a_session(7) == _bytes_of_a_session(7)
    assert _bytes_of_a_session(7) != _bytes_of_a_session(8)
