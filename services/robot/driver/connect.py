"""Bringing a session up after SYNC: the handshake's packet channel and the connect sequence.

OPEN, motors, limits, sonar, then CONFIG and the arm (ARMINFO, servo power) with the waits the
robot needs; the clocks that keep a session (watchdog, back-off) are in `timers`.
"""

from __future__ import annotations

import math
import queue
import threading
import time

from services.robot.config import PioneerConfig
from services.robot.driver.link import Link
from services.robot.driver.state import StateTracker
from services.robot.protocol.arcos import Cmd, command, pack_two_byte

# Wait for ARMINFO or CONFIGpac before asking again, seconds: the robot answers on its next
# cycle. ARIA waits 300 ms for ARMINFO; a robot that never answers CONFIG costs two waits, as
# ARIA carries on after about 1 s.
ARM_INFO_WAIT_SECS = 0.3
CONFIG_WAIT_SECS = 0.5
# Added to the arm's settling time for the transport's latency, seconds.
SETTLE_MARGIN_SECS = 0.1
# Slice of a blocking wait, so that disconnect() can abort a connect quickly.
WAIT_SLICE_SECS = 0.05


class HandshakeChannel:
    """`PacketChannel` over a link whose packets are routed into a queue during the handshake."""

    def __init__(self, link: Link, packets: queue.Queue[bytes], abort: threading.Event) -> None:
        """`abort` set (by disconnect) ends any wait with ConnectionError."""
        self._link = link
        self._packets = packets
        self._abort = abort

    def send(self, frame: bytes) -> None:
        """Queue one frame."""
        self._link.send(frame)

    def receive(self, timeout_secs: float) -> bytes | None:
        """Next packet body or None after the timeout."""
        end = time.monotonic() + timeout_secs
        while (left := end - time.monotonic()) > 0:
            if self._abort.is_set():
                raise ConnectionError("connect aborted: disconnect() was called")
            try:
                return self._packets.get(timeout=min(left, WAIT_SLICE_SECS))
            except queue.Empty:
                continue
        return None


def _wait(event: threading.Event, timeout_secs: float, abort: threading.Event) -> bool:
    end = time.monotonic() + timeout_secs
    while not event.is_set():
        left = end - time.monotonic()
        if left <= 0:
            return False
        if abort.is_set():
            raise ConnectionError("connect aborted: disconnect() was called")
        event.wait(min(left, WAIT_SLICE_SECS))
    return True


def _open_session(link: Link, cfg: PioneerConfig) -> None:
    """OPEN, then motors, the configured base limits, sonar, CONFIG and the arm's status."""
    accel = round(cfg.max_accel_mps2 * 1000)
    alpha = round(math.degrees(cfg.max_alpha_radps2))
    for cmd, value in (
        (Cmd.OPEN, None),
        (Cmd.STOP, None),
        (Cmd.ENABLE, 1 if cfg.enable_motors else 0),
        (Cmd.SETV, math.floor(cfg.max_speed_mps * 1000 + 1e-9)),
        (Cmd.SETA, accel),
        (Cmd.SETA, -accel),
        (Cmd.SETRV, math.floor(math.degrees(cfg.max_omega_radps) + 1e-9)),
        (Cmd.SETRA, alpha),
        (Cmd.SETRA, -alpha),
        (Cmd.SONAR, 1),
        (Cmd.CONFIG, None),
        (Cmd.ARM_STATUS, 2),
        (Cmd.ARM_INFO, None),
    ):
        link.send(command(cmd, value))


def _bring_up_arm(link: Link, tracker: StateTracker, cfg: PioneerConfig) -> float:
    """Joint speeds, the idle watchdogs and power; returns the settling time to wait, seconds."""
    for joint in range(1, 7):
        link.send(command(Cmd.ARM_SPEED, pack_two_byte(joint, cfg.arm_speed_ms)))
    link.send(command(Cmd.ARM_AUTOPARK, cfg.arm_autopark_secs))
    link.send(command(Cmd.ARM_GRIPPARK, cfg.arm_grippark_secs))
    if not cfg.arm_power_on_connect:
        return 0.0
    arm = tracker.arm
    link.send(command(Cmd.ARM_POWER, 1))
    if arm is not None and arm.power:
        return 0.0
    # The robot's settling starts when POWER reaches it, not when it was queued.
    link.flush(timeout_secs=cfg.connect_timeout_secs)
    return cfg.arm_power_settle_secs + SETTLE_MARGIN_SECS


def connect_sequence(
    link: Link, tracker: StateTracker, cfg: PioneerConfig, *, abort: threading.Event
) -> float:
    """After SYNC2: open the session and bring up the arm; returns its settling time, seconds.

    Raises:
        ConnectionError: if no SIP follows OPEN within `connect_timeout_secs`.
    """
    _open_session(link, cfg)
    if not _wait(tracker.sip_event, cfg.connect_timeout_secs, abort):
        raise ConnectionError(
            f"OPEN sent to {link.description} but no SIP came within {cfg.connect_timeout_secs} s; "
            "is this an ARCOS/P2OS robot, and is the baud rate right?"
        )
    for event, ask, wait_secs in (
        (tracker.arm_info_event, Cmd.ARM_INFO, ARM_INFO_WAIT_SECS),
        (tracker.config_event, Cmd.CONFIG, CONFIG_WAIT_SECS),
    ):
        if not _wait(event, wait_secs, abort):
            link.send(command(ask))
            _wait(event, wait_secs, abort)
    if tracker.calibration is None:
        return 0.0
    return _bring_up_arm(link, tracker, cfg)
