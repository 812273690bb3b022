"""Byte-level helpers of the simulator's link: a rate limiter and the fault injector."""

from __future__ import annotations

import math
import random

from services.robot.config import SimFaults


class ByteLine:
    """A serial line of `rate` bytes/s: no byte passes sooner than it would on the wire.

    While bytes queue up (the last `take` did not drain them), departures follow the line's
    own schedule, so a late wake-up of the loop costs no capacity; an idle line saves up only
    `idle_credit_bytes`. None = no limit.
    """

    def __init__(self, rate_bytes_per_sec: float | None, *, idle_credit_bytes: float = 2.0) -> None:
        """A free line."""
        self.rate = rate_bytes_per_sec
        self._credit_secs = 0.0 if self.rate is None else idle_credit_bytes / self.rate
        self._free_at = -math.inf
        self._backlog = False

    def _start(self, now_secs: float) -> float:
        if self._backlog:
            return self._free_at
        return max(self._free_at, now_secs - self._credit_secs)

    def allowance(self, now_secs: float) -> float:
        """Bytes that may pass now."""
        if self.rate is None:
            return math.inf
        return (now_secs - self._start(now_secs)) * self.rate

    def wait_secs(self, now_secs: float, n: float) -> float:
        """Seconds until `n` bytes may pass."""
        if self.rate is None:
            return 0.0
        return max(0.0, self._start(now_secs) + n / self.rate - now_secs)

    def take(self, n: int, now_secs: float, *, drained: bool) -> None:
        """Account for `n` bytes that passed; `drained`: nothing more is waiting."""
        if self.rate is not None:
            self._free_at = self._start(now_secs) + n / self.rate
            self._backlog = not drained


class FaultInjector:
    """Turns each outgoing packet into the chunks actually written (spec faults, seeded)."""

    def __init__(self, faults: SimFaults, rng: random.Random) -> None:
        """Faults from the configuration; they can be changed later through `faults`."""
        self.faults = faults
        self._rng = rng
        self.count = 0
        self.injected = {"garbage": 0, "corrupt": 0, "truncate": 0}

    def _every(self, n: int) -> bool:
        return n > 0 and self.count % n == 0

    def apply(self, packet: bytes) -> list[bytes]:
        """The packet, maybe corrupted or truncated, maybe followed by garbage."""
        self.count += 1
        f = self.faults
        out = packet
        if self._every(f.corrupt_every_n):
            out = out[:-1] + bytes([out[-1] ^ 0x5A])
            self.injected["corrupt"] += 1
        elif self._every(f.truncate_every_n):
            out = out[: self._rng.randint(3, len(out) - 1)]
            self.injected["truncate"] += 1
        chunks = [out]
        if self._every(f.garbage_every_n):
            n = self._rng.randint(1, f.garbage_max_bytes)
            chunks.append(bytes(self._rng.randrange(256) for _ in range(n)))
            self.injected["garbage"] += 1
        return chunks
