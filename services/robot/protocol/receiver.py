"""Receiver state machine for ARCOS packets (docs/arcos.md §1.4), pure and byte-driven.

It hunts for ``FA FB``, reads the count, waits for the rest, checks the checksum and hands out
packet bodies. One deliberate difference from ARIA: when a checksum fails, ARIA throws away the
whole claimed packet. Here the receiver drops only the bad header and hunts again inside the
bytes, because a corrupted count byte would otherwise swallow the good packets that follow. The
checksum (1 in 65536 false match) keeps false packets out, so sync is never lost for longer
than the one bad packet.
"""

from __future__ import annotations

from dataclasses import dataclass

from services.robot.protocol.arcos import HEADER, MAX_COUNT, MIN_COUNT, checksum

# ARIA drops a packet when a gap longer than this occurs inside it (docs/arcos.md §1.4).
DEFAULT_GAP_SECS = 0.1


@dataclass
class ReceiverStats:
    """Counters a link health display or a test can read.

    Attributes:
        packets: good packets handed out.
        checksum_errors: packets dropped because the checksum did not match.
        bad_counts: headers dropped because the count byte was outside 3..249.
        gap_drops: partial packets dropped because the line went quiet inside them.
        bytes_skipped: bytes thrown away while hunting for a header.
    """

    packets: int = 0
    checksum_errors: int = 0
    bad_counts: int = 0
    gap_drops: int = 0
    bytes_skipped: int = 0


class PacketReceiver:
    """Turns a byte stream into packet bodies (ID + payload), recovering from any corruption."""

    def __init__(self, *, gap_secs: float | None = DEFAULT_GAP_SECS) -> None:
        """Create an empty receiver.

        Args:
            gap_secs: drop a partial packet when no byte arrived for this long (None: never).
                Only applies when `feed` is given timestamps.
        """
        self._buf = bytearray()
        self._gap_secs = gap_secs
        self._last_rx_secs: float | None = None
        self.stats = ReceiverStats()

    def reset(self) -> None:
        """Forget any partial packet, e.g. after the link was reopened."""
        self._buf.clear()
        self._last_rx_secs = None

    @property
    def pending_bytes(self) -> int:
        """Bytes buffered that are not yet a complete packet."""
        return len(self._buf)

    def feed(self, data: bytes, now_secs: float | None = None) -> list[bytes]:
        """Add received bytes and return the bodies of all packets completed by them.

        Args:
            data: bytes as they came off the link, in any chunking (may be empty: a clock tick).
            now_secs: monotonic receive time, used for the inter-byte gap rule.
        """
        if now_secs is not None:
            self._expire_partial(now_secs)
            if data:
                self._last_rx_secs = now_secs
        self._buf.extend(data)
        out: list[bytes] = []
        while (body := self._next_body()) is not None:
            out.append(body)
        return out

    def _expire_partial(self, now_secs: float) -> None:
        stale = (
            self._gap_secs is not None
            and self._last_rx_secs is not None
            and now_secs - self._last_rx_secs > self._gap_secs
        )
        if stale and self._buf.startswith(HEADER):
            self.stats.gap_drops += 1
            self._skip(len(HEADER))

    def _skip(self, n: int) -> None:
        self.stats.bytes_skipped += n
        del self._buf[:n]

    def _next_body(self) -> bytes | None:
        """One pass of the state machine; None when more bytes are needed."""
        buf = self._buf
        while True:
            start = buf.find(HEADER)
            if start < 0:
                # Keep a trailing 0xFA: it may be the first half of the next header.
                self._skip(len(buf) - (1 if buf.endswith(HEADER[:1]) else 0))
                return None
            if start:
                self._skip(start)
            if len(buf) < 3:
                return None
            count = buf[2]
            if not MIN_COUNT <= count <= MAX_COUNT:
                self.stats.bad_counts += 1
                self._skip(len(HEADER))
                continue
            if len(buf) < count + 3:
                return None
            body = bytes(buf[3 : count + 1])
            if buf[count + 1] << 8 | buf[count + 2] == checksum(body):
                del buf[: count + 3]
                self.stats.packets += 1
                return body
            self.stats.checksum_errors += 1
            self._skip(len(HEADER))
