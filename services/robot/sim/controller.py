"""The simulated robot controller: ARCOS session, SIP cycle, watchdog and command dispatch.

`SimPioneer` is transport-free and clock-driven: `receive(body, now_secs)` handles one command
packet and returns immediate replies; `advance(now_secs)` integrates the physics in fixed steps
and returns the packets due (SIP every cycle, then ARMpac, ARMINFOpac, GRIPPERpac, CONFIGpac).
Given a seed and the same command times it produces the same bytes. What it models:
docs/arcos.md §8.
"""

from __future__ import annotations

import copy
import math
import random
from collections import deque

from services.robot.config import RobotParams, SimConfig
from services.robot.protocol.arcos import Cmd, DecodedCommand, decode_command
from services.robot.protocol.configpac import ConfigPacket
from services.robot.protocol.packets import GripperPacket, ResetNotice, Sip, SonarReading, SyncReply
from services.robot.protocol.units import JointCalibration, gripper_open_fraction
from services.robot.sim.arm import ArmSim, ArmTiming, PaddleGripperSim
from services.robot.sim.mobile_base import BaseSim
from services.robot.sim.reports import config_packet, status_packet
from services.robot.sim.world import World, gripper_tip_world_m

_BASE_MOTION = frozenset(
    {
        Cmd.VEL,
        Cmd.RVEL,
        Cmd.ROTATE,
        Cmd.VEL2,
        Cmd.HEAD,
        Cmd.DHEAD,
        Cmd.DCHEAD,
        Cmd.MOVE,
    }
)
_BASE_SETTINGS = frozenset({Cmd.SETV, Cmd.SETRV, Cmd.SETA, Cmd.SETRA, Cmd.SETO})
# The simulated arm's own ticks -> angle convention (Player's, docs/arcos.md §6.2).
_ARM_SIGNS = (1, -1, -1, -1, -1)
# Fingers count as closed on an object below this opening fraction.
GRIP_CLOSED_FRACTION = 0.5
# Commands kept in the log for tests and benchmarks.
LOG_LENGTH = 100_000


