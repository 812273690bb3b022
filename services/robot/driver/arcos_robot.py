"""`ArcosRobot`: the robot interface over any ARCOS `Link` (serial port or in-process simulator).

Connect = SYNC handshake, then `connect.connect_sequence` (OPEN, motors, limits, sonar, arm).
A supervisor thread keeps the session: PULSE inside the robot's watchdog, the base command
watchdog and deferred arm moves (`sender.CommandSender.tick`), link loss detection (no packet
for `link_timeout_secs`, a 0xFF reset notice, a port error) and reconnect with back-off; while
the link is down the observation says connected False and commands are refused. Each session
converts with the factors of the model the robot names (`models.choose_model`).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from abc import abstractmethod

from services.robot.config import PioneerConfig
from services.robot.driver.connect import HandshakeChannel, connect_sequence
from services.robot.driver.handshake import sync_handshake
from services.robot.driver.link import Link
from services.robot.driver.sender import CommandSender, Hold, NotSentError
from services.robot.driver.state import StateTracker
from services.robot.driver.timers import Backoff, LogThrottle
from services.robot.interface import (
    Action,
    DeviceNotConnectedError,
    Robot,
    RobotObservation,
    requires_connection,
)
from services.robot.protocol.arcos import Cmd, command
from services.robot.protocol.packets import ResetNotice, SyncReply, decode_packet

log = logging.getLogger(__name__)

# Supervisor period, seconds.
TICK_SECS = 0.02


class ArcosRobot(Robot):
    """Common driver logic; subclasses say which `Link` to open."""

    def __init__(self, cfg: PioneerConfig, *, name: str = "pioneer") -> None:
        """Nothing is opened until `connect()`."""
        self.cfg = cfg
        self.name = name
        self.tracker = StateTracker(cfg)
        self.sender = CommandSender(cfg, self.tracker)
        self._lock = threading.RLock()
        self._link: Link | None = None
        self._session = False
        self._up = threading.Event()
        self._lost_reason: str | None = None
        self._stop = threading.Event()
        self._supervisor: threading.Thread | None = None
        self._handshake_q: queue.Queue[bytes] | None = None
        self._backoff = Backoff(cfg.reconnect_backoff_secs, cfg.reconnect_backoff_max_secs)
        self._retry_log = LogThrottle(log, cfg.reconnect_log_interval_secs)
        self.reconnects = 0

    @abstractmethod
    def _make_link(self) -> Link:
        """A fresh, unopened link."""

    # ----- Robot interface -----
    @property
    def is_connected(self) -> bool:
        """True while the session is up and packets flow."""
        return self._up.is_set()

    def link_status(self) -> str:
        """Why the robot is not connected and what to do ('' when connected or never opened)."""
        if self._up.is_set() or not self._session:
            return ""
        return (
            f"the link to {self._where()} dropped ({self._lost_reason}); the driver reconnects by "
            f"itself (failed attempts so far: {self._backoff.attempts}); wait until "
            "get_observation().connected is True or check the cable / simulator"
        )

    def connect(self) -> None:
        """SYNC, OPEN and bring up motors, sonar and arm; a no-op when already connected."""
        with self._lock:
            if self._session:
                if not self._up.wait(self.cfg.connect_timeout_secs):
                    raise ConnectionError(f"{self.name}: {self.link_status()}")
                return
            self._stop.clear()
            self._establish()
            self._session = True
            self._supervisor = threading.Thread(
                target=self._supervise, name="arcos-supervisor", daemon=True
            )
            self._supervisor.start()

    def disconnect(self) -> None:
        """Stop the base, disable the motors, CLOSE and release the port; idempotent."""
        with self._lock:
            if not self._session:
                return
            self._session = False
            self._stop.set()
        if self._supervisor is not None and self._supervisor is not threading.current_thread():
            self._supervisor.join(timeout=self.cfg.connect_timeout_secs + 1)
        with self._lock:
            link, self._link = self._link, None
            self.sender.attach(None, why="disconnect() was called")
            if link is not None and self._up.is_set():
                self._say_goodbye(link)
            self._up.clear()
            if link is not None:
                link.close()

    def _say_goodbye(self, link: Link) -> None:
        link.cancel("base")
        link.cancel("arm")
        link.send(command(Cmd.STOP), urgent=True)
        if self.cfg.stop_on_disconnect:
            link.send(command(Cmd.ENABLE, 0))
        link.send(command(Cmd.CLOSE))
        link.flush(timeout_secs=1.0)

    def get_observation(self) -> RobotObservation:
        """Latest state; `connected` is False before connect and while the link is down."""
        bad = self._link.rx_errors() if self._link is not None else 0
        counters = (self.sender.watchdog_trips, self.reconnects, bad)
        settled = self.sender.settled(time.monotonic())
        return self.tracker.observation(
            connected=self._up.is_set(), arm_settled=settled, counters=counters
        )

    @property
    def base_watchdog_trips(self) -> int:
        """Times the base command watchdog stopped the base."""
        return self.sender.watchdog_trips

    @property
    def bytes_written(self) -> int:
        """Bytes written to the current link so far (0 without one)."""
        link = self._link
        return link.bytes_written if link is not None else 0

    def joint_limits_rad(self) -> tuple[tuple[float, float], ...]:
        """Configured limits intersected with the ARMINFO tick range."""
        return self.sender.joint_limits_rad()

    @requires_connection
    def heartbeat(self) -> None:
        """Keep the base watchdog from stopping a base that is meant to keep moving."""
        self.sender.watchdog.heartbeat(time.monotonic())

    @requires_connection
    def send_action(self, action: Action) -> Action:
        """Clamp, send, and return what was sent (see `services.robot.driver.action_frames`).

        An arm move held while the servos settle is answered once it reached the link.

        Raises:
            ValueError: for non-finite numbers or a wrong number of joints.
            DeviceUnavailableError: for a command to a device the robot says it does not have.
            DeviceNotConnectedError: when the session ended before a held move was sent.
            NotSentError: when a held move was dropped (a stop, an arm mode, no servo power).
        """
        with self._lock:
            sent, hold = self.sender.send(action)
        if hold is not None:
            self._await_held(hold)
        return sent

    def _await_held(self, hold: Hold) -> None:
        wait_secs = self.sender.settle_left_secs(time.monotonic()) + self.cfg.link_timeout_secs
        if not hold.done.wait(wait_secs):
            with self._lock:
                self.sender.drop_hold(hold, f"the arm reported no servo power in {wait_secs:.1f} s")
        if hold.dropped is None:
            return
        why = f"{self.name}: an arm move held while the servos settled was not sent: {hold.dropped}"
        if not self._up.is_set():
            raise DeviceNotConnectedError(f"{why}; {self.link_status()}")
        raise NotSentError(why)

    # ----- session -----
    def _on_body(self, body: bytes) -> None:
        """Reader thread: one packet body."""
        q = self._handshake_q
        if q is not None:
            q.put(body)
            return
        try:
            pkt = decode_packet(body)
        except ValueError:
            self.tracker.decode_errors += 1
            return
        if isinstance(pkt, ResetNotice):
            self._mark_lost("the robot controller reset (0xFF notice)")
            return
        if isinstance(pkt, SyncReply):
            # Only a robot in its SYNC wait state echoes PULSE: the session is gone.
            self._mark_lost("the robot answered like a robot waiting for SYNC (reset?)")
            return
        self.tracker.on_packet(pkt)

    def _mark_lost(self, reason: str) -> None:
        """Reader/writer thread: the link failed; the supervisor drops and reconnects."""
        self._lost_reason = reason

    def _establish(self) -> None:
        """Open a link and run the whole connect sequence; raises ConnectionError."""
        cfg = self.cfg
        link = self._make_link()
        self._lost_reason = None
        self._handshake_q = queue.Queue()
        link.open(self._on_body, self._mark_lost)
        try:
            channel = HandshakeChannel(link, self._handshake_q, self._stop)
            result = sync_handshake(
                channel, attempts=cfg.sync_attempts, step_timeout_secs=cfg.sync_timeout_secs
            )
            self.tracker.begin_session(result.reply)
            self._handshake_q = None
            settle = connect_sequence(link, self.tracker, cfg, abort=self._stop)
            if self._lost_reason is not None:
                raise ConnectionError(f"link lost while connecting: {self._lost_reason}")
        except BaseException:
            self._handshake_q = None
            link.close()
            raise
        with self._lock:
            self._link = link
            self.sender.attach(link, settle_secs=settle)
            self._up.set()
        where = f"{link.description} ({result.reply.name})"
        log.info("%s connected to %s: %s", self.name, where, self.tracker.describe())
        model = self.tracker.model
        if model is not None and model.warning is not None:
            log.warning("%s: %s", self.name, model.warning)

    def _supervise(self) -> None:
        while not self._stop.wait(TICK_SECS):
            now = time.monotonic()
            if self._up.is_set():
                reason = self._health(now)
                if reason is None:
                    self._keep(now)
                else:
                    self._drop(reason)
            elif self.cfg.reconnect and now >= self._backoff.next_at:
                self._retry()

    def _health(self, now: float) -> str | None:
        if self._lost_reason is not None:
            return self._lost_reason
        # An open robot sends a SIP every cycle; other packets do not prove the session alive.
        silent = now - self.tracker.last_sip_mono
        if silent > self.cfg.link_timeout_secs:
            return f"no SIP from the robot for {silent:.1f} s"
        return None

    def _keep(self, now: float) -> None:
        with self._lock:
            link = self._link
            if link is None:
                return
            self.sender.tick(now)
            if now - link.last_tx_secs > self._pulse_interval_secs():
                link.send(command(Cmd.PULSE), key=("pulse", 0))

    def _pulse_interval_secs(self) -> float:
        """The configured interval, shortened to a quarter of the robot's own watchdog."""
        config = self.tracker.config
        if config is None or not config.watchdog_ms:
            return self.cfg.pulse_interval_secs
        return min(self.cfg.pulse_interval_secs, config.watchdog_ms / 4000)

    def _drop(self, reason: str) -> None:
        with self._lock:
            self._up.clear()
            self._lost_reason = reason
            link = self._link
            self.sender.attach(None, why=f"the link dropped ({reason})")
        log.warning("%s: %s; reconnecting", self.name, reason)
        if link is not None:
            link.close()
        self._backoff.failed(time.monotonic(), attempt=False)

    def _retry(self) -> None:
        try:
            self._establish()
        except ConnectionError as exc:
            self._lost_reason = str(exc)
            now = time.monotonic()
            wait_secs = self._backoff.failed(now)
            attempt = f"reconnect attempt {self._backoff.attempts} to {self._where()}"
            said = f"{self.name}: {attempt} failed: {exc}; next attempt in {wait_secs:.2f} s"
            self._retry_log.warning(now, said)
            return
        log.info("%s: reconnected after %d failed attempts", self.name, self._backoff.attempts)
        self.reconnects += 1
        self._backoff.reset()
        self._retry_log.reset()

    def _where(self) -> str:
        return self._link.description if self._link is not None else self.cfg.port_url
