"""Robot state folded from decoded packets into a `RobotObservation` (thread-safe).

Keeps the odometry (15-bit unwrap), the sonar table (a SIP carries only changed readings), the
arm positions with the ARMINFO calibration, and the gripper state. Shared by the serial driver
and the in-process simulator robot.
"""

from __future__ import annotations

import math
import threading
import time

from services.robot.armpac import ArmInfo, ArmPacket, JointInfo
from services.robot.config import PioneerConfig
from services.robot.configpac import ConfigPacket
from services.robot.packets import GripperPacket, Packet, Sip, SyncReply
from services.robot.robot import GripperState, RobotObservation
from services.robot.units import (
    JointCalibration,
    Odometry,
    arm_calibration,
    gripper_open_fraction,
    sip_battery_v,
    sip_velocities,
)

SONAR_SLOTS = 16


class StateTracker:
    """Latest robot state; `on_packet` from the reader thread, `observation` from anyone."""

    def __init__(self, cfg: PioneerConfig) -> None:
        """Empty state: no SIP, no arm information yet."""
        self._cfg = cfg
        self._lock = threading.Lock()
        self._odometry = Odometry(cfg.params)
        self.sip_event = threading.Event()
        self.arm_info_event = threading.Event()
        self.arm_info: ArmInfo | None = None
        self.calibration: tuple[JointCalibration, ...] | None = None
        self.config: ConfigPacket | None = None
        self.sync: SyncReply | None = None
        self.last_rx_mono = -math.inf
        self.last_sip_mono = -math.inf
        self.decode_errors = 0
        self._sip: Sip | None = None
        self._sip_unix: float | None = None
        self._pose = (0.0, 0.0, 0.0)
        self._sonar_m: list[float | None] = [None] * SONAR_SLOTS
        self._arm: ArmPacket | None = None
        self._gripper: GripperPacket | None = None

    def begin_session(self, sync: SyncReply) -> None:
        """A new session after SYNC2: forget per-session state (odometry, sonar, arm packets)."""
        with self._lock:
            self.sync = sync
            self._odometry.reset()
            self._sip = None
            self._arm = None
            self._sonar_m = [None] * SONAR_SLOTS
            self.sip_event.clear()
            self.arm_info_event.clear()
            self.last_rx_mono = self.last_sip_mono = time.monotonic()

    def on_packet(self, pkt: Packet) -> None:
        """Fold in one decoded packet."""
        now_mono, now_unix = time.monotonic(), time.time()
        with self._lock:
            self.last_rx_mono = now_mono
            if isinstance(pkt, Sip):
                self.last_sip_mono = now_mono
                self._on_sip(pkt, now_unix)
            elif isinstance(pkt, ArmPacket):
                self._arm = pkt
            elif isinstance(pkt, ArmInfo):
                self._on_arm_info(pkt)
            elif isinstance(pkt, GripperPacket):
                self._gripper = pkt
            elif isinstance(pkt, ConfigPacket):
                self.config = pkt

    def _on_sip(self, sip: Sip, now_unix: float) -> None:
        self._pose = self._odometry.update(sip)
        for reading in sip.sonar:
            if reading.number < SONAR_SLOTS:
                mm = reading.range_raw * self._cfg.params.range_conv_mm
                self._sonar_m[reading.number] = mm / 1000
        self._sip, self._sip_unix = sip, now_unix
        self.sip_event.set()

    def _on_arm_info(self, info: ArmInfo) -> None:
        self.arm_info = info
        if len(info.joints) >= 5:
            cfg = self._cfg
            self.calibration = arm_calibration(info, cfg.joint_signs, cfg.joint_offsets_rad)
        else:
            self.calibration = None
        self.arm_info_event.set()

    @property
    def gripper_info(self) -> JointInfo | None:
        """ARMINFO parameters of the fingers (joint 6), if the arm reported them."""
        info = self.arm_info
        return info.joints[5] if info is not None and len(info.joints) >= 6 else None

    @property
    def arm(self) -> ArmPacket | None:
        """Latest ARMpac."""
        return self._arm

    def _gripper_reading(self) -> tuple[float, GripperState]:
        if self._cfg.gripper == "paddle":
            bits = self._sip.grip_state if self._sip is not None else 0
            return _paddle_state(bits)
        info, arm = self.gripper_info, self._arm
        if info is None or arm is None:
            return 0.0, "unknown"
        fraction = gripper_open_fraction(arm.positions[5], info)
        if arm.joint_moving(6):
            return fraction, "moving"
        return fraction, "open" if fraction >= 0.5 else "closed"

    def observation(
        self, *, connected: bool, arm_settled: bool, counters: tuple[int, int, int]
    ) -> RobotObservation:
        """Snapshot; counters = (base_watchdog_trips, reconnects, rx_bad_packets)."""
        with self._lock:
            sip, arm, cal = self._sip, self._arm, self.calibration
            p = self._cfg.params
            v, w, left, right = sip_velocities(sip, p) if sip else (0.0, 0.0, 0.0, 0.0)
            ticks = arm.positions if arm else (0,) * 6
            joints = (
                tuple(c.ticks_to_rad(t) for c, t in zip(cal, ticks, strict=False))
                if cal
                else (0.0,) * 5
            )
            moving = tuple(arm.joint_moving(j) for j in range(1, 6)) if arm else (False,) * 5
            fraction, gstate = self._gripper_reading()
            sync = self.sync
            return RobotObservation(
                t=time.time(), t_state=self._sip_unix, connected=connected,
                x_m=self._pose[0], y_m=self._pose[1], theta_rad=self._pose[2],
                v_mps=v, omega_radps=w, left_mps=left, right_mps=right,
                battery_v=sip_battery_v(sip) if sip else 0.0,
                motors_enabled=bool(sip and sip.motors_enabled),
                stalled=bool(sip and sip.stall_bumpers & 0x0101),
                sonar_m=tuple(self._sonar_m), joints_rad=joints, joints_moving=moving,
                arm_ticks=tuple(ticks), arm_power=bool(arm and arm.power),
                arm_connected=bool(arm and arm.connected),
                arm_ready=bool(arm and arm.power and arm_settled),
                gripper_open_fraction=fraction, gripper_state=gstate,
                grip_state_bits=sip.grip_state if sip else 0,
                base_watchdog_trips=counters[0], reconnects=counters[1],
                rx_bad_packets=counters[2] + self.decode_errors,
                robot_name=sync.name if sync else "", robot_subclass=sync.subclass if sync else "",
            )  # fmt: skip


def _paddle_state(bits: int) -> tuple[float, GripperState]:
    """Opening and state of the paddle gripper from the GRIP_STATE byte (spec §7)."""
    is_open, is_closed = bool(bits & 0x01), bool(bits & 0x02)
    if bits & 0x04:
        return 0.5, "moving"
    if is_open and not is_closed:
        return 1.0, "open"
    if is_closed and not is_open:
        return 0.0, "closed"
    return 0.5, "unknown"
