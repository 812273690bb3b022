"""The byte link to the robot: pyserial port, reader thread, packet protocol and paced writer.

The port comes from `serial.serial_for_url`, so one code path serves ``/dev/ttyUSB0``,
``socket://host:8101``, a pty and ``loop://``. Packets are parsed in `ArcosProtocol`, a
`serial.threaded.Protocol` (``data_received`` -> ``handle_packet``), apart from the reader
thread that only moves bytes. Writes go through a `TxScheduler` in a writer thread.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Hashable

import serial
import serial.threaded

from services.robot.driver.txsched import TxScheduler
from services.robot.protocol.receiver import PacketReceiver

PacketHandler = Callable[[bytes], None]
LossHandler = Callable[[str], None]
# Read timeout of the port: bounds how long stopping the reader takes.
READ_TIMEOUT_SECS = 0.05
# Most bytes gathered before handing them to the protocol.
READ_CHUNK = 4096


class Link(ABC):
    """A packet link: frames out (paced, coalesced by key), packet bodies in."""

    last_tx_secs: float = 0.0
    bytes_written: int = 0

    @abstractmethod
    def open(self, on_packet: PacketHandler, on_lost: LossHandler) -> None:
        """Open the link; `on_packet(body)` per good packet, `on_lost(reason)` once on failure.

        Raises:
            ConnectionError: if the link cannot be opened; the message names the URL.
        """

    @abstractmethod
    def send(self, frame: bytes, *, key: Hashable | None = None, urgent: bool = False) -> None:
        """Queue one framed packet (see `TxScheduler.submit`)."""

    @abstractmethod
    def cancel(self, group: str) -> None:
        """Drop queued frames of a key group ("base", "arm")."""

    @abstractmethod
    def flush(self, timeout_secs: float) -> bool:
        """Wait until every queued frame was written; False on timeout."""

    @abstractmethod
    def close(self) -> None:
        """Close the link; no `on_lost` call results from this."""

    @abstractmethod
    def rx_errors(self) -> int:
        """Packets dropped by the receiver (bad checksum or count, gap)."""

    @property
    @abstractmethod
    def description(self) -> str:
        """Where the link goes, for messages."""


class ArcosProtocol(serial.threaded.Protocol):  # type: ignore[misc]
    """Byte stream -> packet bodies, with the receiver state machine of docs/arcos.md §1.4."""

    def __init__(self, on_packet: PacketHandler, on_lost: LossHandler) -> None:
        """Handlers get packet bodies and a loss reason."""
        self.receiver = PacketReceiver()
        self.transport: object | None = None
        self._on_packet = on_packet
        self._on_lost = on_lost

    def connection_made(self, transport: object) -> None:
        """Remember the reader thread and start from a clean receiver."""
        self.transport = transport
        self.receiver.reset()

    def data_received(self, data: bytes) -> None:
        """Feed bytes to the state machine; complete packets go to `handle_packet`."""
        for body in self.receiver.feed(bytes(data), time.monotonic()):
            self.handle_packet(body)

    def idle(self) -> None:
        """No byte came for a read timeout: let the inter-byte gap rule drop a stalled packet."""
        self.data_received(b"")

    def handle_packet(self, packet: bytes) -> None:
        """One good packet body (ID + payload)."""
        self._on_packet(packet)

    def connection_lost(self, exc: BaseException | None) -> None:
        """Report an unexpected end of the stream (None = we closed it ourselves)."""
        self.transport = None
        if exc is not None:
            self._on_lost(f"link lost: {exc}")


class ReaderThread(threading.Thread):
    """Moves bytes from the port to a protocol, like pyserial's ReaderThread but stops fast."""

    def __init__(self, port: serial.SerialBase, protocol: ArcosProtocol) -> None:
        """Reads `port` (with a short timeout) until `stop()`."""
        super().__init__(name="arcos-reader", daemon=True)
        self.port = port
        self.protocol = protocol
        self.alive = True

    def run(self) -> None:
        """Read loop; ends on `stop()` or on a port error, reported as connection lost."""
        self.protocol.connection_made(self)
        error: BaseException | None = None
        while self.alive:
            try:
                data = self.port.read(1)
                while data and len(data) < READ_CHUNK and (n := self.port.in_waiting):
                    data += self.port.read(min(n, READ_CHUNK))
            except (serial.SerialException, OSError, TypeError) as exc:
                # TypeError: pyserial's posix read on a port closed under it.
                error = exc
                break
            if data:
                self.protocol.data_received(data)
            else:
                self.protocol.idle()
        self.protocol.connection_lost(error if self.alive else None)

    def stop(self) -> None:
        """Stop reading and wait for the thread."""
        self.alive = False
        if self is not threading.current_thread():
            self.join(timeout=1.0)


