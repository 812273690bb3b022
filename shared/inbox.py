"""Bounded buffers between a producer that must never wait and a consumer that may be slow.

A Zenoh subscriber's callback runs on a thread the session shares with its other subscribers and
queryables; a callback that blocks (a slow disk, a stalled Rerun sink, a long computation) holds
back everything behind it, and on a reliable (``BLOCK``) stream the router closes a link that stays
congested (about 5 s), while a best-effort (``DROP``) stream loses samples with no count of them.
So a callback only offers its sample to an :class:`Inbox`, which never waits: when full it drops
(the oldest waiting item, or the one offered) and counts it, and one worker thread of its own
hands the items to the consumer in order. Health replies report every inbox
(:class:`~shared.messages.common.BufferStats`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Literal, TypeVar

import zenoh

from shared.codec import RequestError, decode
from shared.messages.common import BufferStats

log = logging.getLogger(__name__)

T = TypeVar("T")
M = TypeVar("M")

#: ``oldest``: a full inbox drops the item waiting longest (streams whose newest item matters:
#: targets, frames, log calls). ``newest``: it refuses the item offered (a history kept in order,
#: such as a recording, whose gap then starts where the stall did).
Drops = Literal["oldest", "newest"]

#: How often a drop is logged after the first: every this many.
LOG_EVERY_DROPS = 1000
#: How long a close waits for the item being consumed, seconds.
CLOSE_WAIT_SECS = 1.0


class Inbox(Generic[T]):
    """A bounded FIFO drained by one worker thread; :meth:`offer` never blocks."""

    def __init__(
        self, name: str, consume: Callable[[T], object], *, capacity: int, drops: Drops
    ) -> None:
        """Hold up to ``capacity`` items for ``consume``, which runs on the inbox's thread.

        The worker starts at once; :meth:`close` stops it.
        """
        if capacity < 1:
            raise ValueError(f"an inbox holds at least one item, got capacity {capacity}")
        if drops not in ("oldest", "newest"):
            raise ValueError(f"drops must be oldest or newest, got {drops!r}")
        self.name = name
        self.capacity = capacity
        self.drops = drops
        self._consume = consume
        self._items: deque[T] = deque()
        self._cond = threading.Condition()
        self._closing = False
        self._busy = False
        self.high_water = 0
        self.dropped = 0
        self.handled = 0
        self.failed = 0
        self._thread = threading.Thread(target=self._run, name=f"inbox-{name}", daemon=True)
        self._thread.start()

    def offer(self, item: T) -> bool:
        """Queue ``item``; False when it was refused (``newest`` and full, or closed)."""
        with self._cond:
            if self._closing:
                return False
            if len(self._items) >= self.capacity:
                self._count_drop()
                if self.drops == "newest":
                    return False
                self._items.popleft()
            self._items.append(item)
            self.high_water = max(self.high_water, len(self._items))
            self._cond.notify()
            return True

    def stats(self) -> BufferStats:
        """What the inbox holds and dropped, for a health reply."""
        with self._cond:
            return BufferStats(
                name=self.name,
                capacity=self.capacity,
                queued=len(self._items),
                high_water=self.high_water,
                dropped=self.dropped,
                drops=self.drops,
            )

    def wait_idle(self, *, timeout_secs: float) -> bool:
        """Wait until nothing is queued or being consumed; True when so within the timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._items and not self._busy, timeout_secs)

    def close(self, *, drain_secs: float = 0.0) -> None:
        """Stop taking items; consume what waits for up to ``drain_secs``, drop the rest.

        Then wait up to ``CLOSE_WAIT_SECS`` for the item being consumed; a consumer stalled
        longer is left behind (the thread is a daemon), so a close never hangs.
        """
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._thread.join(drain_secs)
        with self._cond:
            left = len(self._items)
            self._items.clear()
            self._cond.notify_all()
        if left:
            log.warning("%s: %d item(s) not consumed by the close", self.name, left)
        self._thread.join(CLOSE_WAIT_SECS)

    def _count_drop(self) -> None:
        self.dropped += 1
        if self.dropped == 1 or self.dropped % LOG_EVERY_DROPS == 0:
            # Logged under the lock on purpose: rare, and the count it says stays exact.
            log.warning(
                "%s: full (%d), dropping the %s item; %d dropped so far",
                self.name,
                self.capacity,
                self.drops,
                self.dropped,
            )

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._items or self._closing)
                if not self._items:
                    return
                item = self._items.popleft()
                self._busy = True
            try:
                self._consume(item)
                self.handled += 1
            except Exception:  # one bad item must not stop the consumer
                self.failed += 1
                log.exception("%s: the consumer failed on an item; going on", self.name)
            finally:
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()


@dataclass(frozen=True)
class Received:
    """A sample as an inbox keeps it: copied out of Zenoh's buffers at once."""

    key: str
    payload: bytes
    #: Unix time the sample reached this process, seconds.
    t: float


class BoundedSubscriber:
    """A Zenoh subscriber whose samples reach their consumer through an :class:`Inbox`."""

    def __init__(self, subscriber: zenoh.Subscriber[None], inbox: Inbox[Received]) -> None:
        """Own ``subscriber`` and ``inbox``; :meth:`undeclare` ends both."""
        self._subscriber = subscriber
        self.inbox = inbox

    def stats(self) -> BufferStats:
        """The inbox's health entry."""
        return self.inbox.stats()

    def undeclare(self, *, drain_secs: float = 0.0) -> None:
        """Undeclare the subscriber, then close the inbox (consuming for up to ``drain_secs``)."""
        self._subscriber.undeclare()
        self.inbox.close(drain_secs=drain_secs)


def subscribe(
    session: zenoh.Session,
    key_expr: str,
    consume: Callable[[Received], object],
    *,
    capacity: int,
    drops: Drops,
    name: str | None = None,
) -> BoundedSubscriber:
    """Subscribe to ``key_expr``; ``consume(sample)`` runs on the inbox's thread, not Zenoh's."""
    inbox: Inbox[Received] = Inbox(name or key_expr, consume, capacity=capacity, drops=drops)
    return BoundedSubscriber(declare_into(session, key_expr, inbox), inbox)


def declare_into(
    session: zenoh.Session, key_expr: str, inbox: Inbox[Received]
) -> zenoh.Subscriber[None]:
    """Subscribe to ``key_expr`` with a callback that only offers each sample to ``inbox``.

    Several subscribers may share one inbox, so that one consumer sees their samples in order.
    """

    def on_sample(sample: zenoh.Sample) -> None:
        inbox.offer(Received(str(sample.key_expr), sample.payload.to_bytes(), time.time()))

    return session.declare_subscriber(key_expr, on_sample)


def subscribe_typed(
    session: zenoh.Session,
    key_expr: str,
    consume: Callable[[M], object],
    *,
    message_type: type[M],
    capacity: int,
    drops: Drops,
) -> BoundedSubscriber:
    """:func:`subscribe`, each payload decoded as ``message_type`` (a malformed one is skipped)."""

    def on_received(received: Received) -> None:
        try:
            message = decode(received.payload, message_type)
        except RequestError as exc:
            log.warning("ignoring a malformed %s: %s", received.key, exc.message)
            return
        consume(message)

    return subscribe(session, key_expr, on_received, capacity=capacity, drops=drops)
