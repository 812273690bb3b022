"""Simulated Pioneer Arm controller (docs/arcos.md §5, §8): joints 1..6 in servo ticks.

Pure state machine with an explicit clock: `command(...)` applies one ARM_* command at time
`now_secs`, `step(dt_secs, now_secs)` moves the joints. Joint j moves one tick every SPEED[j]
milliseconds towards its target, which is clamped to the ARMINFO [min, max].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from services.robot.protocol.arcos import Cmd, split_two_byte
from services.robot.protocol.armpac import ArmInfo, ArmPacket, JointInfo

# Homing "all" runs at least this slow (ms per tick): the firmware homes at a safe speed.
SAFE_HOME_SPEED_MS = 30
# Firmware defaults of the idle watchdogs, seconds (ARIA: 10 min; PArm-man: 5 min).
DEFAULT_AUTOPARK_SECS = 600
DEFAULT_GRIPPARK_SECS = 300
# The fingers count as closed (for GRIPPARK) this many ticks below their home.
GRIP_CLOSED_MARGIN = 10
# Commands accepted while ARM_INIT runs.
_ALLOWED_DURING_INIT = frozenset({Cmd.ARM_STATUS, Cmd.ARM_INFO})


@dataclass(frozen=True)
class ArmTiming:
    """Timing rules of the arm controller, seconds."""

    settle_secs: float = 2.0
    refuse_moves_while_settling: bool = True
    init_secs: float = 0.7


class ArmSim:
    """Servo positions, targets, power, park and the two idle watchdogs."""

    def __init__(
        self,
        joints: tuple[JointInfo, ...],
        timing: ArmTiming,
        version: str,
        *,
        present: bool = True,
    ) -> None:
        """Start connected, power off, joints at home (docs/arcos.md §8).

        Without an arm (`present` False) nothing answers: every arm command is ignored and no
        ARMpac or ARMINFOpac is ever sent, as on a robot whose firmware has no arm server.
        """
        self.present = present
        self.joints = joints
        self.timing = timing
        self.version = version
        self.ticks = [j.home for j in joints]
        self.target = list(self.ticks)
        self.speed_ms = [j.speed for j in joints]
        self._acc_ms = [0.0] * len(joints)
        self._home_speed: list[int | None] = [None] * len(joints)
        self.power = False
        self.connected = present
        self.parking = False
        self.autopark_secs = DEFAULT_AUTOPARK_SECS
        self.grippark_secs = DEFAULT_GRIPPARK_SECS
        self._power_on_at = -1e9
        self._init_until = -1e9
        self._last_cmd_at = 0.0
        self._grip_closed_since: float | None = None
        self.status_mode = 0
        self.status_once = False
        self.info_pending = False

    def info(self) -> ArmInfo:
        """The ARMINFOpac this controller reports."""
        return ArmInfo(self.version, self.joints)

    def packet(self) -> ArmPacket:
        """The ARMpac for the current state."""
        status = (0x01 if self.power else 0) | (0x02 if self.connected else 0)
        motion = sum(1 << i for i in range(6) if self.power and self.ticks[i] != self.target[i])
        t = self.ticks
        return ArmPacket(status, motion, (t[0], t[1], t[2], t[3], t[4], t[5]))

    def settling(self, now_secs: float) -> bool:
        """True while the servos shake after POWER 1."""
        return self.power and now_secs - self._power_on_at < self.timing.settle_secs

    def command(self, cmd: int, value: int | None, now_secs: float) -> None:
        """Apply one arm command (70..81); anything else is ignored."""
        if not self.present:
            return
        if now_secs < self._init_until and cmd not in _ALLOWED_DURING_INIT:
            return
        self._last_cmd_at = now_secs
        handlers: dict[int, Callable[[int, float], None]] = {
            Cmd.ARM_INFO: self._info,
            Cmd.ARM_STATUS: self._status,
            Cmd.ARM_INIT: self._init,
            Cmd.ARM_CHECK: self._check,
            Cmd.ARM_POWER: self._power,
            Cmd.ARM_HOME: self._home,
            Cmd.ARM_PARK: self._park,
            Cmd.ARM_POS: self._pos,
            Cmd.ARM_SPEED: self._speed,
            Cmd.ARM_STOP: self._stop,
            Cmd.ARM_AUTOPARK: self._autopark,
            Cmd.ARM_GRIPPARK: self._grippark,
        }
        handler = handlers.get(cmd)
        if handler is not None:
            handler(0 if value is None else value, now_secs)

    def _info(self, _value: int, _now: float) -> None:
        self.info_pending = True

    def _status(self, value: int, _now: float) -> None:
        self.status_mode = value
        self.status_once = value == 1

    def _init(self, _value: int, now: float) -> None:
        self._init_until = now + self.timing.init_secs
        self.connected = True

    def _check(self, _value: int, _now: float) -> None:
        self.connected = True

    def _power(self, value: int, now: float) -> None:
        if value and not self.power:
            # At power-on every joint jumps straight to its last commanded position.
            self.ticks = list(self.target)
            self._power_on_at = now
        self.power = bool(value) and self.connected
        self.parking = False

    def _home(self, value: int, _now: float) -> None:
        if not self.power:
            return
        joints = range(6) if value > 6 or value == 0 else [value - 1]
        for i in joints:
            self.target[i] = self.joints[i].home
            if len(joints) > 1:
                self._home_speed[i] = max(self.speed_ms[i], SAFE_HOME_SPEED_MS)

    def _park(self, _value: int, now: float) -> None:
        self._home(0xFF, now)
        self.parking = self.power

    def _movable(self, now: float) -> bool:
        return self.power and not (self.timing.refuse_moves_while_settling and self.settling(now))

    def _pos(self, value: int, now: float) -> None:
        joint, pos = split_two_byte(value)
        if 1 <= joint <= 6 and self._movable(now):
            info = self.joints[joint - 1]
            self.target[joint - 1] = min(max(pos, info.min), info.max)
            self._home_speed[joint - 1] = None

    def _speed(self, value: int, _now: float) -> None:
        joint, delay = split_two_byte(value)
        if 1 <= joint <= 6:
            self.speed_ms[joint - 1] = max(delay, 1)

    def _stop(self, value: int, _now: float) -> None:
        joints = range(6) if value > 6 or value == 0 else [value - 1]
        for i in joints:
            self.target[i] = self.ticks[i]

    def _autopark(self, value: int, _now: float) -> None:
        self.autopark_secs = value

    def _grippark(self, value: int, _now: float) -> None:
        self.grippark_secs = value

    def close_session(self, now_secs: float) -> None:
        """CLOSE of the client session homes the arm and switches servo power off."""
        self._park(0, now_secs)

    def step(self, dt_secs: float, now_secs: float) -> None:
        """Advance the joints by one physics step and run the park and idle watchdogs."""
        if self.power:
            for i in range(6):
                self._step_joint(i, dt_secs * 1000)
        if self.parking and self.ticks == self.target:
            self.power = False
            self.parking = False
        self._watchdogs(now_secs)

    def _step_joint(self, i: int, dt_ms: float) -> None:
        if self.ticks[i] == self.target[i]:
            self._acc_ms[i] = 0.0
            return
        delay = self._home_speed[i] or self.speed_ms[i]
        self._acc_ms[i] += dt_ms
        n = int(self._acc_ms[i] // delay)
        self._acc_ms[i] -= n * delay
        gap = self.target[i] - self.ticks[i]
        self.ticks[i] += max(-n, min(n, gap))

    def _watchdogs(self, now: float) -> None:
        if self.power and self.autopark_secs and now - self._last_cmd_at > self.autopark_secs:
            self._park(0, now)
        closed = self.ticks[5] < self.joints[5].home - GRIP_CLOSED_MARGIN
        if not closed:
            self._grip_closed_since = None
        elif self._grip_closed_since is None:
            self._grip_closed_since = now
        elif self.grippark_secs and now - self._grip_closed_since > self.grippark_secs:
            self.target[5] = self.joints[5].home
            self._grip_closed_since = None


class PaddleGripperSim:
    """The 2-DOF Pioneer gripper (paddles + lift) of docs/arcos.md §7, positions as fractions."""

    def __init__(
        self, paddle_travel_secs: float, lift_travel_secs: float, *, present: bool = True
    ) -> None:
        """Start with the paddles open and the lift down (deployed).

        Without a gripper (`present` False) commands are ignored and the state byte is 0.
        """
        self.present = present
        self.paddle_travel_secs = paddle_travel_secs
        self.lift_travel_secs = lift_travel_secs
        self.paddle = 1.0  # 1 open, 0 closed
        self.lift = 0.0  # 1 up, 0 down
        self.paddle_dir = 0.0
        self.lift_dir = 0.0
        self.lift_left_secs: float | None = None
        self.grasp_time = 10
        self._expect_val: int | None = None
        self.request_mode = 0

    def command(self, sub: int) -> None:
        """GRIPPER sub-command 1..17; unknown values are ignored."""
        if not self.present:
            return
        self._expect_val = sub if sub in (16, 17) else None
        moves = {1: (1, None), 2: (-1, None), 3: (0, None), 4: (None, 1), 5: (None, -1)}
        moves |= {6: (None, 0), 7: (-1, 1), 8: (1, -1), 15: (0, 0)}
        paddle, lift = moves.get(sub, (None, None))
        if paddle is not None:
            self.paddle_dir = paddle
        if lift is not None:
            self.lift_dir, self.lift_left_secs = lift, None

    def value(self, value: int) -> None:
        """GRIPPERVAL: grasp time after GRIPpress (16), timed lift move after LIFTcarry (17)."""
        if self._expect_val == 16:
            self.grasp_time = min(max(value, 1), 100)
        elif self._expect_val == 17 and value:
            self.lift_dir = 1.0 if value > 0 else -1.0
            self.lift_left_secs = abs(value) * 0.02
        self._expect_val = None

    def step(self, dt_secs: float) -> None:
        """Move paddles and lift; they stop at their ends."""
        self.paddle = min(
            max(self.paddle + self.paddle_dir * dt_secs / self.paddle_travel_secs, 0), 1
        )
        if self.paddle in (0.0, 1.0):
            self.paddle_dir = 0.0
        self.lift = min(max(self.lift + self.lift_dir * dt_secs / self.lift_travel_secs, 0), 1)
        if self.lift_left_secs is not None:
            self.lift_left_secs -= dt_secs
            if self.lift_left_secs <= 0:
                self.lift_dir, self.lift_left_secs = 0.0, None
        if self.lift in (0.0, 1.0):
            self.lift_dir = 0.0

    def state_byte(self) -> int:
        """GRIP_STATE bits: 0 open, 1 closed, 2 moving, 4 lift up, 5 lift down, 6 lift moving."""
        if not self.present:
            return 0
        bits = (self.paddle >= 1.0) << 0 | (self.paddle <= 0.0) << 1 | (self.paddle_dir != 0) << 2
        return bits | (self.lift >= 1.0) << 4 | (self.lift <= 0.0) << 5 | (self.lift_dir != 0) << 6

    def digin_byte(self) -> int:
        """DIGIN bits of §7: limit switches read 0 at an end; beams clear; paddle switches open."""
        if not self.present:
            return 0
        grip_limit = 0 if self.paddle in (0.0, 1.0) else 1
        lift_limit = 0 if self.lift in (0.0, 1.0) else 1
        return grip_limit | lift_limit << 1 | 1 << 4 | 1 << 5
