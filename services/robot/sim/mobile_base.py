"""Simulated differential-drive base of a Pioneer 2-DX (docs/arcos.md §3.1, §4, §8).

Velocity (VEL/RVEL), wheel (VEL2), heading (HEAD/DHEAD) and distance (MOVE) modes, with the
SETV/SETA/SETRV/SETRA limits applied to every change of speed. Units inside: mm, mm/s, rad,
rad/s. Pure: `step(dt_secs, halted=...)` integrates one physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from services.robot.config import RobotParams, SimConfig
from services.robot.protocol.arcos import Cmd, signed_byte, split_two_byte
from services.robot.protocol.units import wheel_base_mm, wrap_angle_rad

# Within this heading error (rad) or distance (mm) a HEAD or MOVE counts as done.
HEADING_DONE_RAD = math.radians(0.5)
MOVE_DONE_MM = 1.0


@dataclass
class BaseLimits:
    """Current SETV/SETA/SETRV/SETRA values: mm/s, mm/s², rad/s, rad/s²."""

    v_max: float
    accel: float
    decel: float
    w_max: float
    w_accel: float
    w_decel: float


def _approach(value: float, target: float, *, up: float, down: float) -> float:
    """Move `value` towards `target` by at most `up` (speeding up) or `down` (slowing down)."""
    speeding_up = abs(target) > abs(value) and (value == 0 or (target > 0) == (value > 0))
    step = up if speeding_up else down
    return value + max(-step, min(step, target - value))


def top_speeds(cfg: SimConfig) -> tuple[int, int]:
    """(mm/s, deg/s) that SETV and SETRV cannot exceed: as configured, else the model's tops."""
    p = cfg.params
    trans = cfg.trans_vel_top_mmps or round(p.max_velocity_mmps)
    return trans, cfg.rot_vel_top_degps or round(p.max_rot_velocity_degps)


