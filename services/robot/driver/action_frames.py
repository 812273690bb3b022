"""Actions -> clamped ARCOS command frames, pure (no I/O).

Every function returns the action actually sent (after clamping and quantising to the wire's
integer units) together with the frames, so no value outside the joint or speed limits can
reach the wire. Non-finite numbers are refused with ValueError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from services.robot.config import PioneerConfig
from services.robot.interface import (
    Action,
    ArmCommand,
    BaseCommand,
    GripperCommand,
    HeadingCommand,
    MoveCommand,
    StopCommand,
    WheelsCommand,
)
from services.robot.protocol.arcos import Cmd, command, pack_two_byte
from services.robot.protocol.armpac import JointInfo
from services.robot.protocol.models import RobotParams
from services.robot.protocol.units import (
    JointCalibration,
    gripper_open_fraction,
    gripper_ticks,
    wheel_base_mm,
    wrap_angle_rad,
)

# ARIA suggests |MOVE| <= 5000 mm.
MAX_MOVE_MM = 5000
# ARM_STOP argument for all joints.
ALL_JOINTS = 0xFF
# VEL2 wheel speeds are signed bytes.
VEL2_MAX_UNITS = 127

Limits = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Outgoing:
    """One frame to write; `key` lets a newer frame of the same key replace it while waiting."""

    frame: bytes
    key: tuple[str, int] | None = None
    urgent: bool = False


def _finite(*values: float) -> None:
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"command values must be finite numbers, got {values}")


def _clamp(value: float, lo: float, hi: float) -> float:
    return min(max(value, lo), hi)


def _int_within(value: float, limit: float) -> int:
    """Round to an integer, then pull back inside ±floor(limit)."""
    cap = math.floor(limit + 1e-9)
    return max(-cap, min(cap, round(value)))


def effective_joint_limits(cfg: PioneerConfig, cals: tuple[JointCalibration, ...] | None) -> Limits:
    """Configured limits intersected with what the ARMINFO tick range allows, radians."""
    out = []
    for i, lim in enumerate(cfg.joint_limits_rad):
        lo, hi = lim.lower_rad, lim.upper_rad
        if cals is not None:
            tlo, thi = cals[i].limits_rad()
            lo, hi = max(lo, tlo), min(hi, thi)
        out.append((lo, hi) if lo <= hi else (lo, lo))
    return tuple(out)


def _ticks_inside(cal: JointCalibration, angle_rad: float, limit: tuple[float, float]) -> int:
    """Tick nearest to the angle whose own angle is still inside limit = (lo, hi)."""
    lo, hi = limit
    t = cal.rad_to_ticks(angle_rad)
    for _ in range(2):
        a = cal.ticks_to_rad(t)
        if a > hi + 1e-12:
            t -= cal.sign
        elif a < lo - 1e-12:
            t += cal.sign
    return min(max(t, cal.info.min), cal.info.max)


def clamp_arm(
    cmd: ArmCommand, cals: tuple[JointCalibration, ...], limits: Limits
) -> tuple[ArmCommand, tuple[int, ...]]:
    """Clamp five joint angles to the limits; returns (angles of the ticks sent, ticks)."""
    if len(cmd.joints_rad) != 5:
        raise ValueError(f"arm command needs 5 joint angles (rad), got {len(cmd.joints_rad)}")
    _finite(*cmd.joints_rad)
    ticks = tuple(
        _ticks_inside(cal, _clamp(q, lo, hi), (lo, hi))
        for cal, q, (lo, hi) in zip(cals, cmd.joints_rad, limits, strict=True)
    )
    sent = tuple(cal.ticks_to_rad(t) for cal, t in zip(cals, ticks, strict=True))
    return ArmCommand(sent), ticks


def arm_pos(joint: int, ticks: int) -> Outgoing:
    """ARM_POS for joint 1..6 (coalesced per joint)."""
    return Outgoing(command(Cmd.ARM_POS, pack_two_byte(joint, ticks)), ("arm", joint))


def base_velocity(cmd: BaseCommand, cfg: PioneerConfig) -> tuple[BaseCommand, list[Outgoing]]:
    """VEL (mm/s) and RVEL (deg/s) within ±max speed and turn rate."""
    _finite(cmd.v_mps, cmd.omega_radps)
    vel = _int_within(cmd.v_mps * 1000, cfg.max_speed_mps * 1000)
    rvel = _int_within(math.degrees(cmd.omega_radps), math.degrees(cfg.max_omega_radps))
    frames = [
        Outgoing(command(Cmd.VEL, vel), ("base", Cmd.VEL)),
        Outgoing(command(Cmd.RVEL, rvel), ("base", Cmd.RVEL)),
    ]
    return BaseCommand(vel / 1000, math.radians(rvel)), frames


def wheels(
    cmd: WheelsCommand, cfg: PioneerConfig, params: RobotParams
) -> tuple[WheelsCommand, list[Outgoing]]:
    """VEL2 in the model's Vel2Divisor units, within the speed and turn limits (rounded inwards)."""
    _finite(cmd.left_mps, cmd.right_mps)
    div, base = params.vel2_divisor_mmps, wheel_base_mm(params)
    v = _clamp(
        (cmd.left_mps + cmd.right_mps) / 2 * 1000,
        -cfg.max_speed_mps * 1000,
        cfg.max_speed_mps * 1000,
    )
    w_max = cfg.max_omega_radps * base
    dw = _clamp((cmd.right_mps - cmd.left_mps) * 1000, -w_max, w_max)
    cap = min(VEL2_MAX_UNITS, math.floor(cfg.max_speed_mps * 1000 / div + 1e-9))
    units = [max(-cap, min(cap, math.trunc(x / div))) for x in (v - dw / 2, v + dw / 2)]
    while abs(units[1] - units[0]) * div > w_max + 1e-9:
        i = 0 if abs(units[0]) > abs(units[1]) else 1
        units[i] -= 1 if units[i] > 0 else -1
    value = pack_two_byte(units[0], units[1])
    sent = WheelsCommand(units[0] * div / 1000, units[1] * div / 1000)
    return sent, [Outgoing(command(Cmd.VEL2, value), ("base", Cmd.VEL2))]


