"""Robot state folded from decoded packets into a `RobotObservation` (thread-safe).

Keeps the odometry (15-bit unwrap), the sonar table (a SIP carries only changed readings), the
arm positions with the ARMINFO calibration, the gripper state, and the model whose factors
convert the robot's units. A session starts from nothing the previous one said: the robot at
the other end may be another one. Shared by the serial driver and the in-process simulator.
"""

from __future__ import annotations

import logging
import math
import threading
import time

from services.robot.config import PioneerConfig
from services.robot.interface import GripperState, RobotObservation
from services.robot.protocol.armpac import ArmInfo, ArmPacket, JointInfo
from services.robot.protocol.configpac import ConfigPacket
from services.robot.protocol.models import MODELS, ModelChoice, RobotParams, choose_model
from services.robot.protocol.packets import GripperPacket, Packet, Sip, SyncReply
from services.robot.protocol.units import (
    JointCalibration,
    Odometry,
    arm_calibration,
    gripper_open_fraction,
    sip_battery_v,
    sip_velocities,
)

log = logging.getLogger(__name__)

SONAR_SLOTS = 16


class StateTracker:
    """Latest robot state; `on_packet` from the reader thread, `observation` from anyone."""

    def __init__(self, cfg: PioneerConfig) -> None:
        """Empty state: no session, no SIP, no arm information yet."""
        self._cfg = cfg
        self._lock = threading.Lock()
        self.sip_event = threading.Event()
        self.arm_info_event = threading.Event()
        self.config_event = threading.Event()
        self.sync: SyncReply | None = None
        self.model: ModelChoice | None = None
        self.params: RobotParams = cfg.params.apply(MODELS[cfg.fallback_model])
        self.last_rx_mono = -math.inf
        self.last_sip_mono = -math.inf
        self.decode_errors = 0
        self._forget()

    def _forget(self) -> None:
        """Drop everything a robot said: packets, arm description, CONFIGpac, pose, sonar."""
        self.arm_info: ArmInfo | None = None
        self.calibration: tuple[JointCalibration, ...] | None = None
        self.config: ConfigPacket | None = None
        self._sip: Sip | None = None
        self._sip_unix: float | None = None
        self._pose = (0.0, 0.0, 0.0)
        self._sonar_raw: list[int | None] = [None] * SONAR_SLOTS
        self._arm: ArmPacket | None = None
        self._gripper: GripperPacket | None = None
        self._odometry = Odometry(self.params)
        self.sip_event.clear()
        self.arm_info_event.clear()
        self.config_event.clear()

    def begin_session(self, sync: SyncReply) -> None:
        """A new session after SYNC2: forget the previous robot, choose the model from SYNC2."""
        with self._lock:
            self._forget()
            self.sync = sync
            self._choose_model()
            self.last_rx_mono = self.last_sip_mono = time.monotonic()

    def _choose_model(self) -> ModelChoice:
        cfg = self._cfg
        choice = choose_model(
            self.sync.subclass if self.sync is not None else "",
            self.config.subtype if self.config is not None else None,
            forced=cfg.model,
            fallback=cfg.fallback_model,
            overrides=cfg.params,
        )
        self.model, self.params = choice, choice.params
        self._odometry.params = choice.params
        return choice

    def on_packet(self, pkt: Packet) -> None:
        """Fold in one decoded packet."""
        now_mono, now_unix = time.monotonic(), time.time()
        # (what CONFIGpac names, the model before, the model now) when the model changed.
        changed: tuple[str | None, str, str] | None = None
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
                before = self.model.model if self.model is not None else ""
                self.config = pkt
                after = self._choose_model().model
                if before and before != after:
                    changed = (pkt.subtype, before, after)
                self.config_event.set()
        if changed is not None:
            named, before, after = changed
            log.warning(
                "CONFIGpac names %r: converting with %s's factors, not %s's", named, after, before
            )

    def _on_sip(self, sip: Sip, now_unix: float) -> None:
        self._pose = self._odometry.update(sip)
        for reading in sip.sonar:
            if reading.number < SONAR_SLOTS:
                self._sonar_raw[reading.number] = reading.range_raw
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

    @property
    def has_arm(self) -> bool:
        """This session's ARMINFO described a Pioneer Arm (five joints or more)."""
        return self.calibration is not None

    @property
    def has_gripper(self) -> bool | None:
        """The configured gripper is there; None while the robot has not said.

        The arm's fingers are ARMINFO's joint 6; the paddle gripper is CONFIGpac's HasGripper.
        """
        if self._cfg.gripper == "arm":
            return self.gripper_info is not None
        has = self.config.has_gripper if self.config is not None else None
        return None if has is None else has != 0

    def describe(self) -> str:
        """This session's robot in a line: the model and why, the arm, the gripper."""
        with self._lock:
            model, has_arm, has_gripper = self.model, self.has_arm, self.has_gripper
        if model is None:
            return "no session yet"
        named = " / ".join(model.named) or "nothing"
        why = {"robot": "", "config": "robot.model; ", "fallback": "fallback; "}
        extra = f", overridden: {', '.join(model.overridden)}" if model.overridden else ""
        gripper = {True: "yes", False: "none", None: "not said"}[has_gripper]
        return (
            f"model {model.model} ({why[model.source]}the robot says {named}{extra}), "
            f"arm: {'yes' if has_arm else 'none'}, {self._cfg.gripper} gripper: {gripper}"
        )

    def _gripper_reading(self) -> tuple[float, GripperState]:
        if self._cfg.gripper == "paddle":
            if self.has_gripper is False:
                return 0.0, "unknown"
            bits = self._sip.grip_state if self._sip is not None else 0
            return _paddle_state(bits)
        info, arm = self.gripper_info, self._arm
        if info is None or arm is None:
            return 0.0, "unknown"
        fraction = gripper_open_fraction(arm.positions[5], info)
        if arm.joint_moving(6):
            return fraction, "moving"
        return fraction, "open" if fraction >= 0.5 else "closed"

    def _joints(self) -> tuple[tuple[float, ...], tuple[bool, ...], tuple[int, ...]]:
        """(angles of joints 1-5, their motion bits, ticks of joints 1-6); zeros without an arm."""
        arm, cal = self._arm, self.calibration
        if arm is None or cal is None:
            return (0.0,) * 5, (False,) * 5, (0,) * 6
        joints = tuple(c.ticks_to_rad(t) for c, t in zip(cal, arm.positions, strict=False))
        moving = tuple(arm.joint_moving(j) for j in range(1, 6))
        return joints, moving, tuple(arm.positions)

    def observation(
        self, *, connected: bool, arm_settled: bool, counters: tuple[int, int, int]
    ) -> RobotObservation:
        """Snapshot; counters = (base_watchdog_trips, reconnects, rx_bad_packets)."""
        with self._lock:
            sip, arm, sync, model = self._sip, self._arm, self.sync, self.model
            v, w, left, right = sip_velocities(sip, self.params) if sip else (0.0, 0.0, 0.0, 0.0)
            joints, moving, ticks = self._joints()
            fraction, gstate = self._gripper_reading()
            range_mm = self.params.range_conv_mm
            return RobotObservation(
                t=time.time(),
                t_state=self._sip_unix,
                connected=connected,
                x_m=self._pose[0],
                y_m=self._pose[1],
                theta_rad=self._pose[2],
                v_mps=v,
                omega_radps=w,
                left_mps=left,
                right_mps=right,
                battery_v=sip_battery_v(sip) if sip else 0.0,
                motors_enabled=bool(sip and sip.motors_enabled),
                stalled=bool(sip and sip.stall_bumpers & 0x0101),
                sonar_m=tuple(None if r is None else r * range_mm / 1000 for r in self._sonar_raw),
                joints_rad=joints,
                joints_moving=moving,
                arm_ticks=ticks,
                arm_power=bool(arm and arm.power),
                arm_connected=bool(arm and arm.connected),
                arm_ready=bool(arm and arm.power and arm_settled),
                gripper_open_fraction=fraction,
                gripper_state=gstate,
                grip_state_bits=sip.grip_state if sip else 0,
                base_watchdog_trips=counters[0],
                reconnects=counters[1],
                rx_bad_packets=counters[2] + self.decode_errors,
                robot_name=sync.name if sync else "",
                robot_subclass=sync.subclass if sync else "",
                robot_model=model.model if model else "",
                model_source=model.source if model else "",
                has_arm=self.has_arm,
                has_gripper=self.has_gripper,
            )


def _paddle_state(bits: int) -> tuple[float, GripperState]:
    """Opening and state of the paddle gripper from the GRIP_STATE byte (docs/arcos.md §7)."""
    is_open, is_closed = bool(bits & 0x01), bool(bits & 0x02)
    if bits & 0x04:
        return 0.5, "moving"
    if is_open and not is_closed:
        return 1.0, "open"
    if is_closed and not is_open:
        return 0.0, "closed"
    return 0.5, "unknown"
