"""The service runtime every service uses: queryables on a bounded worker pool, health, shutdown.

A service declares typed handlers; the runtime decodes each request with the shared codec, runs
the handler on a bounded pool (so one slow query does not block the others; a full pool answers
``busy``), encodes the reply, and turns every failure into a ``reply_err`` (shared/replies.py).
It holds the liveliness token ``health/<service>`` and answers the ``health/<service>`` queryable.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, TypeVar

import msgspec
import zenoh

from shared import __version__, keys
from shared.codec import (
    BAD_REQUEST,
    BUSY,
    RequestError,
    check_size,
    decode,
    decode_request,
    encode,
)
from shared.limits import MAX_REQUEST_BYTES
from shared.messages.common import BufferStats, Empty, Health
from shared.replies import Handler, Reader, answer, reply_error

log = logging.getLogger(__name__)

Req = TypeVar("Req")


@dataclass
class Counters:
    """What the health reply reports; updated under the runtime's lock."""

    queries: int = 0
    errors: int = 0
    busy: int = 0
    per_key: dict[str, int] = field(default_factory=dict)


class ServiceRuntime:
    """Queryables, health and shutdown of one service on an open Zenoh session."""

    def __init__(
        self,
        session: zenoh.Session,
        service: str,
        *,
        workers: int = 4,
        backlog: int = 16,
        version: str = __version__,
        namespace: str | None = None,
        open_plain: Callable[[], zenoh.Session] | None = None,
    ) -> None:
        """Prepare the runtime; nothing is declared until :meth:`start`.

        Args:
            session: an open session, owned (and closed) by the caller.
            service: the service name, e.g. ``schema``.
            workers: threads that run handlers.
            backlog: queries waiting for a worker before new ones are answered ``busy``.
            version: reported by the health queryable.
            namespace: the Zenoh namespace ``session`` was opened with (None: none).
            open_plain: opens a session like ``session`` but without the namespace; needed
                for ``exact`` queryables under a namespace (the runtime closes it).
        """
        if namespace is not None and open_plain is None:
            raise ValueError("a namespaced runtime needs open_plain for its exact queryables")
        self.session = session
        self.namespace = namespace
        self._open_plain = open_plain
        self._plain: zenoh.Session | None = None
        self.service = service
        self.version = version
        self.counters = Counters()
        self._lock = threading.Lock()
        self._slots = threading.BoundedSemaphore(workers + backlog)
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=service)
        self._workers = workers
        self._declared: list[Any] = []
        self._keys: list[str] = []
        self._started = time.monotonic()
        self._token: Any = None
        self._extend_health: Callable[[Health], Health] = lambda common: common
        self._buffers: list[Callable[[], BufferStats]] = []

    def add_queryable(
        self,
        key: str,
        request_type: type[Req],
        handler: Callable[[Req], Any] | Callable[[Req, str], Any],
        *,
        inline: bool = False,
        with_key: bool = False,
        allow_empty: bool = False,
        max_bytes: int = MAX_REQUEST_BYTES,
        exact: bool = False,
    ) -> None:
        """Answer ``key`` with ``handler(request)``, its return value encoded as JSON.

        The handler raises :class:`~shared.codec.RequestError` to answer an error; any other
        exception is answered as ``internal`` and logged, and the service goes on.
        ``inline`` runs the handler on Zenoh's thread (for trivial, non-blocking handlers);
        ``with_key`` calls ``handler(request, key)`` with the query's key (for wildcard keys).
        A payload above ``max_bytes`` is refused (``too_large``) before it is read; an empty
        payload is refused unless ``allow_empty`` (set on keys that only read, and on
        ``robot/cmd/stop``), so that a bare ``get`` never becomes a command of defaults.
        ``exact`` refuses a query that reaches ``key`` through a wildcard (``robot/**``).
        """
        call: Handler = (
            handler if with_key else (lambda request, _key: handler(request))  # type: ignore[assignment, call-arg]
        )

        # Replies go out on the declared key, so that a wildcard query (health/*) gets one
        # distinct reply per service instead of replies merged under the query's key.
        reply_key = None if "*" in key else key

        def read(payload: zenoh.ZBytes | None) -> Any:
            check_size(0 if payload is None else len(payload), max_bytes=max_bytes, key=key)
            data = b"" if payload is None else payload.to_bytes()
            return decode_request(data, request_type, allow_empty=allow_empty)

        session, declared = self.session, key
        if exact and self.namespace is not None:
            # Zenoh strips the namespace from a query before the queryable sees it, wildcards
            # and all (lab/*/robot/cmd/base arrives as robot/cmd/base), so a command key is
            # declared in full on a session without the namespace, where a wildcard shows.
            session, declared = self._plain_session(), f"{self.namespace}/{key}"
            reply_key = declared

        def on_query(query: zenoh.Query) -> None:
            if exact and str(query.key_expr) != declared:
                with query:
                    self._count(key, error=True)
                    message = f"ask {key} by its own key: a wildcard query does not command"
                    reply_error(query, BAD_REQUEST, message)
                return
            if inline:
                self._answer(query, read, call, reply_key=reply_key)
                return
            if not self._slots.acquire(blocking=False):
                with query:
                    self._count(str(query.key_expr), error=True, busy=True)
                    reply_error(query, BUSY, f"{self.service} is busy, try again")
                return
            try:
                self._pool.submit(self._answer_and_release, query, read, call, reply_key=reply_key)
            except RuntimeError:  # the pool is shut down: the service is stopping
                self._slots.release()
                with query:
                    reply_error(query, BUSY, f"{self.service} is stopping")

        self._declared.append(session.declare_queryable(declared, on_query))
        self._keys.append(key)

    def _plain_session(self) -> zenoh.Session:
        if self._plain is None:
            assert self._open_plain is not None  # checked in __init__ for a namespace
            self._plain = self._open_plain()
        return self._plain

    def extend_health(self, extend: Callable[[Health], Health]) -> None:
        """Answer ``health/<service>`` with ``extend(common)``: a Health with the service's fields.

        It runs on Zenoh's thread (health answers even while the worker pool is full), so it
        must not block.
        """
        self._extend_health = extend

    def watch_buffer(self, stats: Callable[[], BufferStats]) -> None:
        """Report ``stats()`` (a bounded buffer: what it holds and dropped) in every health reply.

        It runs on Zenoh's thread, like :meth:`extend_health`, so it must not block.
        """
        self._buffers.append(stats)

    def start(self) -> None:
        """Declare the health queryable and the liveliness token: the service is up."""
        health_key = keys.health(self.service)
        self.add_queryable(
            health_key,
            Empty,
            lambda _req: self._extend_health(self.health()),
            inline=True,
            allow_empty=True,
        )
        self._token = self.session.liveliness().declare_token(keys.health(self.service))

    def health(self) -> Health:
        """Return the health reply."""
        with self._lock:
            return Health(
                service=self.service,
                pid=os.getpid(),
                uptime_secs=time.monotonic() - self._started,
                version=self.version,
                queries=self.counters.queries,
                errors=self.counters.errors,
                busy=self.counters.busy,
                workers=self._workers,
                queryables=list(self._keys),
                buffers=[stats() for stats in self._buffers],
            )

    def close(self) -> None:
        """Undeclare everything and stop the workers; the session stays open for its owner."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        for declared in self._declared:
            declared.undeclare()
        self._declared.clear()
        self._pool.shutdown(wait=True, cancel_futures=True)
        if self._plain is not None:
            self._plain.close()
            self._plain = None

    def _answer_and_release(
        self, query: zenoh.Query, read: Reader, handler: Handler, *, reply_key: str | None
    ) -> None:
        self._answer(query, read, handler, reply_key=reply_key, done=self._slots.release)

    def _answer(
        self,
        query: zenoh.Query,
        read: Reader,
        handler: Handler,
        *,
        reply_key: str | None = None,
        done: Callable[[], None] | None = None,
    ) -> None:
        answer(
            query,
            read,
            handler,
            service=self.service,
            count=lambda key, error: self._count(key, error=error),
            reply_key=reply_key,
            done=done,
        )

    def _count(self, key: str, *, error: bool, busy: bool = False) -> None:
        with self._lock:
            self.counters.queries += 1
            self.counters.errors += int(error)
            self.counters.busy += int(busy)
            self.counters.per_key[key] = self.counters.per_key.get(key, 0) + 1


class Publisher:
    """A typed JSON publisher; ``seq`` counts its puts (the next message's number)."""

    def __init__(self, session: zenoh.Session, key: str, *, reliable: bool = False) -> None:
        """Declare the publisher; ``reliable`` blocks on congestion instead of dropping."""
        congestion = zenoh.CongestionControl.BLOCK if reliable else zenoh.CongestionControl.DROP
        self._pub = session.declare_publisher(
            key, encoding=zenoh.Encoding.APPLICATION_JSON, congestion_control=congestion
        )
        self.seq = 0

    def put(self, message: msgspec.Struct) -> None:
        """Publish ``message``."""
        self._pub.put(encode(message))
        self.seq += 1

    def undeclare(self) -> None:
        """Undeclare the publisher."""
        self._pub.undeclare()


def typed_callback(
    message_type: type[Req], handler: Callable[[Req], object]
) -> Callable[[zenoh.Sample], None]:
    """A subscriber callback that decodes each sample as ``message_type`` for ``handler``.

    A malformed publication is logged and skipped: nothing a publisher sends may stop a service.
    """

    def on_sample(sample: zenoh.Sample) -> None:
        try:
            message = decode(sample.payload.to_bytes(), message_type)
        except RequestError as exc:
            log.warning("ignoring a malformed %s: %s", sample.key_expr, exc.message)
            return
        handler(message)

    return on_sample
