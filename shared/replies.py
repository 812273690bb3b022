"""How the service runtime answers one query: read the request, run the handler, reply.

The handler's return value goes out encoded as JSON; a :class:`~shared.codec.RequestError` it
raises (or the reading raises) goes out as that error, and any other exception as ``internal``,
logged: nothing a client sends may stop the service. shared/runtime.py declares the queryables
and decides where each query runs; this module is what runs there.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import zenoh

from shared.codec import INTERNAL, RequestError, encode

log = logging.getLogger(__name__)

#: Decodes a query's payload (None: no payload) into the handler's request.
Reader = Callable[[zenoh.ZBytes | None], Any]
#: ``handler(request, key)``: the reply to a request that reached ``key``.
Handler = Callable[[Any, str], Any]


def reply_error(query: zenoh.Query, code: str, message: str) -> None:
    """Answer ``query`` with the error ``code`` and ``message`` (shared/codec.py's payload)."""
    query.reply_err(RequestError(code, message).payload(), encoding=zenoh.Encoding.APPLICATION_JSON)


def answer(
    query: zenoh.Query,
    read: Reader,
    handler: Handler,
    *,
    service: str,
    count: Callable[[str, bool], None],
    reply_key: str | None = None,
    done: Callable[[], None] | None = None,
) -> None:
    """Answer ``query`` with ``handler(read(payload), key)``, or with the error it raised.

    Args:
        query: the query, finalised on return.
        read: decodes the payload.
        handler: computes the reply.
        service: the service's name, for the log.
        count: called with the query's key and whether the answer is an error, before it
            goes out.
        reply_key: the key the reply goes out on; None: the query's.
        done: called once the answer exists (the worker is free), before it goes out.
    """
    key = str(query.key_expr)
    with query:
        try:
            ok, body = True, _run(query, read, handler, service=service)
        except RequestError as exc:
            ok, body = False, exc.payload()
        finally:
            # The worker is free once the answer exists, before the client can ask again.
            if done is not None:
                done()
        count(key, not ok)
        if ok:
            key_out = query.key_expr if reply_key is None else reply_key
            query.reply(key_out, body, encoding=zenoh.Encoding.APPLICATION_JSON)
        else:
            query.reply_err(body, encoding=zenoh.Encoding.APPLICATION_JSON)


def _run(query: zenoh.Query, read: Reader, handler: Handler, *, service: str) -> bytes:
    try:
        return encode(handler(read(query.payload), str(query.key_expr)))
    except RequestError:
        raise
    except Exception as exc:  # nothing a client sends may stop the service
        log.exception("%s: handler for %s failed", service, query.key_expr)
        raise RequestError(INTERNAL, f"{type(exc).__name__}: {exc}") from exc