class SimPioneer:
    """A Pioneer (a 2-DX unless `cfg.model` says) with a Pioneer Arm, a paddle gripper and a world.

    `cfg.has_arm` / `cfg.has_gripper` False leave the arm / the gripper out.
    """

    def __init__(self, cfg: SimConfig, params: RobotParams | None = None) -> None:
        """Powered up, waiting for SYNC0, at time 0; `params` replace the model's own factors."""
        self.cfg = cfg
        self.params = params or cfg.params
        self.subclass = cfg.model if cfg.robot_subclass is None else cfg.robot_subclass
        self.rng = random.Random(cfg.seed)
        # The world's faults draw from their own stream of the seed, so that switching one on
        # leaves the sonar noise and battery of the same seed as they were.
        self.world = World(cfg.world, rng=random.Random(f"world-faults:{cfg.seed}"))
        self.log: deque[tuple[float, DecodedCommand]] = deque(maxlen=LOG_LENGTH)
        self.now_secs = 0.0
        self._power_up()

    def _power_up(self) -> None:
        cfg = self.cfg
        self.base = BaseSim(cfg, self.params)
        timing = ArmTiming(
            cfg.arm_power_settle_secs, cfg.refuse_moves_while_settling, cfg.arm_init_secs
        )
        self.arm = ArmSim(cfg.arm_joints, timing, "P2ArmSim1.0", present=cfg.has_arm)
        self.paddles = PaddleGripperSim(
            cfg.paddle_travel_secs, cfg.lift_travel_secs, present=cfg.has_gripper
        )
        self._cal = tuple(JointCalibration(cfg.arm_joints[i], _ARM_SIGNS[i]) for i in range(5))
        self.battery_v = cfg.battery_v + self.rng.uniform(-0.2, 0.2)
        self._sonar = [int(cfg.sonar_max_range_m * 1000)] * 8
        self._session_reset()

    def _session_reset(self) -> None:
        self.is_open = False
        self.motors_enabled = False
        self.sonar_on = False
        self._sync_next = 0
        self._next_cycle = math.inf
        self._last_rx = self.now_secs
        self._sonar_next = 0
        self._config_pending = False
        self.arm.status_mode = 0
        self.paddles.request_mode = 0

    @property
    def next_cycle_secs(self) -> float:
        """Simulation time of the next SIP (infinity while no session is open)."""
        return self._next_cycle

    @property
    def watchdog_tripped(self) -> bool:
        """True while the robot holds the base because no packet came for `watchdog_secs`."""
        return self.is_open and self.now_secs - self._last_rx > self.cfg.watchdog_secs

    def reset(self, now_secs: float) -> bytes:
        """Controller reset: everything back to power-up; returns the 0xFF notice body."""
        self.advance(now_secs)
        pose = (self.base.x_mm, self.base.y_mm, self.base.th_rad)
        self._power_up()
        self.base.x_mm, self.base.y_mm, self.base.th_rad = pose
        return ResetNotice(extended=False).encode()

    def receive(self, body: bytes, now_secs: float) -> list[bytes]:
        """Handle one command packet body; returns immediate replies (SYNC echoes)."""
        out = self.advance(now_secs)
        try:
            cmd = decode_command(body)
        except ValueError:
            return out
        self.log.append((now_secs, cmd))
        self._last_rx = now_secs
        if not self.is_open:
            return out + self._sync(cmd)
        self._dispatch(cmd)
        return out

    def _sync(self, cmd: DecodedCommand) -> list[bytes]:
        if cmd.cmd == Cmd.OPEN and self._sync_next == 3:
            self._open()
            return []
        if cmd.cmd == self._sync_next and cmd.cmd <= 2:
            self._sync_next += 1
            c = self.cfg
            if cmd.cmd == 2:
                return [SyncReply(2, c.robot_name, c.robot_class, self.subclass).encode()]
            return [SyncReply(cmd.cmd).encode()]
        # Out of step: start over, SYNC0 echoes again.
        self._sync_next = 1 if cmd.cmd == 0 else 0
        return [SyncReply(0).encode()] if cmd.cmd == 0 else []

    def _open(self) -> None:
        self.is_open = True
        self.motors_enabled = False
        self.sonar_on = True
        self.base.clear_setpoints()
        self._next_cycle = self.now_secs + self.cfg.sip_cycle_secs

    def _close(self) -> None:
        self.arm.close_session(self.now_secs)
        self.base.restore_defaults()
        self._session_reset()

    def _dispatch(self, c: DecodedCommand) -> None:
        cmd, value = c.cmd, c.value
        if cmd == Cmd.CLOSE:
            self._close()
        elif cmd == Cmd.ENABLE:
            self.motors_enabled = bool(value)
            self.base.clear_setpoints()
        elif cmd in _BASE_MOTION and self.motors_enabled or cmd in _BASE_SETTINGS:
            self.base.command(cmd, value)
        elif cmd in (Cmd.STOP, Cmd.E_STOP):
            self.base.stop(emergency=cmd == Cmd.E_STOP)
        elif cmd == Cmd.SONAR:
            self.sonar_on = bool(value)
        elif cmd == Cmd.CONFIG:
            self._config_pending = self.cfg.answers_config
        elif Cmd.ARM_INFO <= cmd <= Cmd.ARM_GRIPPARK:
            self.arm.command(cmd, value, self.now_secs)
        elif cmd == Cmd.GRIPPER:
            self.paddles.command(value or 0)
        elif cmd == Cmd.GRIPPERVAL:
            self.paddles.value(value or 0)
        elif cmd == Cmd.GRIPREQUEST:
            self.paddles.request_mode = value or 0
        # Anything else (PULSE, 62 = BATTERYINFO/ENDSIM, unknown numbers) is ignored.

    def advance(self, now_secs: float) -> list[bytes]:
        """Run the physics up to `now_secs`; returns the packets whose cycle came due."""
        out: list[bytes] = []
        step = self.cfg.physics_step_secs
        while self.now_secs + step <= now_secs + 1e-9:
            self._physics(step)
            self.now_secs += step
            if self.now_secs + 1e-9 >= self._next_cycle:
                self._next_cycle += self.cfg.sip_cycle_secs
                out += self._cycle_packets()
        return out

    def arm_angles_rad(self) -> tuple[float, ...]:
        """True arm joint angles 1..5 (schema convention)."""
        return tuple(cal.ticks_to_rad(t) for cal, t in zip(self._cal, self.arm.ticks, strict=False))

    def world_snapshot(self) -> tuple[World, tuple[float, float, float]]:
        """A copy of the world (door angle, cylinder, held object) and the base's true pose."""
        return copy.copy(self.world), self.base.pose_m()

    def gripper_tip_m(self) -> tuple[float, float, float]:
        """Gripper reference point in the world frame."""
        return gripper_tip_world_m(self.base.pose_m(), self.arm_angles_rad())

    def _physics(self, dt: float) -> None:
        halted = not self.motors_enabled or self.watchdog_tripped
        self.base.step(dt, halted=halted)
        self.arm.step(dt, self.now_secs)
        self.paddles.step(dt)
        opening = gripper_open_fraction(self.arm.ticks[5], self.cfg.arm_joints[5])
        self.world.step(
            self.gripper_tip_m(),
            gripper_closed=opening < GRIP_CLOSED_FRACTION,
            base_pose=self.base.pose_m(),
            now_secs=self.now_secs + dt,
        )
        draw = 0.002 if self.base.moving else 0.0002
        self.battery_v = max(self.battery_v - draw * dt / 60, 10.0)

    def _cycle_packets(self) -> list[bytes]:
        out = [self.sip().encode()]
        arm = self.arm
        if arm.status_mode >= 2 or arm.status_once:
            out.append(arm.packet().encode())
            arm.status_once = False
        if arm.info_pending:
            out.append(arm.info().encode())
            arm.info_pending = False
        if self.paddles.request_mode:
            p = self.paddles
            out.append(GripperPacket(int(p.present), p.state_byte(), p.grasp_time).encode())
            p.request_mode = p.request_mode if p.request_mode > 1 else 0
        if self._config_pending:
            out.append(self.config_packet().encode())
            self._config_pending = False
        return out

    def _sonar_readings(self) -> tuple[SonarReading, ...]:
        if not self.sonar_on or not self.cfg.sonar_per_cycle:
            return ()
        cfg = self.cfg
        ranges = self.world.sonar_ranges_m(self.base.pose_m(), cfg.sonar_max_range_m)
        readings = []
        for _ in range(min(cfg.sonar_per_cycle, len(ranges))):
            i = self._sonar_next
            self._sonar_next = (i + 1) % len(ranges)
            mm = max(ranges[i] + self.rng.gauss(0.0, cfg.sonar_noise_m), 0.0) * 1000
            raw = min(round(mm / self.params.range_conv_mm), 0xFFFF)
            if raw != self._sonar[i]:
                self._sonar[i] = raw
                readings.append(SonarReading(i, raw))
        return tuple(readings)

    def sip(self) -> Sip:
        """The SIP for the current state (x/y 15-bit wrapped in DistConvFactor units)."""
        return status_packet(
            self.base,
            self.params,
            motors_enabled=self.motors_enabled,
            sonar_on=self.sonar_on,
            battery_v=self.battery_v,
            extended=self.cfg.sip_extended,
            sonar=self._sonar_readings(),
            paddles=self.paddles,
        )

    def config_packet(self) -> ConfigPacket:
        """A P2OS-length CONFIGpac describing this robot."""
        return config_packet(self.cfg, self.base, subclass=self.subclass)
