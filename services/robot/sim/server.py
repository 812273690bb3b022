"""Serve the simulated robot in real time behind a TCP port or a pty, speaking ARCOS bytes.

One thread owns the `SimPioneer`, the socket/pty (`SimPort`, sim/port.py) and the byte queues.
It can throttle both directions to a byte rate (960 bytes/s models 9600 baud), delay every
answer (a slow robot) and inject link faults (garbage, bad checksums, truncated packets, a drop
mid-packet, a reset). Over TCP one client is served at a time; a new connection replaces the old
one, like plugging a new cable into a robot whose session may still be open.
"""

from __future__ import annotations

import random
import selectors
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Literal

from services.robot.config import SimConfig
from services.robot.protocol.arcos import frame
from services.robot.protocol.receiver import PacketReceiver
from services.robot.sim.controller import SimPioneer
from services.robot.sim.line import ByteLine, FaultInjector
from services.robot.sim.port import SimPort
from services.robot.sim.world import World

DEFAULT_PORT = 8101
# Longest the loop sleeps, seconds; bounds the reaction time to stop and fault requests.
MAX_IDLE_SECS = 0.02
# Outgoing packets kept while the client does not read.
OUT_QUEUE_PACKETS = 1000
# Most bytes read at once.
READ_CHUNK = 4096
# A throttled line is served in chunks of this many bytes (8.3 ms at 9600 baud).
LINE_CHUNK = 8


