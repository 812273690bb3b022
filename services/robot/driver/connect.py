"""Pieces of the driver's session.

The connect sequence after SYNC, the base command watchdog, the reconnect back-off and the
handshake's packet channel.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time

from services.robot.arcos import Cmd, command, pack_two_byte
from services.robot.config import PioneerConfig
from services.robot.link import Link
from services.robot.state import StateTracker

# Wait for ARMINFO or CONFIGpac before asking again, seconds: the robot answers on its next
# cycle. ARIA waits 300 ms for ARMINFO; a robot that never answers CONFIG costs two waits, as
# ARIA carries on after about 1 s.
ARM_INFO_WAIT_SECS = 0.3
CONFIG_WAIT_SECS = 0.5
# Added to the arm's settling time for the transport's latency, seconds.
SETTLE_MARGIN_SECS = 0.1
# Slice of a blocking wait, so that disconnect() can abort a connect quickly.
WAIT_SLICE_SECS = 0.05


class BaseWatchdog:
    """Stops a moving base when commands stop coming (the commander died or lost the link)."""

    def __init__(self, timeout_secs: float) -> None:
        """Disarmed until a motion command arrives."""
        self.timeout_secs = timeout_secs
        self._armed = False
        self._last = 0.0

    def command(self, moving: bool, now_secs: float) -> None:
        """A base command: arms the watchdog when it asks for motion."""
        self._armed = moving
        self._last = now_secs

    def heartbeat(self, now_secs: float) -> None:
        """The commander is alive; motion may continue."""
        self._last = now_secs

    def disarm(self) -> None:
        """The base was told to stop."""
        self._armed = False

    def expired(self, now_secs: float) -> bool:
        """True when the base should be stopped now."""
        return self._armed and now_secs - self._last > self.timeout_secs


class Backoff:
    """Exponential back-off between reconnect attempts."""

    def __init__(self, initial_secs: float, maximum_secs: float) -> None:
        """First retry after `initial_secs`, doubling up to `maximum_secs`."""
        self._initial = initial_secs
        self._max = maximum_secs
        self._delay = initial_secs
        self.attempts = 0
        self.next_at = 0.0

    def failed(self, now_secs: float, *, attempt: bool = True) -> float:
        """An attempt failed (attempt False: the link just dropped): schedule the next one.

        Returns the wait until then, seconds; `attempts` counts the failed attempts.
        """
        wait = self._delay
        self.attempts += int(attempt)
        self.next_at = now_secs + wait
        self._delay = min(self._delay * 2, self._max)
        return wait

    def reset(self) -> None:
        """Connected again."""
        self._delay = self._initial
        self.attempts = 0
        self.next_at = 0.0


class LogThrottle:
    """Warnings of one kind at most once per interval, counting those held back in between."""

    def __init__(self, logger: logging.Logger, interval_secs: float) -> None:
        """The first warning always goes out."""
        self._log = logger
        self.interval_secs = interval_secs
        self._last = -math.inf
        self._held = 0

    def warning(self, now_secs: float, message: str) -> bool:
        """Log `message` unless the last one is too recent; True when it went out."""
        if now_secs - self._last < self.interval_secs:
            self._held += 1
            return False
        if self._held:
            message += f" ({self._held} more like it since the last message)"
        self._log.warning("%s", message)
        self._held, self._last = 0, now_secs
        return True

    def reset(self) -> None:
        """Start over: the next warning goes out."""
        self._last = -math.inf
        self._held = 0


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
        (Cmd.OPEN, None), (Cmd.STOP, None), (Cmd.ENABLE, 1 if cfg.enable_motors else 0),
        (Cmd.SETV, math.floor(cfg.max_speed_mps * 1000 + 1e-9)), (Cmd.SETA, accel),
        (Cmd.SETA, -accel), (Cmd.SETRV, math.floor(math.degrees(cfg.max_omega_radps) + 1e-9)),
        (Cmd.SETRA, alpha), (Cmd.SETRA, -alpha), (Cmd.SONAR, 1), (Cmd.CONFIG, None),
        (Cmd.ARM_STATUS, 2), (Cmd.ARM_INFO, None),
    ):  # fmt: skip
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
