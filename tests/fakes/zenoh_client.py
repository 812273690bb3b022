"""Helpers that query a running service over a real Zenoh session."""

from __future__ import annotations

import json
import threading
from collections.abc import Generator
from contextlib import contextmanager
from typing import Any

import zenoh

from shared.waits import wait_for_match as runtime_wait_for_match
from shared.waits import wait_for_services


def ask(session: zenoh.Session, key: str, payload: Any = None, *, timeout_secs: float = 5.0) -> Any:
    """Query ``key`` and return the decoded JSON reply; raise AssertionError on error or none.

    ``payload`` is sent as JSON unless it is ``bytes``, which is sent as it is.
    """
    kind, body = ask_raw(session, key, payload, timeout_secs=timeout_secs)
    assert kind == "ok", f"{key} answered an error: {body}"
    return body


def ask_raw(
    session: zenoh.Session, key: str, payload: Any = None, *, timeout_secs: float = 5.0
) -> tuple[str, Any]:
    """Query ``key`` once; return ("ok", reply) or ("err", error payload), decoded from JSON."""
    if isinstance(payload, bytes):
        body = payload
    else:
        body = b"" if payload is None else json.dumps(payload).encode()
    for reply in session.get(key, payload=body, timeout=timeout_secs):
        if reply.ok is not None:
            return "ok", json.loads(reply.ok.payload.to_bytes())
        return "err", json.loads(reply.err.payload.to_bytes())
    raise AssertionError(f"no reply on {key}")


def wait_for_tokens(
    session: zenoh.Session, names: list[str], *, within_secs: float = 30.0
) -> set[str]:
    """Wait until the ``health/<name>`` token of every service in ``names`` is up.

    Returns the names seen; the caller asserts on them.
    """
    return wait_for_services(session, names, within_secs=within_secs)


@contextmanager
def watch_token_drop(session: zenoh.Session, name: str) -> Generator[threading.Event, None, None]:
    """Yield an event set when the ``health/<name>`` token disappears while inside the block.

    The subscription is routed before the block starts: it waits for the token to be seen.
    """
    gone = threading.Event()
    seen = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            gone.set()
        else:
            seen.set()

    sub = session.liveliness().declare_subscriber(f"health/{name}", on_sample, history=True)
    try:
        assert seen.wait(10), f"health/{name} is not up"
        yield gone
    finally:
        sub.undeclare()


def wait_for_match(publisher: zenoh.Publisher, *, within_secs: float = 10.0) -> bool:
    """Wait until ``publisher`` has a matching subscriber (its first puts would be dropped)."""
    return runtime_wait_for_match(publisher, within_secs=within_secs)