class SerialLink(Link):
    """`serial_for_url` port + `ReaderThread` + `ArcosProtocol` + paced writer thread."""

    def __init__(self, url: str, *, baud: int, pace_bytes_per_sec: float | None) -> None:
        """Nothing is opened until `open()`.

        Args:
            url: pyserial URL or device path.
            baud: line speed (ignored by socket:// and loop://).
            pace_bytes_per_sec: write no faster than this (baud/10 models the wire); None: no
                pacing.
        """
        self.url = url
        self.baud = baud
        self.pace = pace_bytes_per_sec
        self._cond = threading.Condition()
        self._sched = TxScheduler(pace_bytes_per_sec)
        self._port: serial.SerialBase | None = None
        self._reader: ReaderThread | None = None
        self._writer: threading.Thread | None = None
        self._protocol: ArcosProtocol | None = None
        self._closing = False
        self._inflight = False
        self._lost_reported = False
        self._on_lost: LossHandler = lambda _reason: None
        self.frames_written = 0

    @property
    def description(self) -> str:
        """The URL."""
        return self.url

    def open(self, on_packet: PacketHandler, on_lost: LossHandler) -> None:
        """Open the port, flush stale input and start the reader and writer threads."""
        try:
            port = serial.serial_for_url(self.url, baudrate=self.baud, timeout=READ_TIMEOUT_SECS)
            port.reset_input_buffer()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise ConnectionError(f"cannot open {self.url}: {exc}") from exc
        self._port = port
        self._on_lost = on_lost
        self._protocol = ArcosProtocol(on_packet, self._report_lost)
        self._reader = ReaderThread(port, self._protocol)
        self._writer = threading.Thread(target=self._write_loop, name="arcos-writer", daemon=True)
        self._reader.start()
        self._writer.start()

    def _report_lost(self, reason: str) -> None:
        if not self._closing and not self._lost_reported:
            self._lost_reported = True
            self._on_lost(reason)

    def send(self, frame: bytes, *, key: Hashable | None = None, urgent: bool = False) -> None:
        """Queue a frame for the writer thread."""
        with self._cond:
            self._sched.submit(frame, key=key, urgent=urgent)
            self._cond.notify_all()

    def cancel(self, group: str) -> None:
        """Drop queued frames of a key group."""
        with self._cond:
            self._sched.cancel(group)

    def flush(self, timeout_secs: float) -> bool:
        """Wait for the queue to drain."""
        end = time.monotonic() + timeout_secs
        with self._cond:
            while (len(self._sched) or self._inflight) and not self._lost_reported:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return not self._lost_reported

    def _next_frame(self) -> bytes | None:
        """Block until a frame may be written; None when closing."""
        with self._cond:
            while not self._closing:
                got = self._sched.pop(time.monotonic())
                if isinstance(got, bytes):
                    self._inflight = True
                    return got
                self._cond.wait(0.1 if got is None else got)
        return None

    def _write_loop(self) -> None:
        while (data := self._next_frame()) is not None:
            try:
                assert self._port is not None
                self._port.write(data)
            except (serial.SerialException, OSError) as exc:
                self._report_lost(f"write failed: {exc}")
                return
            finally:
                with self._cond:
                    self._inflight = False
                    self._cond.notify_all()
            self.bytes_written += len(data)
            self.frames_written += 1
            self.last_tx_secs = time.monotonic()

    def close(self) -> None:
        """Stop both threads and close the port."""
        with self._cond:
            self._closing = True
            self._sched.clear()
            self._cond.notify_all()
        if self._reader is not None:
            self._reader.stop()
        if self._writer is not None and self._writer is not threading.current_thread():
            self._writer.join(timeout=1.0)
        if self._port is not None:
            self._port.close()

    def rx_errors(self) -> int:
        """Bad packets seen by the receiver."""
        if self._protocol is None:
            return 0
        s = self._protocol.receiver.stats
        return s.checksum_errors + s.bad_counts + s.gap_drops
