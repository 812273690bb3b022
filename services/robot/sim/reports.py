"""The packets the simulated controller reports its state in: the SIP and the CONFIGpac.

Pure functions of the simulated base, arm gripper and settings, so that `SimPioneer` keeps the
session and the clock and these keep the byte layout's units (docs/arcos.md §8).
"""

from __future__ import annotations

import math

from services.robot.config import RobotParams, SimConfig
from services.robot.protocol.configpac import ConfigPacket
from services.robot.protocol.packets import Sip, SonarReading
from services.robot.sim.arm import PaddleGripperSim
from services.robot.sim.mobile_base import BaseSim, top_speeds


def status_packet(
    base: BaseSim,
    params: RobotParams,
    *,
    motors_enabled: bool,
    sonar_on: bool,
    battery_v: float,
    extended: bool,
    sonar: tuple[SonarReading, ...],
    paddles: PaddleGripperSim,
) -> Sip:
    """The SIP of ``base`` (x/y 15-bit wrapped in DistConvFactor units) with ``sonar`` readings."""
    p, b = params, base
    left, right = b.wheel_speeds_mmps()
    th = angle_units(b.th_rad, p.angle_conv_rad)
    control = angle_units(b.heading_set if b.mode == "heading" else b.th_rad, p.angle_conv_rad)
    flags = (0x01 if motors_enabled else 0) | (0x02 if sonar_on else 0)
    battery_dv = min(round(battery_v * 10), 255)
    return Sip(
        0x33 if b.moving else 0x32,
        round(b.x_mm / p.dist_conv_mm) & 0x7FFF,
        round(b.y_mm / p.dist_conv_mm) & 0x7FFF,
        th,
        round(left / p.vel_conv_mmps),
        round(right / p.vel_conv_mmps),
        battery_dv,
        0,
        control,
        flags,
        0,
        sonar,
        paddles.state_byte(),
        0,
        0,
        paddles.digin_byte(),
        0,
        battery_x10=battery_dv if extended else None,
        charge_state=0 if extended else None,
        rot_vel_raw=round(math.degrees(b.w) * 10) if extended else None,
    )


def config_packet(cfg: SimConfig, base: BaseSim, *, subclass: str) -> ConfigPacket:
    """A P2OS-length CONFIGpac describing the robot of ``cfg``."""
    c, lim = cfg, base.limits
    trans_top, rot_top = top_speeds(c)
    return ConfigPacket(
        robot_type=c.robot_class,
        subtype=subclass,
        serial_number="SIM0001",
        four_motors=0,
        rot_vel_top=rot_top,
        trans_vel_top=trans_top,
        rot_accel_top=300,
        trans_accel_top=1000,
        pwm_max=1000,
        name=c.robot_name,
        sip_cycle_ms=round(c.sip_cycle_secs * 1000),
        host_baud=0,
        aux1_baud=0,
        has_gripper=int(c.has_gripper),
        front_sonar=1,
        rear_sonar=0,
        low_battery=110,
        rev_count=16570,
        watchdog_ms=round(c.watchdog_secs * 1000),
        normal_mpacs=0,
        stall_val=200,
        stall_count=100,
        joy_vel=300,
        joy_rot_vel=50,
        rot_vel_max=round(math.degrees(lim.w_max)),
        trans_vel_max=round(lim.v_max),
    )


def angle_units(angle_rad: float, conv_rad: float) -> int:
    """Heading as a signed angle-unit count in [-2048, 2048) for 4096 units per turn."""
    units = round(angle_rad / conv_rad)
    half = round(math.pi / conv_rad)
    return (units + half) % (2 * half) - half
