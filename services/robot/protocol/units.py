"""Unit conversions: arm ticks <-> radians and SIP odometry (docs/arcos.md §5.4, §6.2, §3.1).

Joint angles are in the schema's convention (KineCalc "adjusted" angles of docs/arcos.md §6.2:
all zero = arm straight out, level). With ARMINFO's center c and ticksPer90 for a joint and
k = (pi/2) / ticksPer90, a calibration gives ``theta = sign * (ticks - c) * k - offset``.
Player's mapping (docs/arcos.md §6.2, net effect) is signs (+1, -1, -1, -1, -1) with zero
offsets, the default here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from services.robot.protocol.armpac import ArmInfo, JointInfo
from services.robot.protocol.models import RobotParams
from services.robot.protocol.packets import Sip


@dataclass(frozen=True)
class JointCalibration:
    """Ticks <-> radians for one joint: ARMINFO parameters plus a sign and an offset."""

    info: JointInfo
    sign: int = 1
    offset_rad: float = 0.0

    @property
    def rad_per_tick(self) -> float:
        """Angle of one servo tick, radians."""
        return (math.pi / 2) / self.info.ticks_per_90

    def ticks_to_rad(self, ticks: int) -> float:
        """Joint angle (rad, schema convention) of a tick position."""
        return self.sign * (ticks - self.info.center) * self.rad_per_tick - self.offset_rad

    def rad_to_ticks(self, angle_rad: float) -> int:
        """Nearest tick position for an angle, clamped to the joint's [min, max] ticks."""
        raw = self.info.center + round(
            self.sign * (angle_rad + self.offset_rad) / self.rad_per_tick
        )
        return min(max(raw, self.info.min), self.info.max)

    def limits_rad(self) -> tuple[float, float]:
        """(lower, upper) angles reachable within the tick limits, radians."""
        a, b = self.ticks_to_rad(self.info.min), self.ticks_to_rad(self.info.max)
        return (a, b) if a <= b else (b, a)


def arm_calibration(
    info: ArmInfo, signs: tuple[int, ...], offsets_rad: tuple[float, ...]
) -> tuple[JointCalibration, ...]:
    """Calibrations of arm joints 1..5 from an ARMINFOpac.

    Raises:
        ValueError: if the packet describes fewer than 5 joints.
    """
    if len(info.joints) < 5:
        raise ValueError(f"ARMINFO has {len(info.joints)} joints, the Pioneer Arm needs 5")
    return tuple(JointCalibration(info.joints[i], signs[i], offsets_rad[i]) for i in range(5))


def aria_degrees(ticks: int, info: JointInfo, joint: int) -> int:
    """ARIA's whole-degree reading of a joint (docs/arcos.md §5.4), sign flipped for joints 1-3."""
    deg = round((ticks - info.center) * 90 / info.ticks_per_90)
    return -deg if joint <= 3 else deg


def gripper_open_fraction(ticks: int, info: JointInfo) -> float:
    """Opening of the arm's fingers (joint 6): 0 = closed at min ticks, 1 = open at max ticks."""
    span = info.max - info.min
    return 0.0 if span == 0 else min(max((ticks - info.min) / span, 0.0), 1.0)


def gripper_ticks(open_fraction: float, info: JointInfo) -> int:
    """Tick position for an opening fraction, clamped to [0, 1] first."""
    f = min(max(open_fraction, 0.0), 1.0)
    return info.min + round(f * (info.max - info.min))


def wrap_angle_rad(angle_rad: float) -> float:
    """Angle wrapped into [-pi, pi)."""
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def signed15(value: int) -> int:
    """A 15-bit encoder position read as signed (the first reading, before any differencing)."""
    v = value & 0x7FFF
    return v - 0x8000 if v >= 0x4000 else v


def diff15(new: int, old: int) -> int:
    """Change between two 15-bit positions across the roll-over (docs/arcos.md §3.1)."""
    d = (new & 0x7FFF) - (old & 0x7FFF)
    if d > 0x1000:
        d -= 0x8000
    elif d < -0x1000:
        d += 0x8000
    return d


class Odometry:
    """Base pose from successive SIPs: x/y by 15-bit differencing, heading absolute."""

    def __init__(self, params: RobotParams) -> None:
        """Start with no reading; the first SIP sets the pose from its raw values."""
        # Replaceable between SIPs: the pose is kept in encoder units, so new factors convert
        # the whole path, not only what follows.
        self.params = params
        self._last: tuple[int, int] | None = None
        self._x_units = 0
        self._y_units = 0

    def reset(self) -> None:
        """Forget the previous reading (e.g. after a reconnect, when the robot reset its pose)."""
        self._last = None

    def update(self, sip: Sip) -> tuple[float, float, float]:
        """Fold in one SIP and return (x_m, y_m, theta_rad)."""
        x, y = sip.pos15
        if self._last is None:
            self._x_units, self._y_units = signed15(x), signed15(y)
        else:
            self._x_units += diff15(x, self._last[0])
            self._y_units += diff15(y, self._last[1])
        self._last = (x, y)
        mm = self.params.dist_conv_mm
        theta = wrap_angle_rad(sip.th_raw * self.params.angle_conv_rad)
        return self._x_units * mm / 1000, self._y_units * mm / 1000, theta


def sip_velocities(sip: Sip, params: RobotParams) -> tuple[float, float, float, float]:
    """(v_mps, omega_radps, left_mps, right_mps) from a SIP; ROTVEL is used when present."""
    left = sip.left_vel_raw * params.vel_conv_mmps / 1000
    right = sip.right_vel_raw * params.vel_conv_mmps / 1000
    if sip.rot_vel_raw is not None:
        omega = math.radians(sip.rot_vel_raw / 10)
    else:
        omega = (right - left) * 1000 / 2 * params.diff_conv
    return (left + right) / 2, omega, left, right


def sip_battery_v(sip: Sip) -> float:
    """Battery voltage; BATTERYX10 is preferred when the SIP carries it."""
    return (sip.battery_x10 if sip.battery_x10 is not None else sip.battery_dv) / 10


def wheel_base_mm(params: RobotParams) -> float:
    """Distance between the wheels implied by DiffConvFactor: omega = (R - L) / base."""
    return 2 / params.diff_conv
