"""Rerun logging that never waits: log calls go through a bounded inbox to one logging thread.

The SDK buffers what a sink cannot take yet (a viewer that is away or slow, a slow disk) up to a
byte quota, and then blocks the thread that logs (measured with SDK 0.41 and no viewer listening:
about 0.4 GB of 640x480 images, then ``log`` waited for good). A service must not stall its
frame loop, its subscriber or its query workers on that, so :class:`BoundedRecording` queues each
call (the archetype built by the caller, the caller's timeline settings with it) and its thread
makes the SDK calls; when the queue is full the oldest call is dropped and counted, since the
newest frame, pose or event is the one worth showing. Its :meth:`stats` goes in health replies.
"""

from __future__ import annotations

import atexit
import threading
from dataclasses import dataclass
from typing import Any, Protocol, overload

from shared.inbox import Inbox
from shared.messages.common import BufferStats

#: Log calls waiting for the SDK, at most; a few seconds of what any service logs.
LOG_CALLS = 256
#: How long the exit waits for queued calls to reach the SDK, seconds.
EXIT_DRAIN_SECS = 2.0

#: One timeline setting as ``set_time`` takes it: (timeline, ((keyword, value),)).
TimeSetting = tuple[str, tuple[tuple[str, Any], ...]]


class Recording(Protocol):
    """What the services' Rerun views call: a recording stream or a :class:`BoundedRecording`."""

    @overload
    def set_time(self, timeline: str, *, sequence: int) -> None: ...
    @overload
    def set_time(self, timeline: str, *, duration: float) -> None: ...
    @overload
    def set_time(self, timeline: str, *, timestamp: float) -> None: ...

    def log(
        self,
        entity_path: str,
        entity: Any,
        *extra: Any,
        static: bool = False,
        strict: bool | None = None,
    ) -> None:
        """Log ``entity`` at ``entity_path``."""


class Stream(Recording, Protocol):
    """What :class:`BoundedRecording` needs of the SDK's recording stream besides that."""

    def reset_time(self) -> None:
        """Clear the calling thread's timeline settings."""

    def flush(self) -> None:
        """Hand everything logged so far to the sink."""


@dataclass(frozen=True)
class _Call:
    times: tuple[TimeSetting, ...]
    args: tuple[Any, ...]
    static: bool
    strict: bool | None


class BoundedRecording:
    """A recording stream's ``set_time``/``log`` that queue instead of waiting on the SDK."""

    def __init__(self, stream: Stream, *, capacity: int = LOG_CALLS, name: str = "rerun") -> None:
        """Log into ``stream`` from a thread of its own, through ``capacity`` queued calls."""
        self.stream = stream
        self._local = threading.local()
        self._applied: tuple[TimeSetting, ...] | None = None
        self._inbox: Inbox[_Call] = Inbox(name, self._apply, capacity=capacity, drops="oldest")
        atexit.register(self.close, drain_secs=EXIT_DRAIN_SECS)

    @overload
    def set_time(self, timeline: str, *, sequence: int) -> None: ...
    @overload
    def set_time(self, timeline: str, *, duration: float) -> None: ...
    @overload
    def set_time(self, timeline: str, *, timestamp: float) -> None: ...
    def set_time(
        self,
        timeline: str,
        *,
        sequence: int | None = None,
        duration: float | None = None,
        timestamp: float | None = None,
    ) -> None:
        """Set the calling thread's time on ``timeline`` for its next log calls."""
        when = {"sequence": sequence, "duration": duration, "timestamp": timestamp}
        self._times()[timeline] = tuple((k, v) for k, v in when.items() if v is not None)

    def reset_time(self) -> None:
        """Clear the calling thread's timeline settings."""
        self._times().clear()

    def log(
        self,
        entity_path: str,
        entity: Any,
        *extra: Any,
        static: bool = False,
        strict: bool | None = None,
    ) -> None:
        """Queue one log call at the calling thread's times; never waits."""
        times = tuple(sorted(self._times().items()))
        self._inbox.offer(_Call(times, (entity_path, entity, *extra), static, strict))

    def stats(self) -> BufferStats:
        """What the queue holds and dropped, for a health reply."""
        return self._inbox.stats()

    def flush(self, *, timeout_secs: float = 10.0) -> bool:
        """Wait for the queued calls to reach the SDK, then flush it; False when time ran out."""
        idle = self._inbox.wait_idle(timeout_secs=timeout_secs)
        if idle:
            self.stream.flush()
        return idle

    def close(self, *, drain_secs: float = 0.0) -> None:
        """Stop the logging thread, handing the SDK what it can within ``drain_secs``."""
        atexit.unregister(self.close)
        self._inbox.close(drain_secs=drain_secs)

    def _times(self) -> dict[str, tuple[tuple[str, Any], ...]]:
        times: dict[str, tuple[tuple[str, Any], ...]] | None = getattr(self._local, "times", None)
        if times is None:
            times = self._local.times = {}
        return times

    def _apply(self, call: _Call) -> None:
        # Every SDK call is made on this one thread, whose timeline settings are the SDK's; each
        # call carries its producer's, set again only when they differ from the last call's.
        if call.times != self._applied:
            self.stream.reset_time()
            for timeline, when in call.times:
                self.stream.set_time(timeline, **dict(when))
            self._applied = call.times
        self.stream.log(*call.args, static=call.static, strict=call.strict)