class BaseSim:
    """Pose, velocities, setpoints and limits of the base."""

    def __init__(self, cfg: SimConfig, params: RobotParams) -> None:
        """Start at the origin, stopped, with the firmware's default limits."""
        self._cfg = cfg
        self._params = params
        self._base_mm = wheel_base_mm(params)
        self.x_mm = 0.0
        self.y_mm = 0.0
        self.th_rad = 0.0
        self.v = 0.0
        self.w = 0.0
        self.restore_defaults()

    def restore_defaults(self) -> None:
        """FLASH limits and no motion request (after CLOSE or reset)."""
        c = self._cfg
        self.limits = BaseLimits(
            c.trans_vel_max_mmps, c.trans_accel_mmps2, c.trans_accel_mmps2,
            math.radians(c.rot_vel_max_degps), math.radians(c.rot_accel_degps2),
            math.radians(c.rot_accel_degps2),
        )  # fmt: skip
        self.clear_setpoints()

    def clear_setpoints(self) -> None:
        """No motion requested (STOP, ENABLE, reset)."""
        self.mode = "vel"
        self.v_set = 0.0
        self.w_set = 0.0
        self.heading_set = self.th_rad
        self.move_left_mm = 0.0

    def command(self, cmd: int, value: int | None) -> None:
        """Apply a base command; motion commands reach here only with the motors enabled."""
        v = 0 if value is None else value
        lim = self.limits
        if cmd in (Cmd.SETV, Cmd.SETRV, Cmd.SETA, Cmd.SETRA):
            self._set_limit(cmd, v)
        elif cmd == Cmd.VEL:
            self.mode, self.v_set = "vel", float(max(-lim.v_max, min(lim.v_max, v)))
            self.move_left_mm = 0.0
        elif cmd in (Cmd.RVEL, Cmd.ROTATE):
            w = math.radians(v)
            self.mode, self.w_set = "vel", max(-lim.w_max, min(lim.w_max, w))
        elif cmd == Cmd.VEL2:
            self._vel2(v)
        elif cmd == Cmd.HEAD:
            self.mode, self.heading_set = "heading", wrap_angle_rad(math.radians(v))
        elif cmd in (Cmd.DHEAD, Cmd.DCHEAD):
            start = self.th_rad if cmd == Cmd.DHEAD else self.heading_set
            self.mode, self.heading_set = "heading", wrap_angle_rad(start + math.radians(v))
        elif cmd == Cmd.MOVE:
            self.mode, self.move_left_mm, self.w_set = "move", float(v), 0.0
        elif cmd == Cmd.SETO:
            self.x_mm = self.y_mm = self.th_rad = 0.0
            self.heading_set = 0.0

    def _set_limit(self, cmd: int, v: int) -> None:
        lim = self.limits
        trans_top, rot_top = top_speeds(self._cfg)
        if cmd == Cmd.SETV:
            lim.v_max = float(min(abs(v), trans_top))
        elif cmd == Cmd.SETRV:
            lim.w_max = math.radians(min(abs(v), rot_top))
        elif cmd == Cmd.SETA and v:
            lim.accel, lim.decel = (abs(v), lim.decel) if v > 0 else (lim.accel, abs(v))
        elif cmd == Cmd.SETRA and v:
            a = math.radians(abs(v))
            lim.w_accel, lim.w_decel = (a, lim.w_decel) if v > 0 else (lim.w_accel, a)

    def _vel2(self, value: int) -> None:
        high, low = split_two_byte(value)
        div = self._params.vel2_divisor_mmps
        left, right = signed_byte(high) * div, signed_byte(low) * div
        self.mode = "vel"
        self.v_set = max(-self.limits.v_max, min(self.limits.v_max, (left + right) / 2))
        self.w_set = max(-self.limits.w_max, min(self.limits.w_max, (right - left) / self._base_mm))

    def stop(self, *, emergency: bool = False) -> None:
        """STOP decelerates to rest; E_STOP stops at once, ignoring the deceleration limit."""
        self.clear_setpoints()
        if emergency:
            self.v = self.w = 0.0

    def _targets(self) -> tuple[float, float]:
        lim = self.limits
        if self.mode == "heading":
            err = wrap_angle_rad(self.heading_set - self.th_rad)
            w = 0.0 if abs(err) < HEADING_DONE_RAD else math.sqrt(2 * lim.w_decel * abs(err))
            return 0.0, math.copysign(min(lim.w_max, w), err)
        if self.mode == "move":
            left = self.move_left_mm
            v = 0.0 if abs(left) < MOVE_DONE_MM else math.sqrt(2 * lim.decel * abs(left))
            return math.copysign(min(lim.v_max, v), left), 0.0
        return self.v_set, self.w_set

    def step(self, dt_secs: float, *, halted: bool) -> None:
        """Integrate one step; `halted` (motors off, watchdog) brakes to rest, setpoints kept."""
        v_t, w_t = (0.0, 0.0) if halted else self._targets()
        lim = self.limits
        self.v = _approach(self.v, v_t, up=lim.accel * dt_secs, down=lim.decel * dt_secs)
        self.w = _approach(self.w, w_t, up=lim.w_accel * dt_secs, down=lim.w_decel * dt_secs)
        mid = self.th_rad + self.w * dt_secs / 2
        self.x_mm += self.v * dt_secs * math.cos(mid)
        self.y_mm += self.v * dt_secs * math.sin(mid)
        self.th_rad = wrap_angle_rad(self.th_rad + self.w * dt_secs)
        if self.mode == "move":
            self.move_left_mm -= self.v * dt_secs

    @property
    def moving(self) -> bool:
        """True while either velocity is non-zero."""
        return abs(self.v) > 1e-6 or abs(self.w) > 1e-6

    def wheel_speeds_mmps(self) -> tuple[float, float]:
        """(left, right) wheel speeds, mm/s."""
        half = self.w * self._base_mm / 2
        return self.v - half, self.v + half

    def pose_m(self) -> tuple[float, float, float]:
        """(x_m, y_m, theta_rad) in the world frame."""
        return self.x_mm / 1000, self.y_mm / 1000, self.th_rad
