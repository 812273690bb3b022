"""Transmit scheduling: pace writes to the link's byte rate and keep only the newest setpoints.

A 9600-baud link carries about 960 bytes/s. Writing faster only queues bytes in buffers, so a
command would reach the robot late and stale. Instead, each setpoint has a key (e.g. arm joint 3,
base velocity); a newer frame for a key that is still waiting replaces the old one in place,
and frames leave no faster than the token bucket allows. One-shot commands (ENABLE, STOP, ...)
have no key and are never merged; urgent ones jump the queue. Pure: the caller passes the time.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable
from dataclasses import dataclass

# Bytes the bucket may hold: two ARM_POS/VEL packets. One would keep the short-term rate at the
# limit, but every late wake-up of the writer thread would then be link time lost for good; two
# let it catch up, while the bytes sent by time t never exceed 18 + rate * t.
DEFAULT_BURST_BYTES = 18


@dataclass
class _Entry:
    frame: bytes
    key: Hashable | None


class TxScheduler:
    """FIFO of frames with per-key coalescing and a byte-rate limit (None: no limit)."""

    def __init__(
        self, bytes_per_sec: float | None, *, burst_bytes: int = DEFAULT_BURST_BYTES
    ) -> None:
        """Start empty, with a full bucket."""
        self.rate = bytes_per_sec
        self.burst = float(burst_bytes)
        self._tokens = self.burst
        self._t: float | None = None
        self._queue: deque[_Entry] = deque()
        self._by_key: dict[Hashable, _Entry] = {}
        self.replaced = 0

    def __len__(self) -> int:
        return len(self._queue)

    def submit(self, frame: bytes, *, key: Hashable | None = None, urgent: bool = False) -> None:
        """Queue a frame; with a key, replace a waiting frame of the same key instead."""
        if key is not None and key in self._by_key:
            self._by_key[key].frame = frame
            self.replaced += 1
            return
        entry = _Entry(frame, key)
        if urgent:
            self._queue.appendleft(entry)
        else:
            self._queue.append(entry)
        if key is not None:
            self._by_key[key] = entry

    def cancel(self, group: str) -> int:
        """Drop waiting frames whose key is a tuple starting with `group`; returns how many."""
        keep = [e for e in self._queue if not _in_group(e.key, group)]
        dropped = len(self._queue) - len(keep)
        self._queue = deque(keep)
        self._by_key = {e.key: e for e in keep if e.key is not None}
        return dropped

    def clear(self) -> None:
        """Drop everything waiting (the link went away)."""
        self._queue.clear()
        self._by_key.clear()

    def _refill(self, now_secs: float) -> None:
        if self.rate is not None and self._t is not None:
            self._tokens = min(self.burst, self._tokens + (now_secs - self._t) * self.rate)
        self._t = now_secs

    def pop(self, now_secs: float) -> bytes | float | None:
        """The next frame if it may go now, else seconds to wait; None when nothing waits."""
        self._refill(now_secs)
        if not self._queue:
            return None
        entry = self._queue[0]
        need = min(len(entry.frame), self.burst)
        if self.rate is not None and self._tokens < need:
            return (need - self._tokens) / self.rate
        self._queue.popleft()
        if entry.key is not None:
            del self._by_key[entry.key]
        if self.rate is not None:
            # Frames longer than the burst leave the bucket in debt, repaid before the next one.
            self._tokens -= len(entry.frame)
        return entry.frame


def _in_group(key: Hashable | None, group: str) -> bool:
    return isinstance(key, tuple) and bool(key) and key[0] == group