class SimulatorServer:
    """A `SimPioneer` served over TCP (port 0 = a free port) or a pty."""

    def __init__(
        self,
        cfg: SimConfig | None = None,
        *,
        transport: Literal["tcp", "pty"] = "tcp",
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
    ) -> None:
        """Bind the TCP port or create the pty now, so `url` is known before `start()`."""
        # Hold this lock to read or change `sim` from another thread.
        self.lock = threading.RLock()
        self.transport = transport
        self._sel = selectors.DefaultSelector()
        self._rx = PacketReceiver(gap_secs=None)
        # Bounded: with nobody listening, old bytes fall off as they would on a wire.
        self._out: deque[tuple[float, bytes]] = deque(maxlen=OUT_QUEUE_PACKETS)
        self._plug(cfg or SimConfig())
        self._requests: deque[Callable[[], None]] = deque()
        self._silent_until = 0.0
        self._drop_after_half = False
        self._silence_secs = 1.5
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = time.monotonic()
        self.bytes_in = 0
        self.bytes_out = 0
        self.connections = 0
        self._port = SimPort(self._sel, transport, host=host, port=port)
        self.url, self.host, self.port = self._port.url, self._port.host, self._port.port

    def _plug(self, cfg: SimConfig) -> None:
        """A robot at this port, powered up: its simulator, line model and link faults."""
        self.cfg, self.sim = cfg, SimPioneer(cfg)
        self._rx.reset()
        self._out.clear()
        self._pending_out = b""
        self._rx_line = ByteLine(cfg.byte_rate_limit)
        self._tx_line = ByteLine(cfg.byte_rate_limit)
        self.faults = FaultInjector(cfg.faults, random.Random(cfg.seed + 1))

    def now_secs(self) -> float:
        """Simulation time: seconds since the server was created."""
        return time.monotonic() - self._t0

    def camera_world(self) -> tuple[World, tuple[float, float, float]]:
        """What a camera on the simulated robot would see: the world and the base's true pose."""
        with self.lock:
            return self.sim.world_snapshot()

    def start(self) -> SimulatorServer:
        """Serve in a background thread (stopped by `close`)."""
        self._thread = threading.Thread(target=self.run, name="arcos-sim", daemon=True)
        self._thread.start()
        return self

    def run(
        self, duration_secs: float | None = None, stop_event: threading.Event | None = None
    ) -> None:
        """Serve until `duration_secs` passed, `stop_event` or `close()`; in this thread."""
        end = None if duration_secs is None else time.monotonic() + duration_secs
        try:
            while not self._stop.is_set() and not (stop_event and stop_event.is_set()):
                if end is not None and time.monotonic() >= end:
                    break
                self._iterate()
        finally:
            self._port.drop_client()

    def close(self) -> None:
        """Stop serving and release the port or pty."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._port.close()
        self._sel.close()

    def __enter__(self) -> SimulatorServer:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # ----- fault requests (thread-safe: run inside the loop) -----
    def drop_link(self, *, mid_packet: bool = True, silence_secs: float = 1.5) -> None:
        """Cut the link after half of the next packet (TCP: close; pty: go silent)."""
        self._requests.append(lambda: self._arm_drop(mid_packet, silence_secs))

    def go_silent(self, duration_secs: float) -> None:
        """Neither read nor write for a while, like an unplugged cable."""
        self._requests.append(lambda: self._silence(duration_secs))

    def swap_robot(self, cfg: SimConfig) -> None:
        """Plug another robot (e.g. another model) into this port or pty, waiting for SYNC0."""
        self._requests.append(lambda: self._swap(cfg))

    def _swap(self, cfg: SimConfig) -> None:
        self._plug(cfg)
        # A TCP client sees the cable pulled; on a pty the new robot answers its next PULSE
        # with a SYNC echo, as a robot that was never opened does.
        if self.transport == "tcp":
            self._port.drop_client()

    def inject_reset(self) -> None:
        """Reset the controller: send 0xFF and return to the SYNC wait state."""
        self._requests.append(lambda: self._queue(self.sim.reset(self.now_secs())))

    def _arm_drop(self, mid_packet: bool, silence_secs: float) -> None:
        self._drop_after_half = mid_packet
        self._silence_secs = silence_secs
        if not mid_packet:
            self._cut()

    def _silence(self, duration_secs: float) -> None:
        self._silent_until = self.now_secs() + duration_secs

    def _cut(self) -> None:
        if self.transport == "tcp":
            self._port.drop_client()
        else:
            self._silence(self._silence_secs)

    # ----- the loop -----
    def _iterate(self) -> None:
        now = self.now_secs()
        while self._requests:
            with self.lock:
                self._requests.popleft()()
        self._set_interest()
        events = self._sel.select(self._timeout(now))
        now = self.now_secs()
        # While "unplugged", bytes in both directions are lost, as on a cut cable.
        silent = now < self._silent_until
        with self.lock:
            for key, _ in events:
                if key.data == "accept":
                    self._accept()
                else:
                    self._read(now, discard=silent)
            for body in self.sim.advance(now):
                self._queue(body)
        if silent:
            self._out.clear()
            self._pending_out = b""
        else:
            self._write(now)

    def _timeout(self, now: float) -> float:
        wake = min(self.sim.next_cycle_secs, now + MAX_IDLE_SECS)
        if self._out:
            wake = min(wake, self._out[0][0])
        if self._pending_out or (self._out and self._out[0][0] <= now):
            wake = min(wake, now + self._tx_line.wait_secs(now, LINE_CHUNK))
        if self._rx_line.allowance(now) < 1:
            wake = min(wake, now + self._rx_line.wait_secs(now, LINE_CHUNK))
        return max(0.0, wake - now)

    def _set_interest(self) -> None:
        fileobj = self._port.data_end()
        if fileobj is None:
            return
        throttled = self._rx_line.allowance(self.now_secs()) < 1
        want = 0 if throttled else selectors.EVENT_READ
        try:
            key = self._sel.get_key(fileobj)
        except KeyError:
            key = None
        if want and key is None:
            self._sel.register(fileobj, want, "data")
        elif not want and key is not None:
            self._sel.unregister(fileobj)

    def _accept(self) -> None:
        self._port.accept()
        self.connections += 1
        self._rx.reset()
        self._pending_out = b""

    def _read(self, now: float, *, discard: bool) -> None:
        budget = int(max(1, min(self._rx_line.allowance(now), READ_CHUNK)))
        data = self._port.read(budget)
        if data is None:
            return
        self._rx_line.take(len(data), now, drained=len(data) < budget)
        self.bytes_in += len(data)
        if discard:
            self._rx.reset()
            return
        for body in self._rx.feed(data):
            for reply in self.sim.receive(body, now):
                self._queue(reply)

    def _queue(self, body: bytes) -> None:
        release = self.now_secs() + self.cfg.reply_delay_secs
        for chunk in self.faults.apply(frame(body)):
            self._out.append((release, chunk))

    def _write(self, now: float) -> None:
        while self._out and self._out[0][0] <= now and not self._pending_out:
            self._pending_out = self._out.popleft()[1]
            if self._drop_after_half:
                self._pending_out = self._pending_out[: max(1, len(self._pending_out) // 2)]
        if not self._pending_out:
            return
        n = int(min(len(self._pending_out), self._tx_line.allowance(now)))
        if n <= 0:
            return
        sent = self._port.send(self._pending_out[:n])
        self.bytes_out += sent
        self._pending_out = self._pending_out[sent:]
        self._tx_line.take(sent, now, drained=not self._pending_out and not self._out)
        if not self._pending_out and self._drop_after_half:
            self._drop_after_half = False
            self._cut()
