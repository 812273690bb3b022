"""The driver's clocks: the base command watchdog, the reconnect back-off, a log throttle.

Pure: every method takes the time it is called at, so the tests drive them with numbers.
"""

from __future__ import annotations

import logging
import math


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