def heading(cmd: HeadingCommand) -> tuple[HeadingCommand, list[Outgoing]]:
    """HEAD to an absolute heading in [-180, 180) deg, or DHEAD by at most ±180 deg."""
    _finite(cmd.theta_rad)
    if cmd.relative:
        deg = _int_within(math.degrees(cmd.theta_rad), 180)
        out = Outgoing(command(Cmd.DHEAD, deg), ("base", Cmd.DHEAD))
    else:
        deg = round(math.degrees(wrap_angle_rad(cmd.theta_rad)))
        deg = -180 if deg >= 180 else deg
        out = Outgoing(command(Cmd.HEAD, deg), ("base", Cmd.HEAD))
    return HeadingCommand(math.radians(deg), cmd.relative), [out]


def move(cmd: MoveCommand) -> tuple[MoveCommand, list[Outgoing]]:
    """MOVE by at most ±5 m, in whole millimetres."""
    _finite(cmd.distance_m)
    mm = _int_within(cmd.distance_m * 1000, MAX_MOVE_MM)
    return MoveCommand(mm / 1000), [Outgoing(command(Cmd.MOVE, mm), ("base", Cmd.MOVE))]


def gripper_fingers(cmd: GripperCommand, info: JointInfo) -> tuple[GripperCommand, int]:
    """The arm's fingers (joint 6): (opening actually commanded, ticks within the joint)."""
    _finite(cmd.open_fraction)
    ticks = gripper_ticks(cmd.open_fraction, info)
    return GripperCommand(gripper_open_fraction(ticks, info)), ticks


def gripper_paddles(cmd: GripperCommand) -> tuple[GripperCommand, list[Outgoing]]:
    """The paddle gripper only opens or closes: GRIPopen for >= 0.5, else GRIPclose."""
    _finite(cmd.open_fraction)
    opening = cmd.open_fraction >= 0.5
    sub = 1 if opening else 2
    out = Outgoing(command(Cmd.GRIPPER, sub), ("gripper", Cmd.GRIPPER))
    return GripperCommand(1.0 if opening else 0.0), [out]


def stop(cmd: StopCommand) -> list[Outgoing]:
    """STOP or E_STOP for the base, then ARM_STOP for every joint; all urgent."""
    frames = [Outgoing(command(Cmd.E_STOP if cmd.emergency else Cmd.STOP), urgent=True)]
    if cmd.arm:
        frames.append(Outgoing(command(Cmd.ARM_STOP, ALL_JOINTS), urgent=True))
    return frames


def base_frames(
    action: Action, cfg: PioneerConfig, params: RobotParams
) -> tuple[Action, list[Outgoing], bool]:
    """(what is sent, its frames, whether it asks the base to move) for a base action.

    `params` are the connected model's factors (VEL2 units and wheel base differ per model).
    """
    if isinstance(action, BaseCommand):
        base, frames = base_velocity(action, cfg)
        return base, frames, base.v_mps != 0 or base.omega_radps != 0
    if isinstance(action, WheelsCommand):
        w, frames = wheels(action, cfg, params)
        return w, frames, w.left_mps != 0 or w.right_mps != 0
    if isinstance(action, HeadingCommand):
        h, frames = heading(action)
        return h, frames, True
    if isinstance(action, MoveCommand):
        m, frames = move(action)
        return m, frames, m.distance_m != 0
    raise TypeError(f"not a base action: {type(action).__name__}")
